;;;; Tasks: named units of a plan, each running in a thread, with a parent.
;;;;
;;;; A task runs its body inside a CATCH on the task object.  Evaporating a
;;;; task (the loser of a PURSUE, the siblings of a failed PAR branch) sets a
;;;; flag and interrupts the task's thread (SB-THREAD:INTERRUPT-THREAD); the
;;;; interrupt, running in that thread, THROWs to the task's catch when — and
;;;; only when — the task is still inside its body and has not been thrown
;;;; out yet.  So a task blocked in WAIT-FOR, in SLEEP or busy computing
;;;; unwinds at once, with no polling, its UNWIND-PROTECT cleanups run exactly
;;;; once, and a late interrupt (the task already finished) does nothing.
;;;; The library's own critical sections (fluent commits, task bookkeeping,
;;;; joining child threads) run with interrupts deferred, so an evaporation
;;;; never leaves a lock held or a structure half-updated.

(in-package #:assembly.language)

(defstruct (group (:constructor %make-group (policy name))
                  (:conc-name %group-)
                  (:copier nil))
  ;; the tasks started together by one PURSUE, PAR or TRY-ALL form
  (policy :pursue :type (member :pursue :par :try-all))
  (name nil)
  (lock (sb-thread:make-mutex :name "task group"))
  (tasks '() :type list)
  ;; the task whose ending decides the form, or :ALL-FAILED (TRY-ALL)
  (decided nil)
  (remaining 0 :type fixnum)
  ;; signalled once by each child task when it has ended
  (ended (sb-thread:make-semaphore :name "task group")))

(defstruct (task (:constructor %make-task) (:copier nil))
  "A unit of a plan: a body running in a thread (its own, or for the first
branch of a PURSUE/PAR, its parent's), with a name and a parent task."
  (name nil)
  (parent nil)
  (thread nil)
  ;; :created :running :succeeded :failed :evaporated
  (status :created)
  (result '() :type list)
  (failure nil)
  (group nil)
  (index 0 :type fixnum)
  ;; T while the body runs and may be thrown out of; set and cleared only
  ;; by the task's own thread, with interrupts deferred
  (active nil)
  ;; T while a throw out of this task is unwinding its body
  (unwinding nil)
  (evaporate-requested nil))

(setf (documentation 'task-name 'function) "The name of TASK (a list such as (PURSUE 1))."
      (documentation 'task-parent 'function) "The task that started TASK, or NIL."
      (documentation 'task-thread 'function) "The thread running TASK (NIL before it starts)."
      (documentation 'task-status 'function)
      "The state of TASK: :CREATED, :RUNNING, :SUCCEEDED, :FAILED or :EVAPORATED."
      (documentation 'task-p 'function) "True when X is a task.")

(defmethod name ((task task)) (task-name task))

(defmethod print-object ((task task) stream)
  (print-unreadable-object (task stream :type t :identity t)
    (format stream "~S ~(~A~)" (task-name task) (task-status task))))

(defvar *current-task* nil "The task whose body the current thread runs.")

(defun current-task ()
  "The task the calling thread is running, or NIL outside any task."
  *current-task*)

;;; Task variables: specials whose values a child task inherits.

(defvar *task-variables*
  (list '*standard-output* '*error-output* '*trace-output*
        '*event-sinks* '*log-stream* '*log-level*)
  "Symbols whose current values a new task thread starts with.")

(defun %register-task-variable (symbol)
  (pushnew symbol *task-variables*)
  symbol)

(defmacro define-task-variable (name &optional (value nil) (doc nil docp))
  "Define the special variable NAME (as DEFVAR, with VALUE and DOC) whose
value each child task inherits from its parent when it starts: a thread
started by PURSUE, PAR, TRY-ALL or WITH-TIMEOUT sees the binding that was in
effect in the parent at that moment.  Later changes in either thread are not
shared.  Use it for *ROBOT*, the running process modules and the belief
state."
  `(progn
     (defvar ,name ,value ,@(when docp (list doc)))
     (%register-task-variable ',name)
     ',name))

(defun task-variables ()
  "The symbols a child task inherits (see DEFINE-TASK-VARIABLE)."
  (copy-list *task-variables*))

(defun %capture-task-variables ()
  (let ((vars (remove-if-not #'boundp *task-variables*)))
    (cons vars (mapcar #'symbol-value vars))))

;;; Events, cheap when no sink is installed.

(defmacro %emit (event &rest plist)
  `(when *event-sinks* (emit-event ,event ,@plist)))

(defun %condition-message (c)
  (handler-case (princ-to-string c)
    (serious-condition () (format nil "#<~S (unprintable)>" (type-of c)))))

;;; Running a task's body.

(declaim (ftype function %task-finished))

;;; Nesting.  One thread may run several tasks nested in each other (the
;;; first branch of a PURSUE inside the first branch of another PURSUE).
;;; *TASK-STACK* lists them, innermost first.  Throwing a task out also
;;; deactivates the tasks nested inside it.  While one of them is unwinding
;;; (its cleanups running), a further evaporation is deferred — it would
;;; cut a cleanup form short — and taken when the throw has landed.

(defvar *task-stack* '()
  "The tasks the current thread is running, innermost first.")

(defun %throw-out (task stack reason)
  "Deactivate TASK and the tasks of STACK nested inside it; throw to TASK."
  (loop for x in stack
        do (setf (task-active x) nil)
        until (eq x task))
  (setf (task-active task) nil
        (task-unwinding task) t)
  (throw task reason))

(defun %unwinding-p (stack)
  (some #'task-unwinding stack))

(defun %evaporation-interrupt (task)
  "Runs in TASK's thread, from INTERRUPT-THREAD."
  (let ((stack *task-stack*))
    (when (and (task-active task)
               (member task stack :test #'eq)
               (not (%unwinding-p stack)))
      (%throw-out task stack :evaporated))))

(defun %take-deferred-evaporation ()
  "After a throw landed: evaporate the outermost enclosing task of this
thread whose evaporation was requested meanwhile."
  (let* ((stack *task-stack*)
         (outer (find-if (lambda (x) (and (task-active x) (task-evaporate-requested x)))
                         (reverse stack))))
    (when outer
      (%throw-out outer stack :evaporated))))

(defun %fail-task (task condition)
  "Handler for every serious condition that escapes TASK's body."
  (sb-sys:without-interrupts
    (let ((stack *task-stack*))
      (if (and (task-active task) (not (%unwinding-p stack)))
          (progn
            (setf (task-failure task) condition)
            (%throw-out task stack :failed))
          ;; A cleanup form signalled while the thread was unwinding: note it
          ;; and continue the unwinding that was in progress.
          (let ((c (make-condition 'cleanup-failure :condition condition :task task)))
            (%emit :cleanup-failure :task (task-name task)
                   :condition (type-of condition)
                   :message (%condition-message condition))
            (when *log-stream*
              (ignore-errors (format *log-stream* "~&[warn] ~A~%" c)))
            (throw (or (find-if #'task-unwinding stack) task) :failed))))))

(defun %run-task (task thunk)
  "Run THUNK as TASK's body in the calling thread, record how it ended and
tell TASK's group.  Returns normally unless a non-local exit other than an
evaporation or a failure leaves THUNK (or an enclosing task of this thread
is evaporated meanwhile)."
  (let ((group (task-group task))
        (result nil)
        (succeeded nil)
        (*current-task* task)
        (*task-stack* (cons task *task-stack*)))
    (catch task
      (sb-sys:without-interrupts
        (let ((go-p nil))
          (sb-thread:with-mutex ((%group-lock group))
            (setf (task-thread task) sb-thread:*current-thread*)
            (unless (task-evaporate-requested task)
              (setf (task-active task) t
                    (task-status task) :running
                    go-p t)))
          (when go-p
            (%emit :task-start :task (task-name task)
                   :parent (and (task-parent task) (task-name (task-parent task))))
            (setf result
                  (sb-sys:with-local-interrupts
                    (handler-bind ((serious-condition
                                     (lambda (c) (%fail-task task c))))
                      (multiple-value-list (funcall thunk))))
                  succeeded t
                  (task-active task) nil)))))
    (sb-sys:without-interrupts
      (setf (task-active task) nil
            (task-unwinding task) nil)
      (cond (succeeded (setf (task-result task) result
                             (task-status task) :succeeded))
            ((task-failure task) (setf (task-status task) :failed))
            (t (setf (task-status task) :evaporated)))
      (%emit :task-end :task (task-name task) :status (task-status task))
      (when (eq (task-status task) :failed)
        (%emit :failure :task (task-name task)
               :condition (type-of (task-failure task))
               :message (%condition-message (task-failure task))))
      (%task-finished task)
      (%take-deferred-evaporation))))

(defun %request-evaporation (task)
  "Ask TASK to evaporate: it will not start, or it is thrown out of its body."
  (let ((thread (sb-thread:with-mutex ((%group-lock (task-group task)))
                  (setf (task-evaporate-requested task) t)
                  (and (task-active task) (task-thread task)))))
    (when (and thread (not (eq thread sb-thread:*current-thread*)))
      (handler-case
          (sb-thread:interrupt-thread thread (lambda () (%evaporation-interrupt task)))
        (sb-thread:interrupt-thread-error () nil)))))

(defmacro without-evaporation (&body body)
  "Evaluate BODY with evaporation of the current task deferred until BODY
is done (SB-SYS:WITHOUT-INTERRUPTS).  An evaporation cuts short the
cleanup form of an UNWIND-PROTECT that is running because its protected
form returned normally (the library only protects cleanups that run during
an unwinding); wrap such cleanups that must finish — stopping the robot,
releasing a device — and foreign calls that must not be abandoned in this.
BODY must not block for long: a WAIT-FOR inside cannot be evaporated."
  `(sb-sys:without-interrupts ,@body))

;;; Threads.

(defvar *thread-names*
  (let ((table (make-hash-table :test #'equal)))
    table))

(defvar *thread-names-lock* (sb-thread:make-mutex :name "task thread names"))

(defun %thread-name (kind index)
  (let ((key (cons kind index)))
    (sb-thread:with-mutex (*thread-names-lock*)
      (or (gethash key *thread-names*)
          (setf (gethash key *thread-names*)
                (format nil "assembly task ~(~A~) ~D" kind index))))))

(defun %spawn (task thunk bindings)
  "Start TASK's thread, which inherits the task variables BINDINGS."
  (sb-thread:make-thread
   (lambda ()
     (progv (car bindings) (cdr bindings)
       (%run-task task thunk)))
   :name (%thread-name (first (task-name task)) (task-index task))))

;;; The top of a task tree.

(defun %call-as-top-level (name thunk)
  (let* ((task (%make-task :name name :parent *current-task*
                           :thread sb-thread:*current-thread* :status :running))
         (*current-task* task)
         (ok nil))
    (%emit :task-start :task name :parent nil)
    (unwind-protect
         (multiple-value-prog1 (funcall thunk)
           (setf ok t))
      (setf (task-status task) (if ok :succeeded :failed))
      (%emit :task-end :task name :status (task-status task)))))

(defmacro top-level (&body body)
  "Run BODY as the root task of a task tree, in the calling thread, and
return its values.  Tasks started inside (PURSUE, PAR, …) have it as their
ancestor; their failures reach BODY's caller as ordinary conditions.  PURSUE
and PAR also work without TOP-LEVEL."
  `(%call-as-top-level '(top-level) (lambda () ,@body)))
