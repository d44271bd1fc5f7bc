;;;; Conditions of the ROS backend.  Misuse and a missing master at start
;;;; are ASSEMBLY-ERRORs; faults while a plan runs (lost master, silent
;;;; sensor, a motion the driver aborted) are PLAN-FAILUREs a plan recovers
;;;; from.

(in-package #:assembly.ros)

(define-condition ros-error (assembly-error) ()
  (:documentation "Root of the errors of the ROS backend (misuse, bad setup)."))

(define-condition master-unreachable (ros-error)
  ((uri :initarg :uri :reader master-unreachable-uri)
   (reason :initarg :reason :initform nil :reader master-unreachable-reason))
  (:report (lambda (c s)
             (format s "The ROS master at ~A is not reachable~@[: ~A~]. ~
Start roscore (or point ROS_MASTER_URI / :MASTER-URI at a running master)."
                     (master-unreachable-uri c) (master-unreachable-reason c))))
  (:documentation "Signalled by START-ROS when no master answers at URI.
REASON describes the socket or RPC error."))

(define-condition child-process-failed (ros-error)
  ((command :initarg :command :reader child-process-failed-command)
   (reason :initarg :reason :reader child-process-failed-reason))
  (:report (lambda (c s)
             (format s "Child process ~S failed: ~A"
                     (child-process-failed-command c)
                     (child-process-failed-reason c))))
  (:documentation "A helper process (master, sim node) did not start or did
not become ready in time."))

(define-condition transform-unavailable (plan-failure)
  ((target :initarg :target :reader transform-unavailable-target)
   (source :initarg :source :reader transform-unavailable-source)
   (reason :initarg :reason :reader transform-unavailable-reason))
  (:report (lambda (c s)
             (format s "No transform from ~A to ~A: ~A"
                     (transform-unavailable-source c)
                     (transform-unavailable-target c)
                     (transform-unavailable-reason c))))
  (:documentation "A TF lookup failed: unknown frame, no chain between the
frames, or a time outside the buffered range (too old, or newer than the
newest transform by more than the extrapolation limit)."))

(define-condition ros-connection-lost (plan-failure)
  ((what :initarg :what :reader ros-connection-lost-what))
  (:report (lambda (c s)
             (format s "ROS connection lost: ~A" (ros-connection-lost-what c))))
  (:documentation "The master went away (or restarted) while a plan step
depended on it.  The node reconnects on its own when the master is back;
the plan step that saw the fault fails with this condition."))

(define-condition wrench-stream-lost (ros-connection-lost assembly.fluents:fluent-inactive)
  ((silence :initarg :silence :reader wrench-stream-lost-silence))
  (:report (lambda (c s)
             (format s "The wrench sensor went silent for ~,1F ms (~A)"
                     (* 1000 (wrench-stream-lost-silence c))
                     (ros-connection-lost-what c))))
  (:documentation "No wrench reading arrived for longer than the gate
allows (by default two sensor periods) while a force-guarded motion ran.
SILENCE is the time since the last reading, in seconds.  A FLUENT-INACTIVE
(what FL-GATE signals) as well as a ROS-CONNECTION-LOST."))

(define-condition bad-motion-message (ros-error)
  ((text :initarg :text :reader bad-motion-message-text)
   (reason :initarg :reason :reader bad-motion-message-reason))
  (:report (lambda (c s)
             (format s "Malformed motion-protocol message (~A): ~A"
                     (bad-motion-message-reason c)
                     (let ((tx (bad-motion-message-text c)))
                       (if (> (length tx) 200) (subseq tx 0 200) tx)))))
  (:documentation "A motion goal or result that does not follow the
protocol of docs/interfaces.md (bad JSON, a missing field, a bad value)."))

(eval-when (:compile-toplevel :load-toplevel :execute)
  (defun %motion-failure-class ()
    "The designators layer's shared MOTION-FAILURE when it is defined."
    (if (find-class 'assembly.designators:motion-failure nil)
        'assembly.designators:motion-failure
        'plan-failure)))

(define-condition motion-goal-failed (#.(%motion-failure-class))
  ((status :initarg :status :reader motion-goal-failed-status)
   (reason :initarg :reason :initform "" :reader motion-goal-failed-reason)
   (goal-id :initarg :goal-id :initform nil :reader motion-goal-failed-goal-id))
  (:report (lambda (c s)
             (format s "Motion goal ~@[~D ~]ended ~(~A~)~@[: ~A~]"
                     (motion-goal-failed-goal-id c)
                     (motion-goal-failed-status c)
                     (let ((r (motion-goal-failed-reason c)))
                       (and r (plusp (length r)) r)))))
  (:documentation "The driver answered a motion goal with ABORTED, REJECTED
or an unrequested PREEMPTED, or gave no result in time (STATUS :TIMEOUT),
with its REASON (a string).  A MOTION-FAILURE of the designators layer."))
