;;;; Making a simulation from a preset and a scene, and the gripper's
;;;; discrete actions: zeroing, opening/closing, grasping, releasing,
;;;; detecting.

(in-package #:assembly.sim)

(defun make-sim (&key (sensor :ideal) (seed 0) scene gripper-pose sensor-options
                   wrist-options wrist friction (grasp-slip-force nil slip-p)
                   real-time-factor localisation-error object-offsets grasp-offset
                   (physics-rate 1000) (max-speed 0.05d0) base-pose (reach 1.3d0)
                   (settle 0.3d0) (zero t) sink)
  "A simulation (a SIM) of the robot in the true world of SCENE (a list of
object specs, see world.lisp).  SENSOR names a preset (:IDEAL or
:REALISTIC, see +SENSOR-PRESETS+); SENSOR-OPTIONS and WRIST-OPTIONS are
plists of MAKE-SENSOR-CONFIG / MAKE-WRIST-CONFIG initargs overriding it (or
give WRIST, a WRIST-CONFIG); FRICTION and GRASP-SLIP-FORCE likewise.  SEED
seeds every random draw.  The error arguments are those of
MAKE-SCENE-ERRORS.  GRIPPER-POSE is the initial tool pose (default 0.5 m in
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
               :grasp-slip-force (if slip-p grasp-slip-force
                                     (preset-value sensor :grasp-slip-force))
               :errors (make-scene-errors scene :seed seed
                                                :localisation-error localisation-error
                                                :object-offsets object-offsets
                                                :grasp-offset grasp-offset)
               :max-speed (coerce max-speed 'double-float)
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
            (sim-wrist-body sim) nil)
      (clrhash (sim-objects sim))))
  nil)

(defmacro with-sim ((var &rest args) &body body)
  "Bind VAR to (MAKE-SIM ARGS…) around BODY and destroy it afterwards."
  `(let ((,var (make-sim ,@args)))
     (unwind-protect (progn ,@body) (destroy-sim ,var))))

(defun sim-zero-sensor (sim)
  "Tare SIM's sensor in software: the last valid raw frame becomes the
offset subtracted from every later frame.  Returns :SOFTWARE."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (when (sim-last-raw sim)
      (setf (sim-zero sim) (copy-seq (sim-last-raw sim)))))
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

(defun sim-grasp (sim name &key (tolerance 0.03d0))
  "Grasp the object NAME: it must be (truly) within TOLERANCE metres of the
tool origin.  The object leaves the world and becomes part of the hand, at
its true pose shifted by the scene's grasp offset (tool frame).  Returns
the true pose of the object relative to the tool frame.  Signals
GRASP-FAILED (a plan failure) when it is out of reach of the fingertips."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let* ((object (%truth-object sim name))
           (tool (actual-hand-tool-pose sim))
           (pose (phys-pose (truth-object-body object)))
           (d (tf:v-dist (tf:origin tool) (tf:origin pose))))
      (when (sim-held sim)
        (error 'grasp-failed :motion :grasping :object name :reason "already holding an object"))
      (when (> d tolerance)
        (error 'grasp-failed :motion :grasping :object name
                             :reason (format nil "it is ~,1F mm from the fingertips" (* 1000 d))))
      (let* ((offset (scene-errors-grasp-offset (sim-errors sim)))
             (shifted (tf:transform-pose
                       (tf:pose->transform tool)
                       (tf:transform-pose (tf:make-transform (apply #'tf:make-3d-vector offset)
                                                             (%ident))
                                          (tf:transform-pose (tf:transform-inv
                                                              (tf:pose->transform tool))
                                                             pose))))
             (hand (phys-pose (sim-hand-body sim))))
        (phys-destroy-body (truth-object-body object))
        (setf (truth-object-body object) nil
              (sim-held sim) object
              (sim-held-relative sim) (tf:transform-pose (tf:transform-inv (tf:pose->transform hand))
                                                         shifted))
        (%rebuild-hand sim)
        (tf:transform-pose (tf:transform-inv (tf:pose->transform tool)) shifted)))))

(defun sim-release (sim)
  "Let go of the held object: it stays, static, at its current true pose.
Returns its name (NIL when nothing was held)."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let ((object (sim-held sim)))
      (when object
        (let* ((hand (phys-pose (sim-hand-body sim)))
               (pose (tf:transform-pose (tf:pose->transform hand) (sim-held-relative sim)))
               (world (sim-physics-world sim)))
          (setf (sim-held sim) nil (sim-held-relative sim) nil)
          (%rebuild-hand sim)
          (setf (truth-object-pose object) pose
                (truth-object-body object)
                (phys-body world (phys-shape world (%normal-shape (truth-object-shape object)))
                           :static pose :friction (truth-object-friction object)))
          (truth-object-name object))))))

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
