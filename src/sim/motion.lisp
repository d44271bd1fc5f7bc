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
         (incf (sim-published sim))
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
      (when wrist-pose
        (phys-set-pose (sim-wrist-body sim) wrist-pose)
        (setf (sim-wrist-pose sim) wrist-pose))
      (phys-step (sim-physics-world sim) dt)
      (when (sim-grasp-joint sim) (%grasp-slip sim))
      (incf (sim-steps sim))
      (let ((now (clock-advance (sim-clock sim) dt)))
        (sensor-feed (sim-sensor sim) now (true-wrench sim (sim-wrench-buffer sim)))))))

(defun %sensor-silent-p (sim)
  "True when no valid frame came for SENSOR-TIMEOUT periods (1.5 by default:
frames are exactly periodic in simulated time, so one missing frame is
enough, and a death is noticed less than two periods after it)."
  (> (- (sim-time sim) (sim-last-frame-time sim))
     (* (sim-sensor-timeout sim) (sensor-period (sim-sensor-config sim)))))

(defun %tick (sim)
  "Wake the threads waiting in SIM-IDLE for simulated time (the stepping
thread calls this every control period and when it lets go of the world)."
  (when (plusp (sim-sleepers sim))
    (sb-thread:with-mutex ((sim-tick-lock sim))
      (sb-thread:condition-broadcast (sim-tick-queue sim)))))

(defun sim-idle (sim seconds)
  "Let SECONDS of simulated time pass with the wrist held still (the world
keeps running: the hand settles, the sensor publishes).  When no other
thread is stepping the world, this thread steps it, a control period at a
time; while another thread runs a motion, it waits for that thread's
simulated time instead (so a ROBOT-SLEEP in one branch of a PURSUE can end
a motion in another).  Blocks the caller; preemptible between steps; paced
when the clock has a real-time factor."
  (let* ((seconds (check-finite seconds 'seconds 'sim-idle))
         (half-step (* 0.5d0 (sim-physics-dt sim)))
         (target (+ (sim-time sim) seconds))
         (chunk (max 1 (round (sim-control-dt sim) (sim-physics-dt sim))))
         (lock (sim-lock sim))
         (first t))
    (declare (ignorable lock))
    (flet ((done-p () (>= (+ (sim-time sim) half-step) target))
           (step-chunk ()
             (when first (clock-restart-pacing (sim-clock sim)) (setf first nil))
             (loop repeat chunk until (>= (+ (sim-time sim) half-step) target)
                   do (%physics-step sim nil))
             (clock-pace (sim-clock sim))))
      (loop until (done-p)
            do (let ((stepped nil))
                 (sb-thread:with-recursive-lock (lock :wait-p nil)
                   (setf stepped t)
                   (step-chunk))
                 (unless stepped
                   ;; another thread is stepping: wait for its ticks
                   (sb-thread:with-mutex ((sim-tick-lock sim))
                     (incf (sim-sleepers sim))
                     (unwind-protect
                          (sb-thread:condition-wait (sim-tick-queue sim) (sim-tick-lock sim)
                                                    :timeout 0.01)
                       (decf (sim-sleepers sim))))))))))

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

(defun %segment-time (sim from to)
  "Seconds the segment FROM → TO takes at the robot's full speeds."
  (multiple-value-bind (metres radians) (tf:pose-distance from to)
    (max (/ metres (sim-max-speed sim)) (/ radians (sim-max-angular-speed sim)))))

(defun %ramp-time (sim)
  "Seconds to reach full speed from rest at the robot's acceleration limits."
  (max 1d-9 (/ (sim-max-speed sim) (sim-max-acceleration sim))
       (/ (sim-max-angular-speed sim) (sim-max-angular-acceleration sim))))

(defun %profile (total ramp)
  "A trapezoidal time scaling of a path that takes TOTAL seconds at full
speed, accelerating and decelerating over RAMP seconds (a triangle when the
path is too short to reach full speed).  Returns (values duration
progress-function), the function mapping time to path time in [0, TOTAL]."
  (if (>= total ramp)
      (let ((duration (+ total ramp)))
        (values duration
                (lambda (time)
                  (cond ((<= time ramp) (/ (* time time) (* 2 ramp)))
                        ((<= time (- duration ramp)) (+ (* 0.5d0 ramp) (- time ramp)))
                        (t (let ((left (- duration time)))
                             (- total (/ (* left left) (* 2 ramp)))))))))
      (let ((duration (* 2 (sqrt (* total ramp)))))
        (values duration
                (lambda (time)
                  (if (<= time (* 0.5d0 duration))
                      (/ (* time time) (* 2 ramp))
                      (let ((left (- duration time)))
                        (- total (/ (* left left) (* 2 ramp))))))))))

(defun %interpolate (from to s)
  (tf:make-pose (tf:v+ (tf:origin from) (tf:v* (tf:v- (tf:origin to) (tf:origin from)) s))
                (tf:slerp (tf:orientation from) (tf:orientation to) s)))

(defun %guard-true-p (guard)
  (if (functionp guard) (funcall guard) (fl:value guard)))

