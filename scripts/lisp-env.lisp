;;;; Loaded first by every script: finds the Debian Lisp sources and this
;;;; checkout, quietly.  Usage: sbcl --script, then (load "scripts/lisp-env.lisp").
(require :asdf)
(let ((root (make-pathname :name nil :type nil
                           :defaults (merge-pathnames "../" (directory-namestring *load-truename*)))))
  (asdf:initialize-source-registry
   `(:source-registry
     (:tree "/usr/share/common-lisp/source/")
     (:tree "/usr/share/roslisp/")
     (:tree "/usr/share/common-lisp/ros/")
     (:directory ,(truename root))
     :inherit-configuration)))
(setf *compile-verbose* nil *compile-print* nil)
(defun quiet-load (system)
  "Load SYSTEM with compiler notes and style warnings silenced."
  (handler-bind ((warning #'muffle-warning))
    (let ((*standard-output* (make-broadcast-stream)))
      (asdf:load-system system))))
