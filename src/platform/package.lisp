;;;; The robot protocol every backend (simulated, ROS) implements.

(defpackage #:assembly.platform
  (:use #:cl #:assembly.core #:assembly.transforms)
  (:import-from #:assembly.fluents #:make-fluent #:value)
  (:import-from #:assembly.language #:define-task-variable)
  (:import-from #:assembly.designators #:process-module)
  (:export
   ;; robots
   #:robot #:*robot* #:robot-name
   #:measured-gripper-pose #:commanded-gripper-pose #:held-object
   #:robot-time #:robot-sleep #:zero-wrench-sensor #:robot-wrench-fluent
   #:sensor-frame-pose #:no-robot
   ;; wrenches
   #:wrench #:make-wrench #:wrench-p #:wrench-force #:wrench-torque
   #:wrench-stamp #:wrench-frame #:+zero-wrench+ #:wrench-
   #:aggregate-force #:force-magnitude #:torque-magnitude
   #:*wrench-state-fluent* #:wrench-sensor-state
   #:software-zero #:make-software-zero #:software-zero-offset #:reset-software-zero
   ;; logging backend
   #:logging-robot #:logged-motions))
