;;;; The sim's narrow door to Bullet: the dozen shim calls the ground-truth
;;;; world needs (dynamic bodies, a 6-DOF spring with joint feedback, one
;;;; fixed step).  Everything else in the sim goes through these functions.
;;;;
;;;; They call the C shim (src/bullet-ffi/c, built into
;;;; build/libassembly-bullet.so) with CFFI:FOREIGN-FUNCALL.  This is a
;;;; stopgap while assembly.bullet's Lisp layer is being written; once it
;;;; lands, these bodies become one-line calls into it.  Float traps are
;;;; masked around every call and a failing call signals SIM-PHYSICS-ERROR.

(in-package #:assembly.sim)

(define-condition sim-physics-error (assembly-error)
  ((operation :initarg :operation :reader sim-physics-error-operation)
   (status :initarg :status :reader sim-physics-error-status)
   (message :initarg :message :reader sim-physics-error-message))
  (:report (lambda (c s)
             (format s "Bullet shim call ~A failed (status ~D): ~A"
                     (sim-physics-error-operation c) (sim-physics-error-status c)
                     (sim-physics-error-message c))))
  (:documentation "A call into the Bullet shim for the simulated world failed.
OPERATION names the C entry point, STATUS its return code, MESSAGE the
shim's error text.  The world is unchanged by the failed call."))

(defvar *shim-loaded* nil)

(defun %ensure-shim ()
  (unless *shim-loaded*
    (let ((path (asdf:system-relative-pathname "assembly/core" "build/libassembly-bullet.so")))
      (cffi:load-foreign-library path))
    (setf *shim-loaded* t)))

(defmacro %ab (name &rest args-and-types)
  "Call the shim function NAME (a string) with ARGS-AND-TYPES (as for
FOREIGN-FUNCALL, without the return type); signal SIM-PHYSICS-ERROR on a
non-zero status."
  (let ((status (gensym "STATUS")))
    `(let ((,status (sb-int:with-float-traps-masked (:invalid :divide-by-zero :overflow :inexact)
                      (cffi:foreign-funcall ,name ,@args-and-types :int))))
       (unless (zerop ,status)
         (error 'sim-physics-error :operation ,name :status ,status
                                   :message (cffi:foreign-funcall "ab_last_error" :string)))
       ,status)))

(defmacro %with-doubles ((var count &optional initial) &body body)
  `(cffi:with-foreign-object (,var :double ,count)
     ,@(when initial
         `((loop for i from 0 for x in ,initial
                 do (setf (cffi:mem-aref ,var :double i) (coerce x 'double-float)))))
     ,@body))

(defun %pose->list (pose)
  (let ((o (tf:origin pose)) (q (tf:orientation pose)))
    (list (tf:x o) (tf:y o) (tf:z o) (tf:x q) (tf:y q) (tf:z q) (tf:w q))))

(defun %read-pose (ptr)
  (flet ((d (i) (cffi:mem-aref ptr :double i)))
    (tf:make-pose (tf:make-3d-vector (d 0) (d 1) (d 2))
                  (tf:q-normalize (tf:make-quaternion (d 3) (d 4) (d 5) (d 6))))))

(defun %read-vector (ptr offset)
  (tf:make-3d-vector (cffi:mem-aref ptr :double offset)
                     (cffi:mem-aref ptr :double (+ offset 1))
                     (cffi:mem-aref ptr :double (+ offset 2))))

;;; Worlds

(defun phys-make-world ()
  "A new Bullet world with gravity −9.81 z (a foreign pointer); free it with
PHYS-DESTROY-WORLD."
  (%ensure-shim)
  (cffi:with-foreign-object (out :pointer)
    (%ab "ab_world_create" :pointer out)
    (cffi:mem-ref out :pointer)))

(defun phys-destroy-world (world)
  "Free WORLD and everything in it."
  (%ab "ab_world_destroy" :pointer world))

(defun phys-step (world dt)
  "One fixed physics step of DT seconds."
  (%ab "ab_world_step" :pointer world :double (coerce dt 'double-float) :int 1))

;;; Shapes (from the belief's shape descriptions: full sizes)

(defun phys-shape (world spec)
  "A Bullet shape in WORLD for the shape description SPEC (:box sx sy sz),
(:sphere r), (:cylinder r h), (:capsule r h), (:hull points…) or (:compound
(pose spec)…).  Signals INVALID-ARGUMENT for other descriptions."
  (cffi:with-foreign-object (out :pointer)
    (destructuring-bind (kind &rest a) spec
      (ecase kind
        (:box (%ab "ab_shape_box" :pointer world :double (/ (first a) 2d0)
                   :double (/ (second a) 2d0) :double (/ (third a) 2d0) :pointer out))
        (:sphere (%ab "ab_shape_sphere" :pointer world :double (first a) :pointer out))
        (:cylinder (%ab "ab_shape_cylinder" :pointer world :double (first a)
                        :double (/ (second a) 2d0) :pointer out))
        (:capsule (%ab "ab_shape_capsule" :pointer world :double (first a)
                       :double (/ (second a) 2d0) :pointer out))
        (:hull (let ((pts (loop for p in a append (if (typep p 'tf:3d-vector)
                                                      (list (tf:x p) (tf:y p) (tf:z p))
                                                      p))))
                 (%with-doubles (buf (length pts) pts)
                   (%ab "ab_shape_convex_hull" :pointer world :pointer buf
                        :int (length a) :int 1 :pointer out))))
        (:compound
         (%ab "ab_shape_compound" :pointer world :pointer out)
         (let ((compound (cffi:mem-ref out :pointer)))
           (loop for (pose child) in a
                 do (let ((c (phys-shape world child)))
                      (%with-doubles (buf 7 (%pose->list pose))
                        (%ab "ab_compound_add_child" :pointer compound :pointer c
                             :pointer buf))))
           (return-from phys-shape compound)))))
    (cffi:mem-ref out :pointer)))

(defun phys-set-margin (shape margin)
  "Set SHAPE's collision margin (metres)."
  (%ab "ab_shape_set_margin" :pointer shape :double (coerce margin 'double-float)))

;;; Bodies

(defun phys-body (world shape kind pose &key (mass 0d0) (friction 0.5d0)
                                           (restitution 0d0) (linear-damping 0d0)
                                           (angular-damping 0d0))
  "A body of SHAPE in WORLD at POSE.  KIND is :STATIC, :KINEMATIC or :DYNAMIC
(then MASS > 0).  Returns the body pointer."
  (cffi:with-foreign-objects ((out :pointer) (id :int))
    (%with-doubles (buf 7 (%pose->list pose))
      (%ab "ab_body_create" :pointer world :pointer shape
           :int (ecase kind (:static 0) (:kinematic 1) (:dynamic 2))
           :double (coerce mass 'double-float) :pointer buf :pointer out :pointer id))
    (let ((body (cffi:mem-ref out :pointer)))
      (%ab "ab_body_set_material" :pointer body :double (coerce friction 'double-float)
           :double (coerce restitution 'double-float)
           :double (coerce linear-damping 'double-float)
           :double (coerce angular-damping 'double-float))
      body)))

(defun phys-destroy-body (body)
  "Remove BODY from its world and free it."
  (%ab "ab_body_destroy" :pointer body))

(defun phys-pose (body)
  "BODY's pose (of its centre of mass frame) in the world."
  (%with-doubles (buf 7)
    (%ab "ab_body_get_pose" :pointer body :pointer buf)
    (%read-pose buf)))

(defun phys-set-pose (body pose)
  "Move BODY to POSE (a kinematic body gets the velocity of the move at the
next step)."
  (%with-doubles (buf 7 (%pose->list pose))
    (%ab "ab_body_set_pose" :pointer body :pointer buf)))

(defun phys-velocity (body)
  "BODY's (values linear angular) velocity, world frame."
  (%with-doubles (buf 6)
    (%ab "ab_body_get_velocity" :pointer body :pointer buf)
    (values (%read-vector buf 0) (%read-vector buf 3))))

(defun phys-set-velocity (body linear angular)
  "Set BODY's linear and angular velocity (3d-vectors)."
  (%with-doubles (l 3 (list (tf:x linear) (tf:y linear) (tf:z linear)))
    (%with-doubles (a 3 (list (tf:x angular) (tf:y angular) (tf:z angular)))
      (%ab "ab_body_set_velocity" :pointer body :pointer l :pointer a))))

(defun phys-set-filter (body group mask)
  "Collision filter of BODY: it collides with bodies whose group meets MASK."
  (%ab "ab_body_set_filter" :pointer body :int group :int mask))

(defun phys-mass (body)
  "BODY's mass (kg; 0 for static and kinematic bodies)."
  (%with-doubles (buf 1)
    (%ab "ab_body_mass" :pointer body :pointer buf)
    (cffi:mem-ref buf :double)))

;;; The wrist joint

(defun phys-spring6 (world a b frame-a frame-b)
  "A 6-DOF spring constraint from body A (frame FRAME-A in A) to body B
(FRAME-B in B), collisions between them disabled, joint feedback on."
  (cffi:with-foreign-object (out :pointer)
    (%with-doubles (fa 7 (%pose->list frame-a))
      (%with-doubles (fb 7 (%pose->list frame-b))
        (%ab "ab_constraint_spring6" :pointer world :pointer a :pointer b
             :pointer fa :pointer fb :int 1 :pointer out)))
    (cffi:mem-ref out :pointer)))

(defun phys-spring6-axis (constraint axis &key (limit nil) stiffness damping)
  "Configure AXIS (0..2 linear, 3..5 angular) of CONSTRAINT: LIMIT :LOCKED
locks it; otherwise it is free with a spring of STIFFNESS and DAMPING whose
equilibrium is the frames coinciding."
  (if (eq limit :locked)
      (%ab "ab_spring6_set_limit" :pointer constraint :int axis :double 0d0 :double 0d0)
      (progn
        (%ab "ab_spring6_set_limit" :pointer constraint :int axis :double 1d0 :double -1d0)
        (%ab "ab_spring6_set_spring" :pointer constraint :int axis :int 1
             :double (coerce stiffness 'double-float) :double (coerce damping 'double-float)
             :int 0)
        (%ab "ab_spring6_set_equilibrium" :pointer constraint :int axis :double 0d0))))

(defun phys-destroy-constraint (constraint)
  "Remove and free CONSTRAINT."
  (%ab "ab_constraint_destroy" :pointer constraint))

(defun phys-feedback (constraint)
  "The joint feedback of CONSTRAINT from the last step: (values force-on-a
torque-on-a force-on-b torque-on-b), world frame, torques about each body's
centre of mass."
  (%with-doubles (buf 12)
    (%ab "ab_constraint_feedback" :pointer constraint :pointer buf)
    (values (%read-vector buf 0) (%read-vector buf 3)
            (%read-vector buf 6) (%read-vector buf 9))))

(defun phys-contacts (world body &key (threshold 0d0))
  "Contact points of BODY against WORLD: a list of (distance other-id) with
signed distance at most THRESHOLD."
  (let ((cap 64))
    (cffi:with-foreign-objects ((buf :double (* cap 10)) (ids :int cap) (n :int))
      (%ab "ab_contact_world" :pointer world :pointer body
           :double (coerce threshold 'double-float) :pointer buf :pointer ids :int cap
           :pointer n)
      (loop for i below (cffi:mem-ref n :int)
            collect (list (cffi:mem-aref buf :double (* i 10)) (cffi:mem-aref ids :int i))))))

(defun phys-shape-aabb (shape)
  "SHAPE's local axis-aligned bounding box: (values min max) 3d-vectors."
  (%with-doubles (buf 6)
    (%ab "ab_shape_local_aabb" :pointer shape :pointer buf)
    (values (%read-vector buf 0) (%read-vector buf 3))))

(defun phys-box-inertia (shape mass)
  "The diagonal inertia (a 3d-vector, kg·m²) Bullet gives a body of MASS with
SHAPE when it approximates it by its local AABB (as btCompoundShape does)."
  (multiple-value-bind (lo hi) (phys-shape-aabb shape)
    (let* ((l (tf:v- hi lo)) (lx (tf:x l)) (ly (tf:y l)) (lz (tf:z l)) (m (/ mass 12d0)))
      (tf:make-3d-vector (* m (+ (* ly ly) (* lz lz))) (* m (+ (* lx lx) (* lz lz)))
                         (* m (+ (* lx lx) (* ly ly)))))))
