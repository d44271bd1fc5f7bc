;;;; The sim's narrow door to Bullet: the few operations the ground-truth
;;;; world needs (dynamic bodies, a 6-DOF spring with joint feedback, one
;;;; fixed step), on the bullet layer's Lisp API (assembly.bullet), so there
;;;; is one binding of the shim.  Everything else in the sim goes through
;;;; these functions; a failing call signals ASSEMBLY.BULLET:BULLET-ERROR
;;;; (an ASSEMBLY-ERROR) and leaves the world unchanged.
;;;;
;;;; The per-step path (wrist pose in, joint feedback and poses out) uses the
;;;; non-consing readers of assembly.bullet into buffers the sim owns.

(in-package #:assembly.sim)

;;; Worlds

(defun phys-make-world ()
  "A new Bullet world with gravity −9.81 z; free it with PHYS-DESTROY-WORLD."
  (bullet:make-world))

(defun phys-destroy-world (world)
  "Free WORLD and everything in it."
  (bullet:destroy-world world))

(defun phys-step (world dt)
  "One fixed physics step of DT seconds."
  (bullet:step-world world dt))

;;; Shapes (from the belief's shape descriptions: full sizes)

(defun phys-shape (world spec)
  "A Bullet shape in WORLD for the shape description SPEC (:box sx sy sz),
(:sphere r), (:cylinder r h), (:capsule r h), (:hull points…), (:compound
(pose spec)…) or (:mesh path [:hull|:hacd]), sizes full lengths as in the
belief layer.  Signals
INVALID-ARGUMENT for other descriptions."
  (destructuring-bind (kind &rest a) spec
    (case kind
      (:box (bullet:make-box-shape world (first a) (second a) (third a)))
      (:sphere (bullet:make-sphere-shape world (first a)))
      (:cylinder (bullet:make-cylinder-shape world (first a) (second a)))
      (:capsule (bullet:make-capsule-shape world (first a) (second a)))
      ;; hulls grow outwards by their margin: keep it as small as the belief's
      (:hull (bullet:make-convex-hull-shape world a :margin belief:*shape-margin*))
      (:compound (bullet:make-compound-shape
                  world (loop for (pose child) in a
                              collect (list pose (phys-shape world child)))))
      (:mesh (values (bullet:make-mesh-shape world (first a) :as (or (second a) :hull)
                                                         :margin belief:*shape-margin*)))
      (t (error 'invalid-argument :name 'shape :value spec
                                  :expected "(:box …), (:sphere …), (:cylinder …), (:capsule …), (:hull …), (:compound …) or (:mesh …)")))))

(defun phys-destroy-shape (shape)
  "Free SHAPE and, for a compound, the children it was built from (none of
them may be in use elsewhere)."
  (let ((children (and (eq (bullet:shape-kind shape) :compound)
                       (bullet:compound-children shape))))
    (bullet:destroy-shape shape)
    (loop for (nil child) in children do (phys-destroy-shape child))))

;;; Bodies

(defun phys-body (world shape kind pose &key (mass 0d0) (friction 0.5d0)
                                           (restitution 0d0) (linear-damping 0d0)
                                           (angular-damping 0d0) (collides t))
  "A body of SHAPE in WORLD at POSE.  KIND is :STATIC, :KINEMATIC or :DYNAMIC
(then MASS > 0); COLLIDES NIL makes it collide with nothing."
  (bullet:make-body world shape :kind kind :mass (and (eq kind :dynamic) mass) :pose pose
                                :friction friction :restitution restitution
                                :linear-damping linear-damping
                                :angular-damping angular-damping :collides collides))

(defun phys-destroy-body (body &key (shape t))
  "Remove BODY (and its constraints) from its world; with SHAPE also free the
body's shape."
  (let ((s (bullet:body-shape body)))
    (bullet:destroy-body body)
    (when shape (phys-destroy-shape s))))

(defun phys-pose (body)
  "BODY's pose (of its centre of mass frame) in the world, a fresh pose."
  (bullet:body-pose body))

(defun phys-set-pose (body pose)
  "Move BODY to POSE (a kinematic body gets the velocity of the move at the
next step)."
  (setf (bullet:body-pose body) pose))

