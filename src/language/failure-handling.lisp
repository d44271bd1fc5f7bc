;;;; Self-recovering plans (thesis §2.8.3): FAIL, WITH-FAILURE-HANDLING,
;;;; RETRY, WITH-RETRY-COUNTERS and DO-RETRY.
;;;;
;;;; Handlers run where the failure is signalled — for a failure in a child
;;;; task, that is the parent's thread, after PURSUE/PAR has re-signalled it
;;;; and every child has finished.  (RETRY) unwinds the body (running its
;;;; cleanups) and starts it again; returning normally from a handler
;;;; declines, and the failure goes on to outer handlers.

(in-package #:assembly.language)

(defun fail (&rest arguments)
  "Signal a plan failure.  (FAIL) signals a SIMPLE-PLAN-FAILURE;
(FAIL \"control\" args…) one with that formatted message; (FAIL 'type
initargs…) makes a condition of TYPE, which must be a subtype of
PLAN-FAILURE; (FAIL condition) re-signals the condition object.  Never
returns.  Signals INVALID-ARGUMENT for anything else."
  (let ((first (first arguments)))
    (cond ((null arguments)
           (error 'simple-plan-failure :format-control "Plan failure"
                                       :format-arguments '()))
          ((stringp first)
           (error 'simple-plan-failure :format-control first
                                       :format-arguments (rest arguments)))
          ((typep first 'condition)
           (error first))
          ((and (symbolp first) (find-class first nil)
                (subtypep first 'plan-failure))
           (apply #'error first (rest arguments)))
          (t
           (error 'invalid-argument
                  :name 'fail :value first
                  :expected "a PLAN-FAILURE subtype, a condition or a format string")))))

(defun retry ()
  "Inside a handler clause of WITH-FAILURE-HANDLING: unwind the body and run
it again.  Anywhere else this global definition signals
RETRY-OUTSIDE-HANDLER."
  (error 'retry-outside-handler))

(defmacro with-failure-handling (clauses &body body)
  "Evaluate BODY with handlers for plan failures, CRAM style.  Each clause
is (TYPE (VAR) FORM…): when a condition of TYPE is signalled in BODY —
directly, or re-signalled from a child task — the FORMs run with VAR bound
to it, at the point of signalling.  In them, (RETRY) unwinds BODY and
evaluates it again, and (RETURN values…) makes the whole form return those
values; falling off the end declines (the condition propagates).  The form
is inside a NIL block, as in CRAM.  Returns BODY's values."
  (let ((start (gensym "RETRY")) (outer (gensym "WFH")))
    `(block nil
       (block ,outer
         (tagbody
            ,start
            (return-from ,outer
              (handler-bind
                  ,(loop for (type lambda-list . forms) in clauses
                         for var = (or (first lambda-list) (gensym "CONDITION"))
                         collect `(,type
                                   (lambda (,var)
                                     (declare (ignorable ,var))
                                     (flet ((retry ()
                                              (%emit :retry :condition (type-of ,var)
                                                            :message (%condition-message ,var))
                                              (go ,start)))
                                       (declare (ignorable #'retry))
                                       ,@forms))))
                ,@body)))))))

;;; Retry counters.

(defstruct (retry-counter (:constructor %make-retry-counter (name limit remaining))
                          (:copier nil))
  (name nil)
  (limit 0 :type (integer 0))
  (remaining 0 :type (integer 0)))

(setf (documentation 'retry-counter-remaining 'function)
      "How many more times DO-RETRY will run its body for the counter COUNTER.")

(defun %new-retry-counter (name limit)
  (unless (typep limit '(integer 0))
    (error 'invalid-argument :name name :value limit
                             :expected "a non-negative integer number of retries"))
  (%make-retry-counter name limit limit))

(defmacro with-retry-counters ((&rest specs) &body body)
  "Evaluate BODY with each (NAME N) of SPECS binding the variable NAME to a
fresh retry counter allowing N retries (a non-negative integer; signals
INVALID-ARGUMENT otherwise).  Counters keep counting across RETRYs of a
WITH-FAILURE-HANDLING inside BODY."
  `(let ,(loop for (name n) in specs
               collect `(,name (%new-retry-counter ',name ,n)))
     ,@body))

(defun %consume-retry (counter)
  (unless (retry-counter-p counter)
    (error 'invalid-argument :name 'do-retry :value counter
                             :expected "a counter bound by WITH-RETRY-COUNTERS"))
  (when (plusp (retry-counter-remaining counter))
    (decf (retry-counter-remaining counter))
    (%emit :retry-counter :counter (retry-counter-name counter)
                          :remaining (retry-counter-remaining counter)
                          :limit (retry-counter-limit counter))
    t))

(defmacro do-retry (counter &body body)
  "When the retry counter COUNTER (a variable bound by WITH-RETRY-COUNTERS)
is not used up, count one use and evaluate BODY (which usually ends with
(RETRY)); otherwise return NIL, so the handler declines and the failure
propagates."
  `(when (%consume-retry ,counter)
     ,@body))
