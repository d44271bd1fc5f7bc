;;;; PURSUE, PAR, TRY-ALL, TRY-IN-ORDER and WITH-TIMEOUT.
;;;;
;;;; A form with N branches makes one group of N tasks.  The first branch
;;;; runs in the calling thread (a thread costs ~65 µs to create and join
;;;; here); the others get a thread each.  Whenever a task ends it tells the
;;;; group, which may then be decided (PURSUE: the first task to end; PAR: the
;;;; first failure; TRY-ALL: the first success, or the last failure) and
;;;; evaporates the others at once.  Before the form returns — normally, by
;;;; failure, or because a non-local exit leaves it — every task thread has
;;;; been joined, so every cleanup has finished and no thread survives.  A
;;;; failure is re-signalled in the calling thread as the same condition
;;;; object, after that cleanup.

(in-package #:assembly.language)

(defun %task-finished (task)
  "Called by TASK's own thread when TASK has ended: decide the group if this
ending decides it, and evaporate the tasks that lost."
  (let* ((group (task-group task))
         (status (task-status task))
         (losers '()))
    (sb-thread:with-mutex ((%group-lock group))
      (decf (%group-remaining group))
      (unless (%group-decided group)
        (ecase (%group-policy group)
          (:pursue
           (when (member status '(:succeeded :failed))
             (setf (%group-decided group) task)))
          (:par
           (when (eq status :failed)
             (setf (%group-decided group) task)))
          (:try-all
           (case status
             (:succeeded (setf (%group-decided group) task))
             (:failed
              (cond ((not (typep (task-failure task) 'plan-failure))
                     ;; a bug, not an alternative that failed: propagate
                     (setf (%group-decided group) task))
                    ((zerop (%group-remaining group))
                     (setf (%group-decided group) :all-failed)))))))
        (when (%group-decided group)
          (setf losers (loop for other in (%group-tasks group)
                             unless (or (eq other task)
                                        (member (task-status other)
                                                '(:succeeded :failed :evaporated)))
                               collect other)))))
    (dolist (loser losers)
      (%request-evaporation loser))
    (when (plusp (task-index task))
      (sb-thread:signal-semaphore (%group-ended group)))))

(defun %evaporate-unfinished (group)
  (dolist (task (%group-tasks group))
    (unless (member (task-status task) '(:succeeded :failed :evaporated))
      (%request-evaporation task))))

(defun %group-result (group)
  (let ((decided (%group-decided group)))
    (cond ((eq decided :all-failed)
           (error 'composite-failure
                  :failures (mapcar #'task-failure (%group-tasks group))))
          ((and decided (eq (task-status decided) :failed))
           (error (task-failure decided)))
          (decided (values-list (task-result decided)))
          (t
           ;; PAR where every branch succeeded: the last form's values
           (values-list (task-result (car (last (%group-tasks group)))))))))

(defun %run-group (policy thunks)
  "Run THUNKS as the tasks of one group with POLICY (:PURSUE, :PAR or
:TRY-ALL), the first in the calling thread; return or signal the outcome."
  (let* ((group (%make-group policy policy))
         (parent *current-task*)
         (tasks (loop for thunk in thunks
                      for i from 0
                      collect (%make-task :name (list policy i) :parent parent
                                          :group group :index i)))
         (normal nil))
    (setf (%group-tasks group) tasks
          (%group-remaining group) (length tasks))
    (unwind-protect
         (progn
           (sb-sys:without-interrupts
             (let ((bindings (%capture-task-variables)))
               (loop for task in (rest tasks)
                     for thunk in (rest thunks)
                     do (let ((thread (%spawn task thunk bindings)))
                          (sb-thread:with-mutex ((%group-lock group))
                            (unless (task-thread task)
                              (setf (task-thread task) thread)))))))
           (%run-task (first tasks) (first thunks))
           ;; Wait for the other tasks with interrupts enabled, so that this
           ;; thread can itself be evaporated while, say, a PAR waits.
           (loop repeat (length (rest tasks))
                 do (sb-thread:wait-on-semaphore (%group-ended group)))
           (setf normal t))
      ;; Here every child has ended, or this form is being left abnormally
      ;; and the unfinished ones are told to evaporate.  Interrupts stay
      ;; deferred until every child thread has been joined: an evaporation
      ;; of this thread itself takes effect right after.
      (sb-sys:without-interrupts
        (unless normal
          (%evaporate-unfinished group)
          (let ((inline (first tasks)))
            (when (eq (task-status inline) :running)
              ;; thrown out together with an enclosing task of this thread
              (setf (task-active inline) nil
                    (task-status inline) :evaporated))))
        (dolist (task (rest tasks))
          (let ((thread (task-thread task)))
            (when thread (sb-thread:join-thread thread :default nil))))))
    (%group-result group)))

(defmacro %group-form (policy forms)
  (if (null (rest forms))
      `(progn ,@forms)
      `(%run-group ,policy (list ,@(loop for f in forms collect `(lambda () ,f))))))

(defmacro pursue (&body forms)
  "Run FORMS concurrently as child tasks; the first to finish decides.  If it
returned, PURSUE returns its values; if it failed, PURSUE re-signals that
same condition.  The other tasks are evaporated (thrown out of whatever
they do — waiting, sleeping or computing — within about a millisecond) and
their UNWIND-PROTECT cleanups have finished before PURSUE returns.  The
first form runs in the calling thread.  No thread survives the form."
  `(%group-form :pursue ,forms))

(defmacro par (&body forms)
  "Run FORMS concurrently as child tasks and wait for all; return, like
PROGN, the values of the last form.  The first failure evaporates the other
tasks and is re-signalled here, after their cleanups, as the same condition
object.  The first form runs in the calling thread.  No thread survives."
  `(%group-form :par ,forms))

(defmacro try-all (&body forms)
  "Run FORMS concurrently; the first to succeed wins (its values are
returned, the others are evaporated).  Plan failures are collected; when
every form failed, signal COMPOSITE-FAILURE with them in the order of the
forms.  A serious condition that is not a PLAN-FAILURE (a bug) is
re-signalled at once, as in PAR."
  (if (null forms)
      nil
      `(%run-group :try-all (list ,@(loop for f in forms collect `(lambda () ,f))))))

(defun %try-in-order (thunks)
  (let ((failures '()))
    (dolist (thunk thunks)
      (handler-case (return-from %try-in-order (funcall thunk))
        (plan-failure (c) (push c failures))))
    (when failures
      (error 'composite-failure :failures (nreverse failures)))))

(defmacro try-in-order (&body forms)
  "Evaluate FORMS one after the other in the calling thread until one
returns without a plan failure, and return its values.  When every form
failed, signal COMPOSITE-FAILURE with their plan failures in order.  Other
conditions (errors) propagate unchanged."
  `(%try-in-order (list ,@(loop for f in forms collect `(lambda () ,f)))))

(defun %check-seconds (seconds name)
  (unless (and (realp seconds) (assembly.core:finite-real-p seconds) (>= seconds 0))
    (error 'invalid-timeout :name name :value seconds))
  seconds)

(defun %call-with-timeout (seconds thunk)
  (%check-seconds seconds 'with-timeout)
  (%run-group :pursue
              (list thunk
                    (lambda ()
                      (sleep seconds)
                      (error 'timeout-failure :seconds seconds)))))

(defmacro with-timeout ((seconds) &body body)
  "Evaluate BODY (in the calling thread) and return its values, unless it
takes longer than SECONDS: then BODY is evaporated (its cleanups run) and
the plan failure TIMEOUT-FAILURE is signalled.  Uses one helper thread,
joined before the form returns.  Signals INVALID-TIMEOUT for a negative or
non-numeric SECONDS."
  `(%call-with-timeout ,seconds (lambda () ,@body)))
