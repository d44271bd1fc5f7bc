;;;; The condition hierarchy every layer builds on.
;;;;
;;;;   assembly-condition
;;;;   ├── assembly-error   (an ERROR: misuse and bad input)
;;;;   └── plan-failure     (a SERIOUS-CONDITION, not an ERROR: things a plan
;;;;                         recovers from, so IGNORE-ERRORS never swallows them)

(in-package #:assembly.core)

(define-condition assembly-condition (condition) ()
  (:documentation "Root of every condition the library signals."))

(define-condition assembly-error (assembly-condition error) ()
  (:documentation "Misuse of the library or bad input.  An ERROR."))

(define-condition plan-failure (assembly-condition serious-condition) ()
  (:documentation "A failure a plan can recover from (retry, another
solution, another method).  A SERIOUS-CONDITION but not an ERROR, so
IGNORE-ERRORS and HANDLER-CASE on ERROR do not swallow it."))

(define-condition simple-plan-failure (plan-failure simple-condition) ()
  (:report (lambda (c s)
             (apply #'format s (simple-condition-format-control c)
                    (simple-condition-format-arguments c))))
  (:documentation "A PLAN-FAILURE carrying only a formatted message (what
FAIL signals when given a format string)."))

(define-condition invalid-argument (assembly-error)
  ((name :initarg :name :reader invalid-argument-name)
   (value :initarg :value :reader invalid-argument-value)
   (expected :initarg :expected :initform nil :reader invalid-argument-expected))
  (:report (lambda (c s)
             (format s "Invalid ~A: ~S~@[ (expected ~A)~]"
                     (invalid-argument-name c) (invalid-argument-value c)
                     (invalid-argument-expected c))))
  (:documentation "An argument of the wrong type or out of range. NAME names
the argument, VALUE is what was given, EXPECTED describes what is accepted."))

(define-condition non-finite-value (invalid-argument)
  ((where :initarg :where :initform nil :reader non-finite-value-where))
  (:default-initargs :expected "a finite real")
  (:report (lambda (c s)
             (format s "Non-finite ~A~@[ in ~A~]: ~S (NaN and infinities are rejected)"
                     (invalid-argument-name c) (non-finite-value-where c)
                     (invalid-argument-value c))))
  (:documentation "A NaN or infinity where a finite number is required."))