(defun sim-move-gripper (sim poses &key (motion :reaching) watch-sensor guard)
  "Move the tool frame of SIM through the list POSES (tool-frame poses in
:map), in simulated time: straight segments at the robot's maximum speeds,
accelerating from rest at the start and braking to rest at the last pose
within the acceleration limits (via poses are passed at speed).  Every
pose is checked first (UNREACHABLE-GRIPPER-GOAL, the robot does not move).  Collisions are physical: the compliant hand deflects
and the sensor feels it.  With WATCH-SENSOR (contact motions) the motion
stops and signals WRENCH-SENSOR-SILENT when no valid frame came for two
sensor periods.  GUARD, NIL or a fluent (or a function of no arguments),
makes a guarded motion: it is checked after every physics step that
published a frame, and the motion stops in the step in which it is true —
in simulated time, like a robot controller's force-threshold stop, however
late the watching thread is scheduled.  Blocks the caller; evaporating it
stops the gripper where it is.  Returns the measured tool pose at the end
and, as second value, :GUARD when the guard stopped it (else NIL)."
  (unless (listp poses)
    (error 'unreachable-gripper-goal :motion motion :goal poses :reason "not a list of poses"))
  (dolist (p poses) (check-goal sim p motion))
  (bt:with-recursive-lock-held ((sim-lock sim))
    (clock-restart-pacing (sim-clock sim))
    (let ((clock (sim-clock sim))
          (ticks-per-control (max 1 (round (sim-control-dt sim) (sim-physics-dt sim))))
          (steps 0)
          (guarded nil)
          (seen (sim-published sim)))
      (unwind-protect
           (let* ((start (wrist->tool sim (phys-pose (sim-wrist-body sim))))
                  (points (coerce (cons start poses) 'vector))
                  (times (let ((acc 0d0))
                           (coerce (cons 0d0 (loop for (a b) on (cons start poses) while b
                                                   collect (incf acc (%segment-time sim a b))))
                                   'vector)))
                  (total (aref times (1- (length times))))
                  (dt (sim-physics-dt sim))
                  (k 0))
             (when (and guard (%guard-true-p guard))
               (setf guarded :guard))
             (multiple-value-bind (duration progress) (%profile total (%ramp-time sim))
               (loop with n = (max 1 (ceiling duration dt))
                     for i from 1 to n
                     until guarded
                     do (let ((p (if (= i n) total (min total (funcall progress (* i dt))))))
                          ;; the segment holding path time P (path time only grows)
                          (loop while (and (< (+ k 2) (length points)) (> p (aref times (1+ k))))
                                do (incf k))
                          (when (< (1+ k) (length points))
                            (setf (sim-commanded-pose sim) (aref points (1+ k))))
                          (let* ((span (- (aref times (1+ k)) (aref times k)))
                                 (u (if (plusp span) (min 1d0 (/ (- p (aref times k)) span)) 1d0))
                                 (goal (if (< (1+ k) (length points))
                                           (%interpolate (aref points k) (aref points (1+ k)) u)
                                           (aref points k))))
                            (%physics-step sim (tool->wrist sim goal))))
                        (incf steps)
                        (when (and watch-sensor (%sensor-silent-p sim))
                          (error 'wrench-sensor-silent
                                 :motion motion :last-frame (sim-last-frame-time sim)
                                 :at (sim-time sim)))
                        (when (and guard (/= seen (sim-published sim)))
                          (setf seen (sim-published sim))
                          (when (%guard-true-p guard)
                            (setf guarded :guard)))
                        (when (zerop (mod steps ticks-per-control))
                          (%tick sim)
                          (clock-pace clock)))))
        ;; normal end, failure or evaporation: hold the wrist where it is, so
        ;; the next step gives it zero velocity
        (sb-sys:without-interrupts
          (phys-set-pose (sim-wrist-body sim) (sim-wrist-pose sim)))
        (%tick sim))
      (values (measured-tool-pose sim) guarded))))

(defun sim-move-base (sim pose)
  "Drive SIM's base to POSE (in :map) in simulated time; the arm keeps its
pose relative to the base, so the gripper travels along (physically: it can
hit things on the way).  The reach is then measured from the new base.
Signals UNREACHABLE-GRIPPER-GOAL (nothing moves) for a non-pose.  Returns
the new base pose."
  (unless (typep pose 'tf:pose)
    (error 'unreachable-gripper-goal :motion :going :goal pose :reason "not a pose"))
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let* ((old (sim-base-pose sim))
           (tool (measured-tool-pose sim))
           (new-tool (tf:transform-pose (tf:transform* (tf:pose->transform pose)
                                                       (tf:transform-inv (tf:pose->transform old)))
                                        tool)))
      (setf (sim-base-pose sim) pose)
      (handler-bind ((unreachable-gripper-goal
                       (lambda (c) (declare (ignore c)) (setf (sim-base-pose sim) old))))
        (check-goal sim new-tool :going))
      (sim-move-gripper sim (list new-tool) :motion :going)
      pose)))
