;;;; Constraints: fixed joints and 6-DOF springs/dampers, with joint feedback.
;;;;
;;;; Joint feedback (btJointFeedback) is always on: after each step it holds
;;;; the force and the torque the constraint applied to each body in the last
;;;; internal step, in world coordinates, torques about each body's centre of
;;;; mass.  The simulated wrench sensor reads it every step with
;;;; CONSTRAINT-FEEDBACK-INTO, which does not cons.

(in-package #:assembly.bullet)

(defclass constraint (handle)
  ((world :initarg :world :reader constraint-world)
   (body-a :initarg :body-a :reader constraint-body-a)
   (body-b :initarg :body-b :reader constraint-body-b)
   (kind :initarg :kind :reader constraint-kind))
  (:documentation "A constraint between BODY-A and BODY-B (NIL: the fixed
world).  KIND is :fixed or :spring.  Owned by the world; destroying either
body destroys it."))

(setf (documentation 'constraint-world 'function) "The world of CONSTRAINT."
      (documentation 'constraint-body-a 'function) "Body A of CONSTRAINT."
      (documentation 'constraint-body-b 'function)
      "Body B of CONSTRAINT, or NIL when A is tied to the fixed world."
      (documentation 'constraint-kind 'function) "The kind of CONSTRAINT: :fixed or :spring.")

(defun %quiet-nan ()
  (sb-kernel:make-double-float -524288 0))

(defun %make-constraint (world a b frame-a frame-b disable-collisions kind operation raw)
  (%check-pose frame-a 'frame-a)
  (%check-pose frame-b 'frame-b)
  (dolist (x (list a b))
    (when (and x (not (eq (body-world x) world)))
      (error 'invalid-argument :name 'body :value x :expected "a body of this world")))
  (let ((wp (%ptr world operation)) (ap (%ptr a operation))
        (bp (if b (%ptr b operation) (cffi:null-pointer))))
    (%with-out ((out :pointer))
      (%with-doubles (fa 7)
        (%with-doubles (fb 7)
          (%pose->buffer frame-a fa)
          (%pose->buffer frame-b fb)
          (%call operation (funcall raw wp ap bp fa fb (if disable-collisions 1 0) out))))
      (let ((c (make-instance 'constraint :world world :body-a a :body-b b :kind kind
                                          :pointer (cffi:mem-ref out :pointer))))
        (setf (gethash c (%world-constraints world)) t)
        (push c (%body-constraints a))
        (when b (push c (%body-constraints b)))
        c))))

(defun make-fixed-constraint (world a b &key (frame-a (make-identity-pose))
                                          (frame-b (make-identity-pose))
                                          (disable-collisions t))
  "Weld body A to body B (or, B NIL, to the fixed world) so that FRAME-A (a
pose in A's coordinates) coincides with FRAME-B (in B's, or world,
coordinates).  At least one body is dynamic.  DISABLE-COLLISIONS (default
true) turns off collisions between A and B."
  (%make-constraint world a b frame-a frame-b disable-collisions :fixed
                    'make-fixed-constraint #'assembly.%bullet:constraint-fixed))

(defun %six (value name)
  (let ((l (if (typep value 'sequence) (coerce value 'list) (make-list 6 :initial-element value))))
    (unless (= (length l) 6)
      (error 'invalid-argument :name name :value value :expected "a real or six reals"))
    (mapcar (lambda (v) (%d v name 'make-spring-constraint)) l)))

(defun make-spring-constraint (world a b &key (frame-a (make-identity-pose))
                                           (frame-b (make-identity-pose))
                                           (stiffness 0) (damping 0) lower upper
                                           (limit-if-needed nil) (disable-collisions t))
  "A 6-DOF spring/damper (btGeneric6DofSpring2Constraint) between FRAME-A on
body A and FRAME-B on body B (NIL: the fixed world).  Axes 0-2 are the
translations along x y z of FRAME-B, 3-5 the rotations.  STIFFNESS (N/m,
N·m/rad) and DAMPING (N·s/m, N·m·s/rad) are one real for all axes or six;
an axis with positive stiffness or damping gets a spring.  LOWER and UPPER
(six reals each) limit the axes: lower > upper leaves an axis free, lower =
upper locks it; by default all axes are free.  The spring's equilibrium is
the relative pose at creation (see SET-SPRING-EQUILIBRIUM).
LIMIT-IF-NEEDED lets Bullet reduce stiffness/damping that would be unstable
at the step size.  DISABLE-COLLISIONS (default true) between A and B."
  (let ((k (%six stiffness 'stiffness)) (d (%six damping 'damping))
        (lo (if lower (%six lower 'lower) (make-list 6 :initial-element 1d0)))
        (hi (if upper (%six upper 'upper) (make-list 6 :initial-element -1d0))))
    (when (some #'minusp (append k d))
      (error 'invalid-argument :name 'stiffness/damping :value (list k d)
                               :expected "non-negative reals"))
    (let ((c (%make-constraint world a b frame-a frame-b disable-collisions :spring
                               'make-spring-constraint #'assembly.%bullet:constraint-spring6)))
      (handler-bind ((error (lambda (e) (declare (ignore e)) (destroy-constraint c))))
        (dotimes (axis 6)
          (set-spring-limit c axis (nth axis lo) (nth axis hi))
          (set-spring-axis c axis :stiffness (nth axis k) :damping (nth axis d)
                                  :enabled (or (plusp (nth axis k)) (plusp (nth axis d)))
                                  :limit-if-needed limit-if-needed)
          (set-spring-equilibrium c axis)))
      c)))

(defun set-spring-axis (constraint axis &key (stiffness 0) (damping 0) (enabled t)
                                          limit-if-needed)
  "Set the spring of AXIS (0-5) of the spring CONSTRAINT: ENABLED, STIFFNESS,
DAMPING (see MAKE-SPRING-CONSTRAINT)."
  (let ((k (%d stiffness 'stiffness 'set-spring-axis))
        (d (%d damping 'damping 'set-spring-axis)))
    (%call 'set-spring-axis
           (assembly.%bullet:spring6-set-spring (%ptr constraint 'set-spring-axis) axis
                                                (if enabled 1 0) k d
                                                (if limit-if-needed 1 0))))
  constraint)

(defun set-spring-limit (constraint axis lower upper)
  "Limit AXIS (0-5) of the spring CONSTRAINT to [LOWER, UPPER] (metres or
radians); LOWER > UPPER frees the axis, LOWER = UPPER locks it."
  (%call 'set-spring-limit
         (assembly.%bullet:spring6-set-limit (%ptr constraint 'set-spring-limit) axis
                                             (%d lower 'lower 'set-spring-limit)
                                             (%d upper 'upper 'set-spring-limit)))
  constraint)

(defun set-spring-equilibrium (constraint axis &optional value)
  "Set the rest position of AXIS (0-5) of the spring CONSTRAINT to VALUE, or
when VALUE is NIL to the current relative position."
  (%call 'set-spring-equilibrium
         (assembly.%bullet:spring6-set-equilibrium
          (%ptr constraint 'set-spring-equilibrium) axis
          (if value (%d value 'value 'set-spring-equilibrium) (%quiet-nan))))
  constraint)

(defun destroy-constraint (constraint)
  "Remove CONSTRAINT from its world and free it.  Destroying a destroyed
constraint does nothing."
  (when (slot-value constraint 'pointer)
    (%call 'destroy-constraint
           (assembly.%bullet:constraint-destroy (slot-value constraint 'pointer)))
    (%invalidate constraint)
    (remhash constraint (%world-constraints (constraint-world constraint)))
    (let ((a (constraint-body-a constraint)) (b (constraint-body-b constraint)))
      (setf (%body-constraints a) (remove constraint (%body-constraints a)))
      (when b (setf (%body-constraints b) (remove constraint (%body-constraints b))))))
  nil)

(defun constraint-feedback-into (constraint buffer)
  "Fill BUFFER, a (SIMPLE-ARRAY DOUBLE-FLOAT (12)), with the joint feedback of
CONSTRAINT from the last internal step: force on A, torque on A, force on B,
torque on B (world frame, N and N·m, torques about each centre of mass).
Does not cons; returns BUFFER."
  (declare (type (simple-array double-float (12)) buffer))
  (let ((ptr (%ptr constraint 'constraint-feedback-into)))
    (%with-array-pointer (p buffer)
      (%call 'constraint-feedback-into (assembly.%bullet:constraint-feedback ptr p))))
  buffer)

(defun constraint-feedback (constraint)
  "The joint feedback of CONSTRAINT from the last internal step as
(values force-a torque-a force-b torque-b), 3D-VECTORs in the world frame."
  (%with-doubles (f 12)
    (%call 'constraint-feedback
           (assembly.%bullet:constraint-feedback (%ptr constraint 'constraint-feedback) f))
    (values (%buffer->vector f 0) (%buffer->vector f 3)
            (%buffer->vector f 6) (%buffer->vector f 9))))
