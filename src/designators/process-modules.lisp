;;;; Process modules: the backends that execute complete motion designators
;;;; (thesis 2.8.2: "each Motion Designator is mapped by so-called process
;;;; modules to platform-dependent implementations").  A robot backend is a
;;;; PROCESS-MODULE subclass with a PM-EXECUTE method; WITH-PROCESS-MODULES-
;;;; RUNNING makes it active for a dynamic extent (inherited by child tasks);
;;;; the rule MATCHING-PROCESS-MODULE picks the one that runs a motion.

(in-package #:assembly.designators)

(define-condition motion-failure (plan-failure)
  ((motion :initarg :motion :initform nil :reader motion-failure-motion)
   (reason :initarg :reason :initform nil :reader motion-failure-reason))
  (:report (lambda (c s)
             (format s "Motion ~S failed~@[: ~A~]"
                     (motion-failure-motion c) (motion-failure-reason c))))
  (:documentation "A process module could not complete MOTION (a designator
or a keyword naming its type); REASON says why.  A PLAN-FAILURE."))

(define-condition unreachable-goal (motion-failure)
  ((goal :initarg :goal :initform nil :reader unreachable-goal-goal))
  (:report (lambda (c s)
             (format s "Goal ~S of motion ~S is unreachable~@[: ~A~]"
                     (unreachable-goal-goal c) (motion-failure-motion c)
                     (motion-failure-reason c))))
  (:documentation "The goal (a pose, usually) of a motion is outside what the
robot can reach.  A MOTION-FAILURE."))

(define-condition no-process-module (assembly-error)
  ((motion :initarg :motion :reader no-process-module-motion))
  (:report (lambda (c s)
             (format s "No running process module can execute ~S (active: ~S)"
                     (no-process-module-motion c) *process-modules*)))
  (:documentation "PERFORM got a motion no active process module accepts:
wrap the plan in WITH-PROCESS-MODULES-RUNNING."))

(defclass process-module ()
  ((name :initarg :name :initform nil :reader process-module-name))
  (:documentation "A backend executing motion designators.  Subclasses
implement PM-EXECUTE (and may refine PM-CAN-EXECUTE-P, PM-START, PM-STOP)."))

(defgeneric pm-execute (pm motion)
  (:documentation "Execute the complete motion designator MOTION on PM and
return its result (the perceived pose for :DETECTING, else anything).
Blocks the calling thread until the motion is done.  Preemptible: when the
calling task is evaporated the unwind passes through PM-EXECUTE, which must
stop the motion where the robot is.  Failures are signalled as plan failures
(MOTION-FAILURE, UNREACHABLE-GOAL or subclasses)."))

(defgeneric pm-can-execute-p (pm motion)
  (:documentation "True when PM accepts MOTION (used by the default
MATCHING-PROCESS-MODULE rule).  Default: true.")
  (:method ((pm process-module) motion) (declare (ignore motion)) t))

(defgeneric pm-start (pm)
  (:documentation "Called when WITH-PROCESS-MODULES-RUNNING activates PM.
Default: nothing.")
  (:method ((pm process-module)) nil))

(defgeneric pm-stop (pm)
  (:documentation "Called when the extent of WITH-PROCESS-MODULES-RUNNING
that activated PM ends (also by a non-local exit).  Default: nothing.")
  (:method ((pm process-module)) nil))

(define-task-variable *process-modules* '()
  "The active process modules, innermost first.  Bound by
WITH-PROCESS-MODULES-RUNNING; child tasks inherit it.")

(defun call-with-process-modules-running (pms thunk)
  (dolist (pm pms)
    (unless (typep pm 'process-module)
      (error 'invalid-argument :name 'process-module :value pm
                               :expected "a PROCESS-MODULE instance")))
  (let ((started '()))
    (unwind-protect
         (progn
           (dolist (pm pms) (pm-start pm) (push pm started))
           (let ((*process-modules* (append pms *process-modules*)))
             (funcall thunk)))
      (dolist (pm started) (pm-stop pm)))))

(defmacro with-process-modules-running ((&rest pms) &body body)
  "Run BODY with the process modules PMS (forms evaluating to PROCESS-MODULE
instances) active, before any already active.  PERFORM of a motion inside
BODY -- also in tasks BODY starts -- runs on one of them.  PM-START is
called on entry and PM-STOP on exit."
  `(call-with-process-modules-running (list ,@pms) (lambda () ,@body)))

(def-prolog-handler active-process-module (?pm)
  (mapcar #'list *process-modules*))

(def-fact-group process-modules (matching-process-module)
  (<- (matching-process-module ?motion ?pm)
      (active-process-module ?pm) (lisp-pred pm-can-execute-p ?pm ?motion)))

(defun find-process-module (motion)
  (let ((s (prolog '(matching-process-module ?m ?pm) `((?m . ,motion)))))
    (if s
        (var-value '?pm (lazy-car s))
        (error 'no-process-module :motion motion))))

;;; A process module for tests: it records what it receives.

(defclass logging-process-module (process-module)
  ((received :initform '() :accessor %received)
   (aborted :initform '() :accessor %aborted)
   (types :initarg :types :initform nil :reader %types)
   (duration :initarg :duration :initform nil :reader %duration)
   (fail-when :initarg :fail-when :initform nil :reader %fail-when)
   (on-start :initarg :on-start :initform nil :reader %on-start)
   (lock :initform (bt:make-lock "logging process module") :reader %lock)
   (cv :initform (bt:make-condition-variable) :reader %cv))
  (:default-initargs :name :logging)
  (:documentation "Records every motion designator it executes.  Initargs:
:TYPES (motion types it accepts, NIL = all), :DURATION (seconds each motion
blocks, NIL = none), :FAIL-WHEN (a function of the motion returning a
condition to signal instead of succeeding, or NIL), :ON-START (a function of
the motion called when it starts).  A motion unwound before its duration is
over (evaporation) is recorded by PM-ABORTED."))

(defun pm-received (pm)
  "The motions the logging process module PM received, oldest first."
  (bt:with-lock-held ((%lock pm)) (reverse (%received pm))))

(defun pm-aborted (pm)
  "The motions of PM that were unwound before they finished, oldest first."
  (bt:with-lock-held ((%lock pm)) (reverse (%aborted pm))))

(defmethod pm-can-execute-p ((pm logging-process-module) motion)
  (or (null (%types pm)) (member (desig-prop-value motion :type) (%types pm))))

(defmethod pm-execute ((pm logging-process-module) motion)
  (bt:with-lock-held ((%lock pm)) (push motion (%received pm)))
  (let ((done nil))
    (unwind-protect
         (progn
           (when (%on-start pm) (funcall (%on-start pm) motion))
           (when (%duration pm)
             (let ((deadline (+ (monotonic-seconds) (%duration pm))))
               (bt:with-lock-held ((%lock pm))
                 (loop for left = (- deadline (monotonic-seconds))
                       while (plusp left)
                       do (bt:condition-wait (%cv pm) (%lock pm) :timeout left)))))
           (let ((failure (and (%fail-when pm) (funcall (%fail-when pm) motion))))
             (setf done t)             ; a failure is not an abort
             (when failure (error failure)))
           (if (eq (desig-prop-value motion :type) :detecting)
               (list :detected (desig-prop-value motion :object))
               motion))
      (unless done
        (bt:with-lock-held ((%lock pm)) (push motion (%aborted pm)))))))
