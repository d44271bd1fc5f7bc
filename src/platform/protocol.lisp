;;;; The robot protocol.  A robot is a process module (it executes motion
;;;; designators with PM-EXECUTE) that also reports its gripper pose, its
;;;; clock and its wrench sensor.  Backends: assembly.sim (the embedded
;;;; simulated robot) and assembly.ros (a real robot over ROS 1).

(in-package #:assembly.platform)

(define-condition no-robot (assembly-error) ()
  (:report "No robot is active: bind *ROBOT* (e.g. with WITH-SIM-ROBOT) first.")
  (:documentation "A robot operation was asked for while *ROBOT* is NIL."))

(define-task-variable *robot* nil
  "The active robot backend (a ROBOT), inherited by child tasks.")

(defclass robot (process-module)
  ((name :initarg :name :initform :robot :reader robot-name))
  (:documentation "Base class of robot backends.  Subclasses implement
PM-EXECUTE for the motion vocabulary (docs/interfaces.md) and the generics
below."))

(defun %robot (robot)
  (or robot (error 'no-robot)))

(defgeneric measured-gripper-pose (robot)
  (:documentation "The tool-frame pose in :map as the robot's encoders report
it (not the commanded one).  Safe from any thread; does not block."))

(defgeneric commanded-gripper-pose (robot)
  (:documentation "The tool-frame pose in :map the robot was last commanded to."))

(defgeneric sensor-frame-pose (robot)
  (:documentation "The pose of the wrench sensor frame in :map (measured).
Wrenches in *WRENCH-STATE-FLUENT* are expressed in this frame."))

(defgeneric held-object (robot)
  (:documentation "The name (a keyword) of the object the gripper holds, or NIL."))

(defgeneric robot-time (robot)
  (:documentation "Seconds on ROBOT's clock: simulated time for the simulated
robot, wall time (ROS time) for a real one."))

(defgeneric robot-sleep (robot seconds)
  (:documentation "Block the calling task for SECONDS of ROBOT's clock.
Preemptible like any blocking call."))

(defgeneric zero-wrench-sensor (robot)
  (:documentation "Tare the wrench sensor of ROBOT so that the current load
reads zero.  Blocks until done; returns :HARDWARE or :SOFTWARE to say which
way it zeroed (a backend falls back to software offset subtraction when the
driver's zeroing service fails)."))

(defgeneric robot-wrench-fluent (robot)
  (:documentation "The fluent ROBOT publishes wrenches to.")
  (:method ((robot robot)) *wrench-state-fluent*))

(defmethod robot-time ((robot robot))
  (monotonic-seconds))

(defmethod robot-sleep ((robot robot) seconds)
  (sleep (check-finite seconds 'seconds 'robot-sleep)))

(defmethod robot-time ((robot null)) (%robot robot))
(defmethod measured-gripper-pose ((robot null)) (%robot robot))
(defmethod commanded-gripper-pose ((robot null)) (%robot robot))
(defmethod zero-wrench-sensor ((robot null)) (%robot robot))
