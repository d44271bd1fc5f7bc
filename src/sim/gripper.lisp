;;;; The gripper: a kinematic wrist (the arm's flange, where the wrench
;;;; sensor sits) driven along the commanded trajectory, and a dynamic hand
;;;; (palm, fingertips and an optional held object, one compound body) hung on
;;;; it by a 6-DOF spring/damper or a rigid joint.  The wrench is the joint's
;;;; feedback, computed by the physics (thesis §3.2.1 models the same setup in
;;;; Gazebo: kinematic wrist, dynamic gripper+object, a sensing joint).
;;;;
;;;; Frames.  The tool frame (docs/interfaces.md) sits between the fingertips
;;;; with z pointing out of the gripper.  The wrist frame is the tool frame
;;;; moved FLANGE metres back along −z.  The sensor frame has the wrist's
;;;; origin and the tool axes turned 180° about x (z_s = −z_tool, y_s =
;;;; −y_tool), so a gripper pointing down has its sensor frame aligned with
;;;; :map and pushing down reads +Fz, as the thesis' listing 4 expects.

(in-package #:assembly.sim)

(defparameter +sensor-rotation+ (tf:axis-angle->quaternion (tf:make-3d-vector 1 0 0) pi)
  "Rotation of the sensor frame relative to the tool/wrist frame.")

(defun %ident () (tf:make-identity-rotation))
(defun %at (x y z) (tf:make-pose (tf:make-3d-vector x y z) (%ident)))

(defun tool->wrist (sim tool-pose)
  "The wrist pose for the tool-frame pose TOOL-POSE."
  (tf:transform-pose (tf:pose->transform tool-pose)
                     (%at 0d0 0d0 (- (sim-flange sim)))))

(defun wrist->tool (sim wrist-pose)
  "The tool-frame pose for the wrist pose WRIST-POSE."
  (tf:transform-pose (tf:pose->transform wrist-pose) (%at 0d0 0d0 (sim-flange sim))))

(defun %hand-children (sim)
  "The hand's compound children as (pose-in-wrist shape-description)."
  (let* ((d (sim-flange sim))
         (half (/ (sim-opening sim) 2d0))
         (finger '(:box 0.012d0 0.02d0 0.04d0)))
    (append
     (list (list (%at 0d0 0d0 (- d 0.06d0)) '(:box 0.09d0 0.03d0 0.02d0))
           (list (%at (- (+ half 0.006d0)) 0d0 (- d 0.02d0)) finger)
           (list (%at (+ half 0.006d0) 0d0 (- d 0.02d0)) finger))
     (let ((held (sim-held sim)))
       (when (and held (not (sim-grasp-body sim)))
         (list (list (sim-held-relative sim) (%normal-shape (truth-object-shape held)))))))))

(defun %spring-axes (sim constraint shape mass)
  (let* ((config (sim-wrist-config sim))
         (dt (sim-physics-dt sim))
         (zeta (wrist-config-damping-ratio config))
         (inertia (phys-box-inertia shape mass)))
    (setf (sim-hand-inertia sim) inertia)
    (if (eq (wrist-config-mode config) :rigid)
        (dotimes (axis 6) (phys-spring6-axis constraint axis :limit :locked))
        (progn
          (dotimes (axis 3)
            (let ((k (wrist-config-linear-stiffness config)))
              (phys-spring6-axis constraint axis :stiffness k
                                 :damping (min (* 0.5d0 (/ mass dt)) (* 2 zeta (sqrt (* k mass)))))))
          ;; Bullet's spring rows are explicit in the stiffness: keep each
          ;; rotational mode below a quarter of the step's Nyquist rate
          (loop for axis from 3 below 6
                for i in (list (tf:x inertia) (tf:y inertia) (tf:z inertia))
                do (if (eq (wrist-config-mode config) :translational)
                       (phys-spring6-axis constraint axis :limit :locked)
                       (let ((k (min (wrist-config-angular-stiffness config)
                                 (* 0.25d0 i (/ 1d0 (* dt dt))))))
                     (phys-spring6-axis constraint axis :stiffness k
                                        :damping (min (* 0.5d0 (/ i dt))
                                                      (* 2 zeta (sqrt (* k i))))))))))))

(defun %destroy-hand (sim)
  "Destroy the hand body with its joints (the wrist joint and, for a slipping
grasp, the grasp joint, which BUILD-HAND ties again)."
  (when (sim-hand-body sim) (phys-destroy-body (sim-hand-body sim)))
  (setf (sim-constraint sim) nil (sim-hand-body sim) nil (sim-hand-shape sim) nil
        (sim-grasp-joint sim) nil))

(defun build-hand (sim &key (pose (phys-pose (sim-wrist-body sim))) velocity)
  "(Re)build the dynamic hand at the wrist pose POSE with its current
children (fingers at the current opening, the held object) and hang it on
the wrist.  The old hand body and joint are destroyed.  VELOCITY, a list
(linear angular), carries the old hand's motion over."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (%destroy-hand sim)
    (let* ((world (sim-physics-world sim))
           (shape (phys-shape world `(:compound ,@(%hand-children sim))))
           (mass (+ (sim-hand-mass sim)
                    (let ((h (sim-held sim)))
                      (if (and h (not (sim-grasp-body sim)))
                          (max 0.05d0 (truth-object-mass h))
                          0d0))))
           (body (phys-body world shape :dynamic pose :mass mass :friction (sim-friction sim)))
           (joint (phys-spring6 world (sim-wrist-body sim) body
                                (tf:make-identity-pose) (tf:make-identity-pose))))
      (when velocity (phys-set-velocity body (first velocity) (second velocity)))
      (phys-set-contact-stiffness body (sim-contact-stiffness sim) (sim-contact-damping sim))
      (setf (sim-hand-shape sim) shape (sim-hand-body sim) body (sim-constraint sim) joint)
      (%spring-axes sim joint shape mass)
      (when (sim-grasp-body sim) (%make-grasp-joint sim))
      body)))

(defun make-gripper (sim tool-pose)
  "Create the wrist (collides with nothing) and the hand of SIM at TOOL-POSE."
  (let* ((world (sim-physics-world sim))
         (wrist-pose (tool->wrist sim tool-pose))
         (wrist (phys-body world (phys-shape world '(:sphere 0.01d0)) :kinematic wrist-pose
                           :collides nil)))
    (setf (sim-wrist-body sim) wrist
          (sim-wrist-pose sim) wrist-pose
          (sim-commanded-pose sim) tool-pose)
    (build-hand sim :pose wrist-pose)))

(declaim (inline %quaternion-rotate))
(defun %quaternion-rotate (qx qy qz qw vx vy vz)
  "(values x y z) of the vector V rotated by the unit quaternion Q."
  (declare (type double-float qx qy qz qw vx vy vz) (optimize speed))
  ;; v' = v + 2w (q×v) + 2 q×(q×v)
  (let* ((cx (- (* qy vz) (* qz vy))) (cy (- (* qz vx) (* qx vz))) (cz (- (* qx vy) (* qy vx)))
         (dx (- (* qy cz) (* qz cy))) (dy (- (* qz cx) (* qx cz))) (dz (- (* qx cy) (* qy cx))))
    (values (+ vx (* 2 (+ (* qw cx) dx))) (+ vy (* 2 (+ (* qw cy) dy)))
            (+ vz (* 2 (+ (* qw cz) dz))))))

(defun true-wrench (sim &optional (out (make-wrench-vector)))
  "The wrench the hand exerts on the wrist during the last physics step, as
a 6-vector in the sensor frame (force N, torque N·m about the sensor origin)
written into OUT.  From the joint feedback: the joint's force and torque on
the hand, moved from the hand's centre of mass to the sensor origin (the
wrist), with the sign flipped (what the hand loads the sensor with)."
  (declare (type wrench-vector out))
  (let ((fb (sim-feedback-buffer sim))
        (wp (sim-wrist-buffer sim))
        (hp (sim-hand-buffer sim)))
    (declare (type feedback-buffer fb) (type pose-buffer wp hp))
    (phys-feedback-into (sim-constraint sim) fb)
    (phys-pose-into (sim-wrist-body sim) wp)
    (phys-pose-into (sim-hand-body sim) hp)
    (let* ((fx (aref fb 6)) (fy (aref fb 7)) (fz (aref fb 8))
           (rx (- (aref hp 0) (aref wp 0))) (ry (- (aref hp 1) (aref wp 1)))
           (rz (- (aref hp 2) (aref wp 2)))
           ;; torque on the hand about the wrist: tb + (com − wrist) × fb
           (tx (+ (aref fb 9) (- (* ry fz) (* rz fy))))
           (ty (+ (aref fb 10) (- (* rz fx) (* rx fz))))
           (tz (+ (aref fb 11) (- (* rx fy) (* ry fx))))
           ;; sensor frame = wrist frame turned 180° about x: q_s = q_w·(1 0 0 0)
           (qx (aref wp 3)) (qy (aref wp 4)) (qz (aref wp 5)) (qw (aref wp 6))
           (sx qw) (sy qz) (sz (- qy)) (sw (- qx)))
      ;; into the sensor frame: rotate by the inverse of q_s, and flip the sign
      (multiple-value-bind (a b c) (%quaternion-rotate (- sx) (- sy) (- sz) sw fx fy fz)
        (setf (aref out 0) (- a) (aref out 1) (- b) (aref out 2) (- c)))
      (multiple-value-bind (a b c) (%quaternion-rotate (- sx) (- sy) (- sz) sw tx ty tz)
        (setf (aref out 3) (- a) (aref out 4) (- b) (aref out 5) (- c)))
      out)))

(defun sensor-pose (sim)
  "The sensor frame's pose in :map (measured: the wrist, not the hand).  Any
thread; does not block (reads the wrist pose of the last physics step)."
  (let ((wrist (sim-wrist-pose sim)))
    (tf:make-pose (tf:origin wrist) (tf:q* (tf:orientation wrist) +sensor-rotation+))))

(defun measured-tool-pose (sim)
  "The tool pose the encoders report: the kinematic chain (the wrist), not
the deflected hand.  Any thread; does not block (the wrist pose of the last
physics step)."
  (wrist->tool sim (sim-wrist-pose sim)))

(defun actual-hand-tool-pose (sim)
  "Where the tool frame of the (deflected) hand really is — ground truth for
tests; plans must not use it."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (wrist->tool sim (phys-pose (sim-hand-body sim)))))
