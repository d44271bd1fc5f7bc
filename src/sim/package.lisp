;;;; The embedded simulated robot: a ground-truth Bullet twin of the scene,
;;;; a compliant gripper and a wrench sensor model.  See docs/interfaces.md
;;;; ("assembly.sim") for the API the plans use.

(defpackage #:assembly.sim
  (:use #:cl #:assembly.core)
  (:local-nicknames (#:tf #:assembly.transforms) (#:bullet #:assembly.bullet)
                    (#:fl #:assembly.fluents) (#:platform #:assembly.platform)
                    (#:desig #:assembly.designators) (#:belief #:assembly.belief))
  (:export
   ;; random numbers
   #:rng #:make-rng #:rng-next-u64 #:rng-uniform #:rng-uniform-range
   #:rng-gaussian #:rng-bernoulli
   ;; clock
   #:sim-clock #:make-sim-clock #:clock-now #:clock-advance #:clock-pace
   #:clock-restart-pacing
   ;; sensor model
   #:wrench-vector #:make-wrench-vector #:wrench-vector-finite-p
   #:sensor-config #:make-sensor-config #:sensor-period
   #:sensor-config-rate-hz #:sensor-config-force-noise #:sensor-config-torque-noise
   #:sensor-config-force-drift #:sensor-config-torque-drift
   #:sensor-config-lowpass-hz #:sensor-config-latency
   #:sensor-config-stutter-probability #:sensor-config-stutter-frames
   #:sensor-config-nan-probability #:sensor-config-nan-times
   #:sensor-config-death-time
   #:sensor-model #:make-sensor-model #:sensor-feed #:sensor-kill #:sensor-dead-p
   #:sensor-model-frames #:sensor-model-dropped #:sensor-model-nan-frames
   #:sensor-model-config
   ;; conditions
   #:gripper-motion-failure #:gripper-motion-failure-motion #:gripper-motion-failure-reason
   #:unreachable-gripper-goal #:unreachable-gripper-goal-goal
   #:wrench-sensor-silent #:wrench-sensor-silent-last-frame #:wrench-sensor-silent-at
   #:grasp-failed #:grasp-failed-object
   #:invalid-wrench-frame #:invalid-wrench-frame-values #:invalid-wrench-frame-stamp
   #:unknown-sim-object #:unknown-sim-object-name
   ;; the simulation
   #:sim #:make-sim #:destroy-sim #:with-sim #:sim-time #:sim-clock #:sim-sensor
   #:sim-sensor-config #:sim-wrist-config #:sim-errors #:sim-held #:sim-steps
   #:sim-commanded-pose #:sim-sensor-timeout #:sim-hand-inertia #:sim-last-frame-time
   #:truth-object-name
   #:true-object-pose #:true-object-names #:believed-pose
   #:scene-errors #:make-scene-errors #:scene-errors-localisation
   #:scene-errors-object-offsets #:scene-errors-grasp-offset
   #:tool->wrist #:wrist->tool #:true-wrench #:sensor-pose #:measured-tool-pose
   #:actual-hand-tool-pose
   #:sim-idle #:sim-move-gripper #:check-goal
   #:sim-zero-sensor #:sim-record-trace #:sim-set-opening #:sim-grasp #:sim-release
   #:sim-detect #:sim-move-base #:held-true-pose #:sim-grasp-slipped #:sim-hand-mass
   #:sim-contact-stiffness #:sim-grasp-slip-force #:sim-grasp-slip-torque
   ;; the platform robot
   #:sim-robot #:make-sim-robot #:destroy-sim-robot #:with-sim-robot #:call-with-sim-robot
   #:sim-robot-sim #:sim-robot-belief #:sim-robot-wrench-fluent #:sim-robot-gripper-object
   #:fill-belief
   ;; presets
   #:sensor-preset #:wrist-preset #:+sensor-presets+ #:preset-value
   #:wrist-config #:make-wrist-config #:wrist-config-mode #:wrist-config-linear-stiffness
   #:wrist-config-angular-stiffness #:wrist-config-damping-ratio))
