;;;; The embedded simulated robot: a ground-truth Bullet twin of the scene,
;;;; a compliant gripper and a wrench sensor model.  See docs/interfaces.md
;;;; ("assembly.sim") for the API the plans use.

(defpackage #:assembly.sim
  (:use #:cl #:assembly.core)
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
   ;; presets
   #:sensor-preset #:wrist-preset #:+sensor-presets+ #:preset-value
   #:wrist-config #:make-wrist-config #:wrist-config-mode #:wrist-config-linear-stiffness
   #:wrist-config-angular-stiffness #:wrist-config-damping-ratio))
