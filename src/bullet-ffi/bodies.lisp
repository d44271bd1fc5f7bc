;;;; Rigid bodies: static, kinematic, dynamic; poses, velocities, materials,
;;;; collision filtering.
;;;;
;;;; Poses are ASSEMBLY.TRANSFORMS poses in the world frame.  The hot path of
;;;; a simulator (pose of a body every millisecond) has non-consing variants:
;;;; BODY-POSE-INTO fills a (simple-array double-float (7)) x y z qx qy qz qw.

(in-package #:assembly.bullet)

(defclass body (handle)
  ((world :initarg :world :reader body-world)
   (shape :initarg :shape :reader body-shape)
   (kind :initarg :kind :reader body-kind)
   (id :initarg :id :reader body-id)
   (user-data :initarg :user-data :initform nil :accessor body-user-data)
   (constraints :initform '() :accessor %body-constraints))
  (:documentation "A rigid body in a world.  Readers: BODY-WORLD, BODY-SHAPE,
BODY-KIND (:static :kinematic :dynamic), BODY-ID (an integer unique in its
world, what queries report), BODY-USER-DATA (free for the caller)."))

(defmethod print-object ((b body) stream)
  (print-unreadable-object (b stream :type t :identity t)
    (format stream "~(~A~) ~D~@[ ~S~]~:[ destroyed~;~]" (slot-value b 'kind)
            (slot-value b 'id) (slot-value b 'user-data) (alive-p b))))

(setf (documentation 'body-world 'function) "The world that owns BODY."
      (documentation 'body-shape 'function) "The shape of BODY."
      (documentation 'body-kind 'function) "The kind of BODY: :static, :kinematic or :dynamic."
      (documentation 'body-id 'function)
      "The integer id of BODY, unique within its world (FIND-BODY maps it back)."
      (documentation 'body-user-data 'function)
      "Anything the caller attached to BODY (settable with SETF).")

(defun %kind-code (kind)
  (case kind
    (:static assembly.%bullet:+body-static+)
    (:kinematic assembly.%bullet:+body-kinematic+)
    (:dynamic assembly.%bullet:+body-dynamic+)
    (t (error 'invalid-argument :name 'kind :value kind
                                :expected ":static, :kinematic or :dynamic"))))

(defun make-body (world shape &key (kind :static) mass (pose (make-identity-pose))
                                (friction 0.5d0) (restitution 0d0)
                                (linear-damping 0d0) (angular-damping 0d0)
                                (collides t) group mask user-data)
  "A new body of SHAPE (of WORLD) at POSE in WORLD.  KIND is :static,
:kinematic (moved by (SETF BODY-POSE); Bullet derives its velocity from the
motion over the next step) or :dynamic (needs a positive MASS, kg; inertia
from the shape).  FRICTION, RESTITUTION and the damping fractions as in
Bullet.  Collision filtering: Bullet's defaults (static and kinematic bodies
do not collide with each other in the dynamics), COLLIDES NIL makes the body
collide with nothing (group 0, mask 0), or give GROUP and MASK.  Bodies never
sleep (see SET-BODY-SLEEPING).  The world owns the body."
  (%check-pose pose 'pose)
  (let* ((code (%kind-code kind))
         (m (if (eq kind :dynamic)
                (%positive (or mass 0) 'mass 'make-body)
                0d0))
         (friction (%d friction 'friction 'make-body))
         (restitution (%d restitution 'restitution 'make-body))
         (linear-damping (%d linear-damping 'linear-damping 'make-body))
         (angular-damping (%d angular-damping 'angular-damping 'make-body)))
    (unless (and (>= friction 0) (<= 0 restitution 1)
                 (<= 0 linear-damping 1) (<= 0 angular-damping 1))
      (error 'invalid-argument :name 'material
                               :value (list friction restitution linear-damping angular-damping)
                               :expected "friction >= 0, restitution and damping in [0,1]"))
    (when (or group mask (not collides))
      (unless (and (typep (or group 0) '(signed-byte 32)) (typep (or mask 0) '(signed-byte 32)))
        (error 'invalid-argument :name 'group/mask :value (list group mask)
                                 :expected "32-bit integers")))
    (unless (eq (shape-world shape) world)
      (error 'invalid-argument :name 'shape :value shape :expected "a shape of this world"))
    (let ((wp (%ptr world 'make-body)) (sp (%ptr shape 'make-body)))
      (%with-out ((out :pointer) (id :int))
        (%with-doubles (p 7)
          (%pose->buffer pose p)
          (%call 'make-body (assembly.%bullet:body-create wp sp code m p out id)))
        (let ((b (make-instance 'body :world world :shape shape :kind kind
                                      :id (cffi:mem-ref id :int) :user-data user-data
                                      :pointer (cffi:mem-ref out :pointer))))
          (setf (gethash (body-id b) (%world-bodies world)) b)
          (%masked (assembly.%bullet:body-set-material (slot-value b 'pointer) friction
                                                       restitution linear-damping
                                                       angular-damping))
          (cond ((or group mask)
                 (set-body-collision-filter b (or group 1) (or mask -1)))
                ((not collides)
                 (set-body-collision-filter b 0 0)))
          b)))))

(defun destroy-body (body)
  "Remove BODY from its world and free it; its constraints are destroyed
first.  Destroying a destroyed body does nothing."
  (when (slot-value body 'pointer)
    (dolist (c (%body-constraints body)) (destroy-constraint c))
    (%call 'destroy-body (assembly.%bullet:body-destroy (slot-value body 'pointer)))
    (%invalidate body)
    (remhash (body-id body) (%world-bodies (body-world body))))
  nil)

(defun body-pose (body)
  "The pose of BODY in the world (a fresh POSE)."
  (%with-doubles (p 7)
    (%call 'body-pose (assembly.%bullet:body-get-pose (%ptr body 'body-pose) p))
    (%buffer->pose p)))

(defun (setf body-pose) (pose body)
  "Move BODY to POSE.  A dynamic body keeps its velocity; a kinematic body
gets the velocity of the motion at the next step; a static one just jumps."
  (%check-pose pose 'pose)
  (%with-doubles (p 7)
    (%pose->buffer pose p)
    (%call '(setf body-pose) (assembly.%bullet:body-set-pose (%ptr body '(setf body-pose)) p)))
  pose)

(defun teleport-body (body pose)
  "Move BODY to POSE and stop it (zero linear and angular velocity).  Unlike
(SETF BODY-POSE), a kinematic body then starts the next step at rest instead
of with the velocity of the jump (which would, e.g., spike the damping force
of a spring attached to it)."
  (%check-pose pose 'pose)
  (%with-doubles (p 7)
    (%pose->buffer pose p)
    (%call 'teleport-body (assembly.%bullet:body-teleport (%ptr body 'teleport-body) p)))
  pose)

(defun body-pose-into (body buffer)
  "Write the pose of BODY into BUFFER, a (SIMPLE-ARRAY DOUBLE-FLOAT (7)), as
x y z qx qy qz qw, without consing; returns BUFFER."
  (declare (type (simple-array double-float (7)) buffer))
  (let ((ptr (%ptr body 'body-pose-into)))
    (%with-array-pointer (p buffer)
      (%call 'body-pose-into (assembly.%bullet:body-get-pose ptr p))))
  buffer)

(defun body-pose-values (body)
  "The pose of BODY as (values x y z qx qy qz qw)."
  (%with-doubles (p 7)
    (%call 'body-pose-values (assembly.%bullet:body-get-pose (%ptr body 'body-pose-values) p))
    (values (cffi:mem-aref p :double 0) (cffi:mem-aref p :double 1) (cffi:mem-aref p :double 2)
            (cffi:mem-aref p :double 3) (cffi:mem-aref p :double 4) (cffi:mem-aref p :double 5)
            (cffi:mem-aref p :double 6))))

(defun set-body-pose-values (body x y z qx qy qz qw)
  "Move BODY to position X Y Z with orientation quaternion QX QY QZ QW
(normalised here; all finite, quaternion non-zero), like (SETF BODY-POSE)."
  (%with-doubles (p 7)
    (macrolet ((put (i v) `(setf (cffi:mem-aref p :double ,i) (%d ,v 'pose 'set-body-pose-values))))
      (put 0 x) (put 1 y) (put 2 z) (put 3 qx) (put 4 qy) (put 5 qz) (put 6 qw))
    (%call 'set-body-pose-values
           (assembly.%bullet:body-set-pose (%ptr body 'set-body-pose-values) p)))
  (values))

(defun %velocity (body operation)
  (%with-doubles (v 6)
    (%call operation (assembly.%bullet:body-get-velocity (%ptr body operation) v))
    (values (%buffer->vector v 0) (%buffer->vector v 3))))

(defun %set-velocity (body linear angular operation)
  (%with-doubles (l 3)
    (%with-doubles (a 3)
      (multiple-value-bind (x y z) (%vector3 linear 'linear-velocity operation)
        (setf (cffi:mem-aref l :double 0) x (cffi:mem-aref l :double 1) y
              (cffi:mem-aref l :double 2) z))
      (multiple-value-bind (x y z) (%vector3 angular 'angular-velocity operation)
        (setf (cffi:mem-aref a :double 0) x (cffi:mem-aref a :double 1) y
              (cffi:mem-aref a :double 2) z))
      (%call operation (assembly.%bullet:body-set-velocity (%ptr body operation) l a)))))

(defun body-linear-velocity (body)
  "The linear velocity of BODY's centre of mass (m/s, world frame), a 3D-VECTOR."
  (values (%velocity body 'body-linear-velocity)))

(defun (setf body-linear-velocity) (velocity body)
  "Set the linear velocity of BODY (3D-VECTOR or three reals)."
  (%set-velocity body velocity (nth-value 1 (%velocity body '(setf body-linear-velocity)))
                 '(setf body-linear-velocity))
  velocity)

(defun body-angular-velocity (body)
  "The angular velocity of BODY (rad/s, world frame), a 3D-VECTOR."
  (nth-value 1 (%velocity body 'body-angular-velocity)))

(defun (setf body-angular-velocity) (velocity body)
  "Set the angular velocity of BODY (3D-VECTOR or three reals)."
  (%set-velocity body (%velocity body '(setf body-angular-velocity)) velocity
                 '(setf body-angular-velocity))
  velocity)

(defun %material (body operation)
  (%with-doubles (m 4)
    (%call operation (assembly.%bullet:body-get-material (%ptr body operation) m))
    (values (cffi:mem-aref m :double 0) (cffi:mem-aref m :double 1)
            (cffi:mem-aref m :double 2) (cffi:mem-aref m :double 3))))

(defun body-friction (body) "The friction coefficient of BODY." (values (%material body 'body-friction)))
(defun body-restitution (body) "The restitution of BODY." (nth-value 1 (%material body 'body-restitution)))
(defun body-damping (body)
  "The damping fractions of BODY: (values linear angular)."
  (multiple-value-bind (f r l a) (%material body 'body-damping)
    (declare (ignore f r))
    (values l a)))

(defun set-body-material (body &key friction restitution linear-damping angular-damping)
  "Change the given material properties of BODY, keeping the others."
  (multiple-value-bind (f r l a) (%material body 'set-body-material)
    (%call 'set-body-material
           (assembly.%bullet:body-set-material
            (%ptr body 'set-body-material)
            (if friction (%d friction 'friction 'set-body-material) f)
            (if restitution (%d restitution 'restitution 'set-body-material) r)
            (if linear-damping (%d linear-damping 'linear-damping 'set-body-material) l)
            (if angular-damping (%d angular-damping 'angular-damping 'set-body-material) a))))
  body)

(defun body-mass (body)
  "The mass of BODY in kg (0 for static and kinematic bodies)."
  (%with-doubles (m 1)
    (%call 'body-mass (assembly.%bullet:body-mass (%ptr body 'body-mass) m))
    (cffi:mem-ref m :double)))

(defun body-aabb (body)
  "The world axis-aligned bounding box of BODY, margin included:
(values min max) as 3D-VECTORs."
  (%with-doubles (b 6)
    (%call 'body-aabb (assembly.%bullet:body-aabb (%ptr body 'body-aabb) b))
    (values (%buffer->vector b 0) (%buffer->vector b 3))))

(defun body-collision-filter (body)
  "The collision filter of BODY: (values group mask)."
  (%with-out ((g :int) (m :int))
    (%call 'body-collision-filter
           (assembly.%bullet:body-get-filter (%ptr body 'body-collision-filter) g m))
    (values (cffi:mem-ref g :int) (cffi:mem-ref m :int))))

(defun set-body-collision-filter (body group mask)
  "Set the collision filter of BODY: two bodies collide in the dynamics (and
in WORLD-CONTACT-TEST, CONVEX-SWEEP, RAY-TEST) only when each one's GROUP
intersects the other's MASK.  GROUP 0 MASK 0 collides with nothing."
  (unless (and (typep group '(signed-byte 32)) (typep mask '(signed-byte 32)))
    (error 'invalid-argument :name 'group/mask :value (list group mask)
                             :expected "32-bit integers"))
  (%call 'set-body-collision-filter
         (assembly.%bullet:body-set-filter (%ptr body 'set-body-collision-filter) group mask))
  body)

(defun set-pair-collision (a b enabled)
  "Enable (ENABLED true) or disable collisions between the bodies A and B
only, in the dynamics and in WORLD-CONTACT-TEST.  CONTACT-TEST and
CLOSEST-POINTS on the pair still measure it."
  (%call 'set-pair-collision
         (assembly.%bullet:body-set-pair-collision (%ptr a 'set-pair-collision)
                                                   (%ptr b 'set-pair-collision)
                                                   (if enabled 1 0)))
  enabled)

(defun apply-force (body force &optional (torque '(0 0 0)))
  "Apply FORCE (N, at the centre of mass) and TORQUE (N·m), world frame, to
BODY during the next step (forces are cleared after every step)."
  (%with-doubles (f 3)
    (%with-doubles (tq 3)
      (multiple-value-bind (x y z) (%vector3 force 'force 'apply-force)
        (setf (cffi:mem-aref f :double 0) x (cffi:mem-aref f :double 1) y
              (cffi:mem-aref f :double 2) z))
      (multiple-value-bind (x y z) (%vector3 torque 'torque 'apply-force)
        (setf (cffi:mem-aref tq :double 0) x (cffi:mem-aref tq :double 1) y
              (cffi:mem-aref tq :double 2) z))
      (%call 'apply-force (assembly.%bullet:body-apply-force (%ptr body 'apply-force) f tq))))
  body)

(defun clear-forces (body)
  "Drop the forces and torques applied to BODY so far."
  (%call 'clear-forces (assembly.%bullet:body-clear-forces (%ptr body 'clear-forces)))
  body)

(defun set-body-sleeping (body allowed)
  "Allow (ALLOWED true) or forbid Bullet to put BODY to sleep when at rest.
Bodies are created with sleeping forbidden: a sleeping island is not solved,
so its contacts and joint feedback would go stale."
  (%call 'set-body-sleeping
         (assembly.%bullet:body-set-sleeping (%ptr body 'set-body-sleeping) (if allowed 1 0)))
  body)

(defun set-body-contact-stiffness (body stiffness &optional (damping 0d0))
  "Make the contacts of BODY soft: every contact point pushes back with
STIFFNESS (N/m) times its penetration plus DAMPING (N·s/m) times its
approach speed (btCollisionObject::setContactStiffnessAndDamping), so a flat
partial face contact spreads its load over its points.  STIFFNESS NIL or
<= 0 restores Bullet's rigid contacts.  Existing contacts of BODY are
dropped and rebuilt at the next step."
  (let ((k (if stiffness (%d stiffness 'stiffness 'set-body-contact-stiffness) 0d0))
        (d (%d damping 'damping 'set-body-contact-stiffness)))
    (when (minusp d)
      (error 'invalid-argument :name 'damping :value damping :expected "a real >= 0"))
    (%call 'set-body-contact-stiffness
           (assembly.%bullet:body-set-contact-stiffness
            (%ptr body 'set-body-contact-stiffness) k d)))
  body)
