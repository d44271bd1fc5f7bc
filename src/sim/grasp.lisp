;;;; Grasping and releasing, and a grasp that can slip.
;;;;
;;;; A rigid grasp (GRASP-SLIP-FORCE NIL, the :ideal preset) makes the held
;;;; object a child of the hand's compound body.  A slipping grasp (the
;;;; :realistic preset) keeps the object a dynamic body of its own, tied to
;;;; the hand by a joint whose axes are locked at a set point: the set point
;;;; of the axes the fingers hold only by friction — sliding along the finger
;;;; pads (tool y and z) and turning about the closing axis (tool x) — moves
;;;; whenever the joint has to carry more than the breakaway force
;;;; (GRASP-SLIP-FORCE, N) or torque (GRASP-SLIP-TORQUE, N·m): the part slides
;;;; in the hand by the excess over the pads' stiffness (Coulomb friction with
;;;; a stiff elastic stick phase).  Translation along the closing axis and
;;;; the other rotations are blocked by the fingers and never slip.  The
;;;; belief is never told: a slipped part is an error the plans must find.

(in-package #:assembly.sim)

(defparameter *grasp-pad-stiffness* 2d4
  "Stiffness (N/m, N·m/rad per metre of lever) with which the load beyond
the breakaway force is turned into slip per physics step.")

(defparameter *grasp-max-slip-speed* 0.05d0
  "Fastest slip of a part in the hand, m/s (rad/s about the closing axis).")

(defun held-true-pose (sim)
  "The true pose of the held object in :map (NIL when nothing is held)."
  (cond ((null (sim-held sim)) nil)
        ((sim-grasp-body sim) (phys-pose (sim-grasp-body sim)))
        (t (tf:transform-pose (tf:pose->transform (phys-pose (sim-hand-body sim)))
                              (sim-held-relative sim)))))

(defun %make-grasp-joint (sim)
  "Tie the slipping held body to the hand at its current relative pose, axes
in the hand (tool) frame, every axis locked; the slip state starts at zero."
  (let* ((hand (phys-pose (sim-hand-body sim)))
         (object (phys-pose (sim-grasp-body sim)))
         (relative (tf:transform-pose (tf:transform-inv (tf:pose->transform hand)) object))
         (frame-a (tf:make-pose (tf:origin relative) (%ident)))
         (frame-b (tf:make-pose (tf:make-3d-vector 0 0 0)
                                (tf:q-inv (tf:orientation relative))))
         (joint (phys-spring6 (sim-physics-world sim) (sim-hand-body sim) (sim-grasp-body sim)
                              frame-a frame-b)))
    (dotimes (axis 6) (phys-spring6-axis joint axis :limit :locked))
    (fill (sim-grasp-state sim) 0d0)
    (setf (sim-grasp-joint sim) joint
          (sim-held-relative sim) relative)))

(defun %grasp-slip (sim)
  "After a physics step: let the held part slip where the grasp joint carries
more than the breakaway load.  Stepping thread only."
  (let ((fb (sim-grasp-feedback sim))
        (hp (sim-hand-buffer sim))
        (state (sim-grasp-state sim))
        (joint (sim-grasp-joint sim))
        (fmax (sim-grasp-slip-force sim))
        (tmax (or (sim-grasp-slip-torque sim) most-positive-double-float))
        (step-max (* *grasp-max-slip-speed* (sim-physics-dt sim))))
    (declare (type feedback-buffer fb) (type pose-buffer hp)
             (type (simple-array double-float (6)) state) (type double-float fmax tmax))
    (phys-feedback-into joint fb)
    (phys-pose-into (sim-hand-body sim) hp)
    (let ((qx (- (aref hp 3))) (qy (- (aref hp 4))) (qz (- (aref hp 5))) (qw (aref hp 6)))
      ;; the load on the part is minus what the joint applies to it (B), in hand axes
      (multiple-value-bind (fx fy fz) (%quaternion-rotate qx qy qz qw (- (aref fb 6))
                                                          (- (aref fb 7)) (- (aref fb 8)))
        (declare (ignore fx))
        (let ((tx (%quaternion-rotate qx qy qz qw (- (aref fb 9)) (- (aref fb 10))
                                      (- (aref fb 11)))))
          (flet ((slip (axis load limit scale)
                   (let ((excess (- (abs load) limit)))
                     (when (plusp excess)
                       (let ((d (* (signum load) (min step-max (/ excess (* scale *grasp-pad-stiffness*))))))
                         (incf (aref state axis) d)
                         (incf (sim-grasp-slipped sim) (abs d))
                         (bullet:set-spring-limit joint axis (aref state axis) (aref state axis)))))))
            (slip 1 fy fmax 1d0)
            (slip 2 fz fmax 1d0)
            ;; Bullet's 6-DOF spring measures this angle with the opposite
            ;; sign (found by test: sim.realistic-grasp-turns-about-the-closing-axis)
            (slip 3 (- tx) tmax 1d-2)))))))

(defun %aabb-distance (point body)
  "Metres from POINT to BODY's world bounding box (0 inside it)."
  (multiple-value-bind (lo hi) (bullet:body-aabb body)
    (flet ((gap (p a b) (max 0d0 (- a p) (- p b))))
      (let ((dx (gap (tf:x point) (tf:x lo) (tf:x hi)))
            (dy (gap (tf:y point) (tf:y lo) (tf:y hi)))
            (dz (gap (tf:z point) (tf:z lo) (tf:z hi))))
        (sqrt (+ (* dx dx) (* dy dy) (* dz dz)))))))

(defun sim-grasp (sim name &key (tolerance 0.03d0))
  "Grasp the object NAME: the tool origin (between the fingertips) must be
within TOLERANCE metres of the object's true bounding box.  The object is held at its true pose shifted by the scene's
grasp offset (tool frame): rigidly as part of the hand, or — with a
GRASP-SLIP-FORCE — on a joint that slips under loads beyond it.  Returns
the true pose of the object relative to the tool frame.  Signals
GRASP-FAILED (a plan failure) when it is out of reach of the fingertips or
something is held already."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let* ((object (%truth-object sim name))
           (tool (actual-hand-tool-pose sim))
           (pose (true-object-pose sim name))
           (d (if (truth-object-body object)
                  (%aabb-distance (tf:origin tool) (truth-object-body object))
                  0d0)))
      (when (sim-held sim)
        (error 'grasp-failed :motion :grasping :object name :reason "already holding an object"))
      (when (> d tolerance)
        (error 'grasp-failed :motion :grasping :object name
                             :reason (format nil "it is ~,1F mm from the fingertips (tolerance ~,1F mm)"
                                             (* 1000 d) (* 1000 tolerance))))
      (let* ((offset (scene-errors-grasp-offset (sim-errors sim)))
             (to-tool (tf:pose->transform tool))
             (shifted (tf:transform-pose
                       to-tool
                       (tf:transform-pose (tf:make-transform (apply #'tf:make-3d-vector offset)
                                                             (%ident))
                                          (tf:transform-pose (tf:transform-inv to-tool) pose))))
             (hand (phys-pose (sim-hand-body sim)))
             (world (sim-physics-world sim)))
        (phys-destroy-body (truth-object-body object))
        (setf (truth-object-body object) nil
              (sim-held sim) object
              (sim-grasp-slipped sim) 0d0
              (sim-held-relative sim) (tf:transform-pose (tf:transform-inv (tf:pose->transform hand))
                                                         shifted))
        (cond ((sim-grasp-slip-force sim)
               (let ((body (phys-body world (phys-shape world (%normal-shape (truth-object-shape object)))
                                      :dynamic shifted
                                      :mass (max 0.05d0 (truth-object-mass object))
                                      :friction (truth-object-friction object))))
                 (phys-set-contact-stiffness body (sim-contact-stiffness sim)
                                             (sim-contact-damping sim))
                 (setf (sim-grasp-body sim) body)
                 (%make-grasp-joint sim)))
              (t (%rebuild-hand sim)))
        (tf:transform-pose (tf:transform-inv to-tool) shifted)))))

(defun sim-release (sim)
  "Let go of the held object: it stays, static, at its current true pose.
Returns its name (NIL when nothing was held)."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let ((object (sim-held sim)))
      (when object
        (let ((pose (held-true-pose sim))
              (world (sim-physics-world sim)))
          (setf (sim-held sim) nil (sim-held-relative sim) nil)
          (cond ((sim-grasp-body sim)
                 (phys-destroy-body (sim-grasp-body sim)) ; and the grasp joint
                 (setf (sim-grasp-body sim) nil (sim-grasp-joint sim) nil))
                (t (%rebuild-hand sim)))
          (setf (truth-object-pose object) pose
                (truth-object-body object)
                (phys-body world (phys-shape world (%normal-shape (truth-object-shape object)))
                           :static pose :friction (truth-object-friction object)))
          (truth-object-name object))))))