(deftype pose-buffer () '(simple-array double-float (7)))

(defun make-pose-buffer () (make-array 7 :element-type 'double-float :initial-element 0d0))

(declaim (inline phys-pose-into))
(defun phys-pose-into (body buffer)
  "BODY's pose as x y z qx qy qz qw into the pose buffer BUFFER (no consing)."
  (bullet:body-pose-into body buffer))

(defun phys-velocity (body)
  "BODY's (values linear angular) velocity, world frame."
  (values (bullet:body-linear-velocity body) (bullet:body-angular-velocity body)))

(defun phys-set-velocity (body linear angular)
  "Set BODY's linear and angular velocity (3d-vectors)."
  (setf (bullet:body-linear-velocity body) linear
        (bullet:body-angular-velocity body) angular))

(defun phys-set-contact-stiffness (body stiffness damping)
  "Make BODY's contacts soft: each contact point pushes back with STIFFNESS
(N/m) times its penetration plus DAMPING (N·s/m) times the approach speed,
so a flat partial face contact spreads its load over the touching area (as
Gazebo/ODE's soft contacts do, thesis §3.2.1).  STIFFNESS NIL keeps Bullet's
rigid contacts."
  (when stiffness
    (bullet:set-body-contact-stiffness body stiffness damping)))

;;; The wrist joint

(defun phys-spring6 (world a b frame-a frame-b)
  "A 6-DOF spring constraint from body A (frame FRAME-A in A) to body B
(FRAME-B in B), all axes free and without springs until PHYS-SPRING6-AXIS
sets them, collisions between A and B disabled.  Joint feedback is on."
  (bullet:make-spring-constraint world a b :frame-a frame-a :frame-b frame-b))

(defun phys-spring6-axis (constraint axis &key (limit nil) stiffness damping)
  "Configure AXIS (0..2 linear, 3..5 angular) of CONSTRAINT: LIMIT :LOCKED
locks it; otherwise it is free with a spring of STIFFNESS and DAMPING whose
equilibrium is the frames coinciding."
  (cond ((eq limit :locked)
         (bullet:set-spring-limit constraint axis 0d0 0d0))
        (t
         (bullet:set-spring-limit constraint axis 1d0 -1d0)
         (bullet:set-spring-axis constraint axis :stiffness stiffness :damping damping
                                                 :enabled t)
         (bullet:set-spring-equilibrium constraint axis 0d0))))

(defun phys-destroy-constraint (constraint)
  "Remove and free CONSTRAINT."
  (bullet:destroy-constraint constraint))

(deftype feedback-buffer () '(simple-array double-float (12)))

(defun make-feedback-buffer () (make-array 12 :element-type 'double-float :initial-element 0d0))

(declaim (inline phys-feedback-into))
(defun phys-feedback-into (constraint buffer)
  "The joint feedback of CONSTRAINT from the last step into the feedback
buffer BUFFER: force on A, torque on A, force on B, torque on B (world
frame, torques about each body's centre of mass).  No consing."
  (bullet:constraint-feedback-into constraint buffer))

(defun phys-shape-aabb (shape)
  "SHAPE's local axis-aligned bounding box: (values min max) 3d-vectors."
  (bullet:shape-local-aabb shape))

(defun phys-box-inertia (shape mass)
  "The diagonal inertia (a 3d-vector, kg·m²) Bullet gives a body of MASS with
SHAPE when it approximates it by its local AABB (as btCompoundShape does)."
  (multiple-value-bind (lo hi) (phys-shape-aabb shape)
    (let* ((l (tf:v- hi lo)) (lx (tf:x l)) (ly (tf:y l)) (lz (tf:z l)) (m (/ mass 12d0)))
      (tf:make-3d-vector (* m (+ (* ly ly) (* lz lz))) (* m (+ (* lx lx) (* lz lz)))
                         (* m (+ (* lx lx) (* ly ly)))))))
