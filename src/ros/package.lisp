;;;; The ROS 1 backend: a robot driven over roslisp.  Nothing else in the
;;;; library loads roslisp; message packages are used package-qualified
;;;; (they export names like X, WRENCH and POSE that would clash).

(defpackage #:assembly.ros
  (:use #:cl #:assembly.core #:assembly.transforms)
  (:import-from #:assembly.fluents #:make-fluent #:value #:pulse)
  (:import-from #:assembly.platform
                #:robot #:*wrench-state-fluent* #:make-wrench #:wrench
                #:wrench-force #:wrench-torque #:wrench-stamp #:wrench-frame
                #:measured-gripper-pose #:commanded-gripper-pose #:held-object
                #:robot-time #:zero-wrench-sensor #:sensor-frame-pose
                #:make-software-zero #:reset-software-zero #:wrench-sensor-state)
  (:documentation "ROS 1 backend over roslisp: the wrench topic into
*WRENCH-STATE-FLUENT*, sensor zeroing through a service with a software
fallback, a TF buffer of our own, RViz markers, a Cartesian motion-goal
protocol, and the simulated robot as a ROS node.  See docs/interfaces.md,
section assembly.ros.")
  (:export
   ;; conditions
   #:ros-error #:master-unreachable #:master-unreachable-uri
   #:master-unreachable-reason
   #:ros-connection-lost #:ros-connection-lost-what
   #:wrench-stream-lost #:wrench-stream-lost-silence
   #:transform-unavailable #:transform-unavailable-target
   #:transform-unavailable-source #:transform-unavailable-reason
   #:bad-motion-message #:bad-motion-message-text
   #:motion-goal-failed #:motion-goal-failed-status #:motion-goal-failed-reason
   #:child-process-failed
   ;; child processes and a private master (test harness, benchmarks)
   #:free-port #:child-process #:start-child-process #:stop-child-process
   #:child-process-pid #:child-process-alive-p #:kill-child-process #:live-children
   #:start-master #:stop-master #:master-uri-for-port #:master-alive-p
   #:wait-for-master #:with-master #:*ros-scratch-directory*
   #:remove-ros-scratch-directory
   ;; the node in this process
   #:ros-config #:make-ros-config #:ros-config-p #:config-value #:config-from-parameters
   #:start-ros #:stop-ros #:ros-running-p #:*master-connected-fluent*
   #:reconnect-count #:reconnect-now #:label-roslisp-threads #:ensure-ros-home
   ;; conversions
   #:ros-time-now #:msg->pose #:pose->msg #:msg->transform #:transform->msg
   #:msg->wrench #:wrench->msg
   ;; TF
   #:tf-buffer #:make-tf-buffer #:tf-buffer-set #:lookup-transform
   #:can-transform-p #:tf-buffer-frames #:clear-tf-buffer
   #:tf-listener #:start-tf-listener #:stop-tf-listener #:tf-listener-buffer
   #:tf-listener-received #:tf-listener-bad
   #:tf-broadcaster #:make-tf-broadcaster #:broadcast-transforms
   ;; wrench
   #:wrench-subscriber #:start-wrench-subscriber #:stop-wrench-subscriber
   #:wrench-received #:wrench-dropped-stale #:wrench-dropped-non-finite
   #:wrench-last-arrival #:wrench-max-recent-gap #:wrench-connections-closed #:wrench-last-closed
   #:wrench-input-pending-p #:silence-limit #:wake-motion-client #:wrench-raw #:wrench-latencies #:wrench-publisher-connected-p
   #:wrench-subscriber-topic #:wrench-subscriber-fluent
   ;; zeroing
   #:zero-over-ros
   ;; markers
   #:belief-marker-array #:goal-pose-markers #:marker-publisher
   #:make-marker-publisher #:publish-belief #:publish-goal-poses
   #:belief-marker-specs #:publish-belief-state
   ;; scenes
   #:*sim-node-scenes* #:scene-definition #:make-scene-robot #:make-scene-belief
   ;; motion protocol
   #:encode-motion-goal #:decode-motion-goal #:encode-motion-result
   #:decode-motion-result #:motion-goal #:motion-result
   #:make-motion-goal #:motion-goal-client #:motion-goal-id #:motion-goal-motion
   #:motion-goal-frame #:motion-goal-poses #:motion-goal-constraints
   #:motion-goal-collision-mode #:motion-goal-object #:motion-goal-target
   #:motion-goal-pose #:motion-goal-max-velocity
   #:make-motion-result #:motion-result-client #:motion-result-id
   #:motion-result-status #:motion-result-reason #:motion-result-pose
   #:motion-result-detected-pose #:motion-result-held
   #:motion-client #:make-motion-client #:close-motion-client #:motion-client-connected-p
   #:subscription-failed #:send-motion-goal
   #:cancel-motion-goal
   #:motion-server #:start-motion-server #:stop-motion-server
   #:publish-motion-result
   ;; the robot
   #:ros-robot #:make-ros-robot #:close-ros-robot #:motion->goal #:goal->motion
   #:ros-robot-config #:ros-robot-wrench
   #:ros-robot-tf #:ros-robot-motion-client #:ros-robot-markers #:last-zeroing-method
   ;; the simulated robot as a node
   #:run-sim-node #:run-ft-driver #:sim-node-main #:no-wrench-yet #:ros-error-already-running))
