;;;; The Prolog-lite engine's package.
;;;;
;;;; Terms are Lisp data: lists are compound terms (the CAR of a goal is its
;;;; predicate), symbols whose name starts with ? are variables, ?_ is the
;;;; anonymous variable.  Built-in control (and, or, not, member) uses the CL
;;;; symbols so a package that uses CL and this package writes them plainly.

(defpackage #:assembly.prolog
  (:use #:cl)
  (:import-from #:assembly.core #:assembly-error)
  (:export
   ;; queries and solutions
   #:prolog #:var-value #:substitute-vars #:variable-symbol-p #:*occurs-check*
   #:clear-solutions
   ;; lazy lists (solution streams)
   #:lazy-car #:lazy-cdr #:lazy-list-p #:make-lazy-list #:force-ll #:lazy-take
   #:lazy-mapcar #:lazy-nth #:lazy-list-from-function
   ;; definitions
   #:def-fact-group #:<- #:def-prolog-handler #:remove-fact-group
   #:predicate-defined-p #:unbound-var-p
   ;; built-in predicate names (besides CL's AND OR NOT MEMBER =)
   #:! #:fail #:true #:call #:lisp-fun #:lisp-pred #:bound #:ground #:==
   #:findall #:bagof #:setof #:^
   ;; conditions
   #:prolog-error #:prolog-error-term #:prolog-error-reason
   #:unknown-predicate #:unknown-predicate-name #:unknown-predicate-arity
   #:malformed-clause #:malformed-clause-clause))

;;; The plan language (a lower layer) exports FAIL, the function that signals
;;; a plan failure.  Use that very symbol as Prolog's FAIL so a package using
;;; both layers sees one symbol, never a conflict.
(eval-when (:compile-toplevel :load-toplevel :execute)
  (let* ((language (find-package "ASSEMBLY.LANGUAGE"))
         (theirs (and language
                      (multiple-value-bind (s status) (find-symbol "FAIL" language)
                        (and (eq status :external) s))))
         (ours (find-symbol "FAIL" "ASSEMBLY.PROLOG")))
    (when (and theirs (not (eq theirs ours)))
      (unexport ours "ASSEMBLY.PROLOG")
      (unintern ours "ASSEMBLY.PROLOG")
      (import theirs "ASSEMBLY.PROLOG")
      (export theirs "ASSEMBLY.PROLOG"))))
