;;;; The sim's typed failures.  Where the designators layer defines the
;;;; shared MOTION-FAILURE / UNREACHABLE-GOAL (docs/interfaces.md), ours are
;;;; subclasses of them, so plans catch the shared names.

(in-package #:assembly.sim)

(eval-when (:compile-toplevel :load-toplevel :execute)
  (defun %shared-condition (name fallback)
    "The symbol NAME of assembly.designators when that names a condition
class, else FALLBACK."
    (let* ((package (find-package (if (string= name "FLUENT-INACTIVE")
                                      '#:assembly.fluents '#:assembly.designators)))
           (sym (and package (find-symbol name package))))
      (if (and sym (find-class sym nil)) sym fallback)))
  (defun %parents (name)
    "(GRIPPER-MOTION-FAILURE) plus the shared condition NAME when it exists."
    (let ((shared (%shared-condition name nil)))
      (if shared (list 'gripper-motion-failure shared) (list 'gripper-motion-failure)))))

(define-condition gripper-motion-failure (#.(%shared-condition "MOTION-FAILURE" 'plan-failure))
  ((motion :initarg :motion :initform nil :reader gripper-motion-failure-motion)
   (reason :initarg :reason :initform nil :reader gripper-motion-failure-reason))
  (:report (lambda (c s)
             (format s "Simulated gripper motion ~@[~S ~]failed~@[: ~A~]"
                     (gripper-motion-failure-motion c) (gripper-motion-failure-reason c))))
  (:documentation "A motion of the simulated robot failed.  MOTION names it
(a keyword such as :PUSHING), REASON says why.  A PLAN-FAILURE."))

(define-condition unreachable-gripper-goal #.(%parents "UNREACHABLE-GOAL")
  ((goal :initarg :goal :reader unreachable-gripper-goal-goal))
  (:report (lambda (c s)
             (format s "Goal ~S of motion ~S is unreachable~@[: ~A~]; the robot did not move"
                     (unreachable-gripper-goal-goal c) (gripper-motion-failure-motion c)
                     (gripper-motion-failure-reason c))))
  (:documentation "A goal outside the arm's workspace, or not a finite pose at
all (GOAL holds what was given).  Signalled before anything moves."))

(define-condition wrench-sensor-silent #.(%parents "FLUENT-INACTIVE")
  ((last-frame :initarg :last-frame :reader wrench-sensor-silent-last-frame)
   (at :initarg :at :reader wrench-sensor-silent-at))
  (:report (lambda (c s)
             (format s "The wrench sensor fell silent during ~S: last frame at ~,4F s, ~
                        stopped at ~,4F s (simulated)"
                     (gripper-motion-failure-motion c) (wrench-sensor-silent-last-frame c)
                     (wrench-sensor-silent-at c))))
  (:documentation "No valid wrench frame arrived for two sensor periods of
simulated time while a contact motion ran; the gripper was stopped where it
was.  LAST-FRAME and AT are simulated times."))

(define-condition grasp-failed (gripper-motion-failure)
  ((object :initarg :object :reader grasp-failed-object))
  (:report (lambda (c s)
             (format s "Could not grasp ~S: ~A" (grasp-failed-object c)
                     (gripper-motion-failure-reason c))))
  (:documentation "The object to grasp is not between the fingertips (in the
true world), or the gripper already holds something."))

(define-condition invalid-wrench-frame (assembly-condition)
  ((values :initarg :values :reader invalid-wrench-frame-values)
   (stamp :initarg :stamp :reader invalid-wrench-frame-stamp))
  (:report (lambda (c s)
             (format s "Rejected a wrench frame with non-finite components at ~,4F s; ~
                        the wrench fluent keeps its last good value"
                     (invalid-wrench-frame-stamp c))))
  (:documentation "SIGNALled (not an error: unhandled it returns) when the
sensor delivers a NaN/infinite frame.  The frame is dropped and the wrench
fluent keeps its last good value; handlers may count or log it."))

(define-condition unknown-sim-object (assembly-error)
  ((name :initarg :name :reader unknown-sim-object-name))
  (:report (lambda (c s) (format s "No object named ~S in the simulated world"
                                 (unknown-sim-object-name c))))
  (:documentation "A motion or query named an object the true world lacks."))
