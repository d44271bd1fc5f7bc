;;;; Stepping the true world and moving the gripper in simulated time.
;;;;
;;;; Every physics step: drive the wrist, step Bullet, read the joint
;;;; feedback, feed the sensor model, advance the clock.  A step runs with
;;;; interrupts deferred, so evaporating the moving task (an interrupt in
;;;; its thread) lands between steps: the gripper stops where it is and the
;;;; world stays consistent.

(in-package #:assembly.sim)

(defun %on-frame (sim stamp vector)
  "The sensor model's sink: check, compensate, record and hand on a frame."
  (cond ((wrench-vector-finite-p vector)
         (setf (sim-last-raw sim) vector
               (sim-last-frame-time sim) stamp)
         (let ((out (make-wrench-vector)))
           (dotimes (i 6) (setf (aref out i) (- (aref vector i) (aref (sim-zero sim) i))))
           (let ((trace (sim-trace sim)))
             (when trace (push (cons stamp out) (cdr trace))))
           (when (sim-sink sim) (funcall (sim-sink sim) stamp out))))
        (t
         (emit-event :sensor-nan-frame :stamp stamp)
         (signal 'invalid-wrench-frame :values (copy-seq vector) :stamp stamp))))

(defun %physics-step (sim wrist-pose)
  (sb-sys:without-interrupts
    (let ((dt (sim-physics-dt sim)))
      (when wrist-pose (phys-set-pose (sim-wrist-body sim) wrist-pose))
      (phys-step (sim-physics-world sim) dt)
      (incf (sim-steps sim))
      (let ((now (clock-advance (sim-clock sim) dt)))
        (sensor-feed (sim-sensor sim) now (true-wrench sim (sim-wrench-buffer sim)))))))

(defun %sensor-silent-p (sim)
  "True when no valid frame came for SENSOR-TIMEOUT periods (1.5 by default:
frames are exactly periodic in simulated time, so one missing frame is
enough, and a death is noticed less than two periods after it)."
  (> (- (sim-time sim) (sim-last-frame-time sim))
     (* (sim-sensor-timeout sim) (sensor-period (sim-sensor-config sim)))))

(defun sim-idle (sim seconds)
  "Hold the wrist still for SECONDS of simulated time (the world keeps
running: the hand settles, the sensor publishes).  Blocks the caller; paced
when the clock has a real-time factor."
  (let ((seconds (check-finite seconds 'seconds 'sim-idle)))
    (bt:with-recursive-lock-held ((sim-lock sim))
      (clock-restart-pacing (sim-clock sim))
      (loop repeat (max 0 (round seconds (sim-physics-dt sim)))
            for i from 1
            do (%physics-step sim nil)
               (when (zerop (mod i 4)) (clock-pace (sim-clock sim)))))))

(defun check-goal (sim goal motion)
  "Signal UNREACHABLE-GRIPPER-GOAL unless GOAL is a pose within reach."
  (unless (typep goal 'tf:pose)
    (error 'unreachable-gripper-goal :motion motion :goal goal :reason "not a pose"))
  (let* ((base (or (sim-base-pose sim) (tf:make-identity-pose)))
         (d (tf:v- (tf:origin goal) (tf:origin base))))
    (when (> (tf:v-norm (tf:make-3d-vector (tf:x d) (tf:y d) 0)) (sim-reach sim))
      (error 'unreachable-gripper-goal :motion motion :goal goal
                                       :reason (format nil "~,3F m from the base, reach ~,2F m"
                                                       (tf:v-norm d) (sim-reach sim))))
    (unless (< -0.5d0 (tf:z d) 2.5d0)
      (error 'unreachable-gripper-goal :motion motion :goal goal :reason "height out of range"))
    goal))

(defun %segment-steps (sim from to)
  (multiple-value-bind (metres radians) (tf:pose-distance from to)
    (max 1 (ceiling (max (/ metres (sim-max-speed sim))
                         (/ radians (sim-max-angular-speed sim)))
                    (sim-physics-dt sim)))))

(defun %interpolate (from to s)
  (tf:make-pose (tf:v+ (tf:origin from) (tf:v* (tf:v- (tf:origin to) (tf:origin from)) s))
                (tf:slerp (tf:orientation from) (tf:orientation to) s)))

(defun sim-move-gripper (sim poses &key (motion :reaching) watch-sensor)
  "Move the tool frame of SIM through the list POSES (tool-frame poses in
:map), each segment a straight line at the robot's maximum speeds, in
simulated time.  Every pose is checked first (UNREACHABLE-GRIPPER-GOAL, the
robot does not move).  Collisions are physical: the compliant hand deflects
and the sensor feels it.  With WATCH-SENSOR (contact motions) the motion
stops and signals WRENCH-SENSOR-SILENT when no valid frame came for two
sensor periods.  Blocks the caller; evaporating it stops the gripper where
it is.  Returns the measured tool pose at the end."
  (unless (listp poses)
    (error 'unreachable-gripper-goal :motion motion :goal poses :reason "not a list of poses"))
  (dolist (p poses) (check-goal sim p motion))
  (bt:with-recursive-lock-held ((sim-lock sim))
    (clock-restart-pacing (sim-clock sim))
    (let ((clock (sim-clock sim))
          (ticks-per-control (max 1 (round (sim-control-dt sim) (sim-physics-dt sim))))
          (steps 0))
      (unwind-protect
           (let ((from (wrist->tool sim (phys-pose (sim-wrist-body sim)))))
             (dolist (to poses)
               (setf (sim-commanded-pose sim) to)
               (let ((n (%segment-steps sim from to)))
                 (loop for i from 1 to n
                       do (%physics-step sim (tool->wrist sim (%interpolate from to (/ i n))))
                          (incf steps)
                          (when (and watch-sensor (%sensor-silent-p sim))
                            (error 'wrench-sensor-silent
                                   :motion motion :last-frame (sim-last-frame-time sim)
                                   :at (sim-time sim)))
                          (when (zerop (mod steps ticks-per-control))
                            (clock-pace clock))))
               (setf from to)))
        ;; normal end, failure or evaporation: hold the wrist where it is, so
        ;; the next step gives it zero velocity
        (sb-sys:without-interrupts
          (phys-set-pose (sim-wrist-body sim) (phys-pose (sim-wrist-body sim))))))
    (measured-tool-pose sim)))
