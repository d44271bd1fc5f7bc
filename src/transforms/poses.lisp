;;;; Poses and rigid transforms.
;;;;
;;;; A POSE is where something is: ORIGIN (a 3D-VECTOR) and ORIENTATION (a
;;;; unit QUATERNION), in some frame.  A TRANSFORM maps coordinates of one
;;;; frame into another: p ↦ ROTATION·p + TRANSLATION.  The two carry the same
;;;; data (a pose of B in A is the transform from B to A coordinates), so the
;;;; functions that apply or compose transforms accept either.

(in-package #:assembly.transforms)

(declaim (inline %make-pose))
(defstruct (pose (:constructor %make-pose (origin orientation))
                 (:conc-name %pose-)
                 (:copier nil)
                 (:predicate pose-p))
  "An immutable pose: ORIGIN (a 3D-VECTOR) and ORIENTATION (a unit QUATERNION)."
  (origin *zero-vector* :type 3d-vector :read-only t)
  (orientation *identity-rotation* :type quaternion :read-only t))

(declaim (inline %make-transform))
(defstruct (transform (:constructor %make-transform (translation rotation))
                      (:conc-name %tf-)
                      (:copier nil)
                      (:predicate transform-p))
  "An immutable rigid transform p ↦ ROTATION·p + TRANSLATION: TRANSLATION a
3D-VECTOR, ROTATION a unit QUATERNION."
  (translation *zero-vector* :type 3d-vector :read-only t)
  (rotation *identity-rotation* :type quaternion :read-only t))

(setf (documentation 'pose-p 'function) "True when OBJECT is a POSE."
      (documentation 'transform-p 'function) "True when OBJECT is a TRANSFORM.")

(defmethod print-object ((p pose) stream)
  (print-unreadable-object (p stream :type t)
    (%print-pair (%pose-origin p) (%pose-orientation p) stream)))

(defmethod print-object ((tf transform) stream)
  (print-unreadable-object (tf stream :type t)
    (%print-pair (%tf-translation tf) (%tf-rotation tf) stream)))

(defun %print-pair (v q stream)
  (format stream "(~A ~A ~A) (~A ~A ~A ~A)"
          (%fixed (%v-x v)) (%fixed (%v-y v)) (%fixed (%v-z v))
          (%compact (%q-x q)) (%compact (%q-y q)) (%compact (%q-z q)) (%compact (%q-w q))))

(defmethod make-load-form ((p pose) &optional environment)
  (declare (ignore environment))
  `(%make-pose ,(%pose-origin p) ,(%pose-orientation p)))

(defmethod make-load-form ((tf transform) &optional environment)
  (declare (ignore environment))
  `(%make-transform ,(%tf-translation tf) ,(%tf-rotation tf)))

;;; Readers.

(declaim (inline origin orientation translation rotation))
(defun origin (pose)
  "The position (a 3D-VECTOR) of POSE."
  (%check-arg pose pose "a pose")
  (%pose-origin pose))

(defun orientation (pose)
  "The orientation (a unit QUATERNION) of POSE."
  (%check-arg pose pose "a pose")
  (%pose-orientation pose))

(defun translation (transform)
  "The translation (a 3D-VECTOR) of TRANSFORM."
  (%check-arg transform transform "a transform")
  (%tf-translation transform))

(defun rotation (transform)
  "The rotation (a unit QUATERNION) of TRANSFORM."
  (%check-arg transform transform "a transform")
  (%tf-rotation transform))

;;; Constructors.  Orientations are normalised here, so a pose built from a
;;; float32 message or a hand-written quaternion is always a proper rotation.

(defun make-pose (origin orientation)
  "A new immutable POSE at ORIGIN (a 3D-VECTOR) with ORIENTATION (a non-zero
QUATERNION, normalised here).  Signals INVALID-ARGUMENT for other types or
a zero quaternion."
  (%check-arg origin 3d-vector "a 3d-vector")
  (%check-arg orientation quaternion "a quaternion")
  (%make-pose origin (%unit orientation 'orientation)))

(defun make-transform (translation rotation)
  "A new immutable TRANSFORM p ↦ ROTATION·p + TRANSLATION from TRANSLATION (a
3D-VECTOR) and ROTATION (a non-zero QUATERNION, normalised here).  Signals
INVALID-ARGUMENT for other types or a zero quaternion."
  (%check-arg translation 3d-vector "a 3d-vector")
  (%check-arg rotation quaternion "a quaternion")
  (%make-transform translation (%unit rotation 'rotation)))

(defvar *identity-pose* (%make-pose *zero-vector* *identity-rotation*))
(defvar *identity-transform* (%make-transform *zero-vector* *identity-rotation*))

(defun make-identity-pose ()
  "The POSE at the origin with the identity orientation (the same immutable
object every time)."
  *identity-pose*)

(defun make-identity-transform ()
  "The identity TRANSFORM (the same immutable object every time)."
  *identity-transform*)

(defun pose->transform (pose)
  "The TRANSFORM that maps coordinates in the frame of POSE to the frame POSE
is expressed in."
  (%check-arg pose pose "a pose")
  (%make-transform (%pose-origin pose) (%pose-orientation pose)))

(defun transform->pose (transform)
  "The POSE of TRANSFORM's source frame in its target frame."
  (%check-arg transform transform "a transform")
  (%make-pose (%tf-translation transform) (%tf-rotation transform)))

;;; Applying and composing.

(declaim (inline %parts))
(defun %parts (tf name)
  "The translation and rotation of TF, a TRANSFORM or a POSE, as two values."
  (typecase tf
    (transform (values (%tf-translation tf) (%tf-rotation tf)))
    (pose (values (%pose-origin tf) (%pose-orientation tf)))
    (t (%bad-argument name tf "a transform or pose"))))

(defmacro %with-rotated (((rx ry rz) q v) &body body)
  "Bind RX RY RZ to the components of the 3D-VECTOR V rotated by Q (unboxed)."
  (let ((vv (gensym "V")))
    `(let ((,vv ,v))
       (multiple-value-bind (,rx ,ry ,rz) (%rotate-xyz ,q (%v-x ,vv) (%v-y ,vv) (%v-z ,vv))
         ,@body))))

(declaim (inline transform-point transform-direction))
(defun transform-point (tf v)
  "The point V (a 3D-VECTOR) mapped by TF (a TRANSFORM, or a POSE read as
one): ROTATION·V + TRANSLATION."
  (%check-arg v 3d-vector "a 3d-vector")
  (multiple-value-bind (tr q) (%parts tf 'tf)
    (%with-rotated ((rx ry rz) q v)
      (%make-3d-vector (+ rx (%v-x tr)) (+ ry (%v-y tr)) (+ rz (%v-z tr))))))

(defun transform-direction (tf v)
  "The direction V (a 3D-VECTOR) mapped by TF (a TRANSFORM or POSE): rotated
only, not translated (for axes, velocities, forces)."
  (multiple-value-bind (tr q) (%parts tf 'tf)
    (declare (ignore tr))
    (rotate q v)))

(defun transform-pose (tf pose)
  "POSE (expressed in TF's source frame) expressed in TF's target frame: a
new POSE.  TF is a TRANSFORM or a POSE read as one."
  (%check-arg pose pose "a pose")
  (multiple-value-bind (tr q) (%parts tf 'tf)
    (%with-rotated ((rx ry rz) q (%pose-origin pose))
      (%make-pose (%make-3d-vector (+ rx (%v-x tr)) (+ ry (%v-y tr)) (+ rz (%v-z tr)))
                  (%unit (q* q (%pose-orientation pose)) 'tf)))))

(defun %compose (a b)
  (multiple-value-bind (ta qa) (%parts a 'a)
    (multiple-value-bind (tb qb) (%parts b 'b)
      (%with-rotated ((rx ry rz) qa tb)
        (%make-transform (%make-3d-vector (+ rx (%v-x ta)) (+ ry (%v-y ta)) (+ rz (%v-z ta)))
                         (%unit (q* qa qb) 'transform*))))))

(defun transform* (a b &rest more)
  "The composition A ∘ B ∘ MORE…: the TRANSFORM that applies the last one
first.  Each argument is a TRANSFORM or a POSE read as one (so the pose of C
in A is (transform* pose-of-b-in-a pose-of-c-in-b))."
  (declare (dynamic-extent more))
  (let ((result (%compose a b)))
    (dolist (c more result)
      (setf result (%compose result c)))))

(defun transform-inv (tf)
  "The inverse of TF (a TRANSFORM, or a POSE read as one), a TRANSFORM."
  (multiple-value-bind (tr q) (%parts tf 'tf)
    (let ((qi (%conjugate q)))
      (%with-rotated ((rx ry rz) qi tr)
        (%make-transform (%make-3d-vector (- rx) (- ry) (- rz)) qi)))))

;;; Convenience.

(defun translate-pose (pose &key (x 0d0) (y 0d0) (z 0d0))
  "POSE moved by the offset (X Y Z) (metres, finite reals, default 0) in the
frame POSE is expressed in (not its own frame); orientation unchanged."
  (%check-arg pose pose "a pose")
  (let ((o (%pose-origin pose)))
    (%make-pose (%make-3d-vector (+ (%v-x o) (%finite x 'x 'translate-pose))
                                 (+ (%v-y o) (%finite y 'y 'translate-pose))
                                 (+ (%v-z o) (%finite z 'z 'translate-pose)))
                (%pose-orientation pose))))

(defun pose-yaw (pose)
  "The yaw (rotation about z, radians in [−π, π]) of POSE's orientation, as
QUATERNION->RPY defines it."
  (%check-arg pose pose "a pose")
  (nth-value 2 (quaternion->rpy (%pose-orientation pose))))

(defun pose-distance (a b)
  "How far apart the POSEs A and B are, as (values METRES RADIANS): the
distance between their origins and the angle between their orientations."
  (%check-arg a pose "a pose")
  (%check-arg b pose "a pose")
  (values (v-dist (%pose-origin a) (%pose-origin b))
          (angle-between-quaternions (%pose-orientation a) (%pose-orientation b))))

(defun pose= (a b &optional (tolerance 1d-9) (angle-tolerance tolerance))
  "True when the POSEs A and B have origins at most TOLERANCE metres apart
and orientations at most ANGLE-TOLERANCE radians apart (defaults 1e-9; Q and
−Q are the same orientation)."
  (multiple-value-bind (d angle) (pose-distance a b)
    (and (<= d (%finite tolerance 'tolerance 'pose=))
         (<= angle (%finite angle-tolerance 'angle-tolerance 'pose=)))))

(defun transform= (a b &optional (tolerance 1d-9) (angle-tolerance tolerance))
  "True when the TRANSFORMs A and B have translations at most TOLERANCE
metres apart and rotations at most ANGLE-TOLERANCE radians apart."
  (%check-arg a transform "a transform")
  (%check-arg b transform "a transform")
  (and (<= (v-dist (%tf-translation a) (%tf-translation b))
           (%finite tolerance 'tolerance 'transform=))
       (<= (angle-between-quaternions (%tf-rotation a) (%tf-rotation b))
           (%finite angle-tolerance 'angle-tolerance 'transform=))))

(defun pose->list (pose)
  "POSE as the list (x y z qx qy qz qw) of double-floats."
  (%check-arg pose pose "a pose")
  (let ((o (%pose-origin pose)) (q (%pose-orientation pose)))
    (list (%v-x o) (%v-y o) (%v-z o) (%q-x q) (%q-y q) (%q-z q) (%q-w q))))

(defun list->pose (list)
  "The POSE written as the list (x y z qx qy qz qw) of finite reals (the
quaternion is normalised).  Signals INVALID-ARGUMENT for anything else,
NON-FINITE-VALUE for NaN or infinities."
  (unless (and (alexandria:proper-list-p list) (= (length list) 7))
    (%bad-argument 'list list "a list (x y z qx qy qz qw)"))
  (destructuring-bind (x y z qx qy qz qw) list
    (make-pose (make-3d-vector x y z) (make-quaternion qx qy qz qw))))
