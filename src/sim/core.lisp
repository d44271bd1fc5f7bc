;;;; The state of one simulation: the true world, the hand on its wrist, the
;;;; simulated clock and the wrench sensor model.  The platform robot
;;;; (robot.lisp) wraps one of these; tests and benchmarks may use it bare.

(in-package #:assembly.sim)

(defstruct (sim (:constructor %make-sim))
  "One simulated robot in its true world.  All physics happens under LOCK
(recursive), in the thread that runs a motion; readers (poses, time) may
call from any thread."
  (lock (bt:make-recursive-lock "sim world"))
  ;; threads waiting for simulated time another thread is stepping
  (tick-lock (sb-thread:make-mutex :name "sim ticks"))
  (tick-queue (sb-thread:make-waitqueue :name "sim ticks"))
  (sleepers 0 :type fixnum)
  (physics-world nil)
  (objects (make-hash-table :test 'eq))
  (clock (make-sim-clock))
  (physics-dt 1d-3 :type double-float)
  (control-dt 4d-3 :type double-float)
  (seed 0)
  ;; configuration
  (sensor-config nil)
  (wrist-config nil)
  (friction 0.5d0 :type double-float)
  (grasp-slip-force nil)                  ; N, or NIL: a rigid grasp
  (grasp-slip-torque nil)                 ; N·m about the closing axis, or NIL
  (contact-stiffness nil)                 ; N/m per contact point, or NIL: rigid contacts
  (contact-damping 0d0 :type double-float)
  (errors nil)
  (hand-mass 0.8d0 :type double-float)
  (flange 0.1d0 :type double-float)       ; wrist (sensor) origin behind the tool frame
  (max-speed 0.05d0 :type double-float)   ; m/s of the tool origin
  (max-angular-speed 0.5d0 :type double-float)
  (max-acceleration 0.5d0 :type double-float)        ; m/s² of the tool origin
  (max-angular-acceleration 5d0 :type double-float)  ; rad/s²
  (base-pose nil)
  (reach 1.3d0 :type double-float)
  ;; the hand
  (wrist-body nil) (hand-body nil) (hand-shape nil) (constraint nil)
  (opening 0.08d0 :type double-float)
  (held nil)                              ; truth-object held, or NIL
  (held-relative nil)                     ; its pose in the wrist frame (true)
  (grasp-body nil)                        ; the held object's own body (slipping grasp)
  (grasp-joint nil)                       ; its joint to the hand
  (grasp-state (make-array 6 :element-type 'double-float :initial-element 0d0)
   :type (simple-array double-float (6))) ; slip set points per joint axis
  (grasp-slipped 0d0 :type double-float)  ; total slip since the grasp (m + rad)
  (grasp-feedback (make-feedback-buffer) :type feedback-buffer)
  (commanded-pose nil)
  (wrist-pose nil)                        ; the kinematic wrist's pose (immutable; any thread reads)
  (hand-inertia nil)
  ;; the sensor
  (sensor nil)
  (sink nil)                              ; (lambda (stamp vector)) per frame
  (last-frame-time 0d0 :type double-float)
  (sensor-timeout 1.5d0 :type double-float) ; in sensor periods
  (zero (make-wrench-vector))             ; software zero offset
  (last-raw nil)                          ; last valid raw frame vector
  (published 0 :type fixnum)              ; valid frames handed to the sink so far
  (trace nil)                             ; when a list head cons, frames pushed into its CDR
  (steps 0 :type fixnum)
  ;; per-step scratch buffers (stepping thread only)
  (feedback-buffer (make-feedback-buffer) :type feedback-buffer)
  (wrist-buffer (make-pose-buffer) :type pose-buffer)
  (hand-buffer (make-pose-buffer) :type pose-buffer)
  (wrench-buffer (make-wrench-vector) :type wrench-vector)
  (extras '()))                           ; plist of lazily made helpers

(defun sim-time (sim)
  "Simulated seconds on SIM's clock.  Any thread."
  (clock-now (sim-clock sim)))
