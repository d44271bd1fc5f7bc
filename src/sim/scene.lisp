;;;; Making a simulation from a preset and a scene, and the gripper's
;;;; discrete actions: zeroing, opening/closing, detecting (grasping and
;;;; releasing are in grasp.lisp).

(in-package #:assembly.sim)

(defun %real-or-nil (value name)
  (and value
       (let ((v (check-finite value name 'make-sim)))
         (unless (plusp v)
           (error 'invalid-argument :name name :value value :expected "NIL or a positive real"))
         v)))

(defun make-sim (&key (sensor :ideal) (seed 0) scene gripper-pose sensor-options
                   wrist-options wrist friction (grasp-slip-force nil slip-p)
                   (grasp-slip-torque nil slip-torque-p)
                   (contact-stiffness nil stiffness-p) (contact-damping nil damping-p)
                   real-time-factor errors localisation-error object-offsets grasp-offset
                   (physics-rate 1000) (max-speed 0.05d0) (max-acceleration 0.5d0)
                   base-pose (reach 1.3d0)
                   (settle 0.3d0) (zero t) sink)
  "A simulation (a SIM) of the robot in the true world of SCENE (a list of
object specs, see world.lisp).  SENSOR names a preset (:IDEAL or
:REALISTIC, see +SENSOR-PRESETS+); SENSOR-OPTIONS and WRIST-OPTIONS are
plists of MAKE-SENSOR-CONFIG / MAKE-WRIST-CONFIG initargs overriding it (or
give WRIST, a WRIST-CONFIG); FRICTION, GRASP-SLIP-FORCE (N; NIL: a rigid
grasp), GRASP-SLIP-TORQUE (N·m), CONTACT-STIFFNESS (N/m per contact point;
NIL: Bullet's rigid contacts) and CONTACT-DAMPING (N·s/m) likewise.  SEED
seeds every random draw.  ERRORS, a SCENE-ERRORS, gives the differences
between truth and belief; otherwise they are drawn from the error arguments
of MAKE-SCENE-ERRORS.  MAX-SPEED (m/s) and MAX-ACCELERATION (m/s²) limit
the tool origin's motion.  GRIPPER-POSE is the initial tool pose (default 0.5 m in
front of the base, 0.4 m up, pointing down).  The hand settles for SETTLE
simulated seconds and, with ZERO, the sensor is tared.  SINK receives every
valid zero-compensated frame (STAMP VECTOR).  Free with DESTROY-SIM."
  (let* ((sensor-config (apply #'sensor-preset sensor sensor-options))
         (wrist-config (or wrist (apply #'wrist-preset sensor wrist-options)))
         (rate (check-finite physics-rate 'physics-rate 'make-sim))
         (sim (%make-sim
               :physics-world (phys-make-world)
               :clock (make-sim-clock :real-time-factor real-time-factor)
               :physics-dt (/ 1d0 rate)
               :seed seed
               :sensor-config sensor-config :wrist-config wrist-config
               :friction (coerce (or friction (preset-value sensor :friction)) 'double-float)
               :grasp-slip-force (%real-or-nil (if slip-p grasp-slip-force
                                                   (preset-value sensor :grasp-slip-force))
                                               'grasp-slip-force)
               :grasp-slip-torque (%real-or-nil (if slip-torque-p grasp-slip-torque
                                                    (preset-value sensor :grasp-slip-torque))
                                                'grasp-slip-torque)
               :contact-stiffness (%real-or-nil (if stiffness-p contact-stiffness
                                                    (preset-value sensor :contact-stiffness))
                                                'contact-stiffness)
               :contact-damping (or (%real-or-nil (if damping-p contact-damping
                                                      (preset-value sensor :contact-damping))
                                                  'contact-damping)
                                    0d0)
               :errors (or errors
                           (make-scene-errors scene :seed seed
                                                :localisation-error localisation-error
                                                :object-offsets object-offsets
                                                :grasp-offset grasp-offset))
               :max-speed (%real-or-nil max-speed 'max-speed)
               :max-acceleration (%real-or-nil max-acceleration 'max-acceleration)
               :base-pose (or base-pose (tf:make-identity-pose))
               :reach (coerce reach 'double-float)
               :sink sink)))
    (handler-bind ((serious-condition (lambda (c) (declare (ignore c)) (destroy-sim sim))))
      (setf (sim-sensor sim) (make-sensor-model sensor-config :seed seed
                                                              :sink (lambda (stamp v)
                                                                      (%on-frame sim stamp v))))
      (dolist (spec scene) (truth-add-object sim spec))
      (make-gripper sim (or gripper-pose
                            (tf:make-pose (tf:make-3d-vector 0.5d0 0d0 0.4d0)
                                          (tf:axis-angle->quaternion
                                           (tf:make-3d-vector 1 0 0) pi))))
      (when (plusp settle) (sim-idle sim settle))
      (when zero (sim-zero-sensor sim)))
    sim))

(defun destroy-sim (sim)
  "Free SIM's Bullet world (idempotent)."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (when (sim-physics-world sim)
      (phys-destroy-world (sim-physics-world sim))
      (setf (sim-physics-world sim) nil (sim-hand-body sim) nil (sim-constraint sim) nil
            (sim-wrist-body sim) nil (sim-grasp-body sim) nil (sim-grasp-joint sim) nil
            (sim-held sim) nil)
      (clrhash (sim-objects sim))))
  nil)

(defmacro with-sim ((var &rest args) &body body)
  "Bind VAR to (MAKE-SIM ARGS…) around BODY and destroy it afterwards."
  `(let ((,var (make-sim ,@args)))
     (unwind-protect (progn ,@body) (destroy-sim ,var))))

(defun sim-zero-sensor (sim &key (frames 1) (settle 0d0))
  "Tare SIM's sensor in software (offset subtraction): with FRAMES 1 the last
valid raw frame becomes the offset subtracted from every later frame; with
more, the wrist is held still while FRAMES new frames arrive and their mean
becomes the offset (less noise).  SETTLE seconds of simulated time are
waited first, so a hand still swinging from the last motion has come to
rest (otherwise its inertial load is tared as an offset).  Tare
where the load should read zero: in free air, or at the push pose just
before contact (the hand's weight is then not counted as contact force).
Returns :SOFTWARE."
  (check-type frames (integer 1 100000))
  (bt:with-recursive-lock-held ((sim-lock sim))
    (when (plusp settle) (sim-idle sim settle))
    (if (= frames 1)
        (when (sim-last-raw sim)
          (setf (sim-zero sim) (copy-seq (sim-last-raw sim))))
        (let ((sum (make-wrench-vector)) (n 0)
              (last (sim-last-raw sim))
              (limit (* 4 frames (sensor-period (sim-sensor-config sim)))))
          (loop with t0 = (sim-time sim)
                while (and (< n frames) (< (- (sim-time sim) t0) limit))
                do (%physics-step sim nil)
                   (let ((raw (sim-last-raw sim)))
                     (unless (eq raw last)
                       (setf last raw)
                       (incf n)
                       (dotimes (i 6) (incf (aref sum i) (aref raw i))))))
          (when (plusp n)
            (dotimes (i 6) (setf (aref sum i) (/ (aref sum i) n)))
            (setf (sim-zero sim) sum)))))
  :software)

(defun sim-record-trace (sim)
  "Start recording every valid published frame of SIM; returns a function of
no arguments that returns the frames so far, oldest first, as (stamp .
6-vector)."
  (let ((head (list :trace)))
    (setf (sim-trace sim) head)
    (lambda () (reverse (cdr head)))))

(defun sim-set-opening (sim width)
  "Open the fingers to WIDTH metres (0 closes them); holding an object they
stay on it.  Rebuilds the hand."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (setf (sim-opening sim) (coerce (max 0d0 (min 0.1d0 width)) 'double-float))
    (%rebuild-hand sim)))

(defun %rebuild-hand (sim)
  (multiple-value-bind (lin ang) (phys-velocity (sim-hand-body sim))
    (build-hand sim :pose (phys-pose (sim-hand-body sim)) :velocity (list lin ang))))

(defun sim-detect (sim name &key (noise-sd 0.001d0) (yaw-sd 0.002d0))
  "What perception reports for the object NAME: its true pose with seeded
Gaussian noise (NOISE-SD metres in x y z, YAW-SD radians of yaw)."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let* ((pose (true-object-pose sim name))
           (rng (or (getf (sim-extras sim) :perception-rng)
                    (setf (getf (sim-extras sim) :perception-rng) (make-rng (sim-seed sim) 3))))
           (o (tf:origin pose)))
      (tf:make-pose (tf:make-3d-vector (+ (tf:x o) (rng-gaussian rng 0d0 noise-sd))
                                       (+ (tf:y o) (rng-gaussian rng 0d0 noise-sd))
                                       (+ (tf:z o) (rng-gaussian rng 0d0 noise-sd)))
                    (tf:q* (tf:axis-angle->quaternion (tf:make-3d-vector 0 0 1)
                                                      (rng-gaussian rng 0d0 yaw-sd))
                           (tf:orientation pose))))))
