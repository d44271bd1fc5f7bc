;;;; The plan language's own conditions.  Plan failures (recoverable) are
;;;; PLAN-FAILUREs from assembly.core; misuse is an ASSEMBLY-ERROR.

(in-package #:assembly.language)

(define-condition composite-failure (plan-failure)
  ((failures :initarg :failures :initform '() :reader composite-failure-failures))
  (:report (lambda (c s)
             (let ((fs (composite-failure-failures c)))
               (format s "All ~D alternative~:P failed~:[.~;:~]~{~%  ~A: ~A~}"
                       (length fs) fs
                       (loop for f in fs collect (type-of f) collect f)))))
  (:documentation "Signalled by TRY-ALL and TRY-IN-ORDER when every alternative
failed.  COMPOSITE-FAILURE-FAILURES lists their plan failures, in the order
of the forms."))

(define-condition timeout-failure (plan-failure)
  ((seconds :initarg :seconds :reader timeout-failure-seconds))
  (:report (lambda (c s)
             (format s "Timed out after ~,3F s" (timeout-failure-seconds c))))
  (:documentation "Signalled by WITH-TIMEOUT when its body did not finish in
TIMEOUT-FAILURE-SECONDS."))

(define-condition retry-outside-handler (assembly-error)
  ()
  (:report (lambda (c s)
             (declare (ignore c))
             (format s "RETRY was called outside the handler clauses of a ~
                        WITH-FAILURE-HANDLING form; it is only available ~
                        lexically inside them")))
  (:documentation "RETRY called where no WITH-FAILURE-HANDLING clause
establishes it."))

(define-condition cleanup-failure (assembly-error)
  ((condition :initarg :condition :reader cleanup-failure-condition)
   (task :initarg :task :reader cleanup-failure-task))
  (:report (lambda (c s)
             (format s "While task ~S was unwinding, a cleanup form signalled ~S: ~A"
                     (cleanup-failure-task c)
                     (type-of (cleanup-failure-condition c))
                     (cleanup-failure-condition c))))
  (:documentation "Describes a condition signalled by a cleanup form while an
evaporated or failed task unwound.  Not signalled: it is emitted as a
:cleanup-failure event and logged, and the task finishes unwinding."))

(setf (documentation 'composite-failure-failures 'function)
      "The plan failures of the alternatives, in the order of the forms."
      (documentation 'timeout-failure-seconds 'function)
      "The timeout, in seconds, that WITH-TIMEOUT was given."
      (documentation 'cleanup-failure-condition 'function)
      "The condition a cleanup form signalled while its task unwound."
      (documentation 'cleanup-failure-task 'function)
      "The task that was unwinding.")
