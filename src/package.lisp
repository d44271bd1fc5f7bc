;;;; The umbrella package: re-exports every layer's user-facing API, so a plan
;;;; file needs only (:use #:cl #:assembly).  ROS lives in assembly.ros.

(defpackage #:assembly
  (:use #:cl)
  (:documentation "Force-sensitive, self-recovering robot assembly plans.
Re-exports the external symbols of the layer packages listed in
ASSEMBLY::+LAYERS+."))

(in-package #:assembly)

(defparameter +layers+
  '(#:assembly.core #:assembly.transforms #:assembly.fluents #:assembly.language
    #:assembly.prolog #:assembly.designators #:assembly.bullet #:assembly.belief
    #:assembly.platform #:assembly.sim #:assembly.plans)
  "The packages whose external symbols ASSEMBLY re-exports, lowest first.")

(dolist (%layer +layers+)
  (let ((package (find-package %layer)))
    (when package
      (do-external-symbols (sym package)
        (let ((mine (find-symbol (symbol-name sym) '#:assembly)))
          (cond ((null mine) (import sym) (export sym))
                ((eq mine sym) (export sym))
                (t (warn "assembly: ~S from ~A shadowed by ~S"
                         sym %layer mine))))))))
