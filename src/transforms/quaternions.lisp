;;;; Quaternions: an immutable structure of four double-floats (x y z w),
;;;; Hamilton convention, w the scalar part.  Rotations are unit quaternions;
;;;; MAKE-QUATERNION stores what it is given (as cl-transforms does), and the
;;;; functions that interpret a quaternion as a rotation (ROTATE, the matrix
;;;; and rpy conversions, SLERP) are exact for any non-zero quaternion.
;;;; Also here: the X Y Z W readers shared by vectors and quaternions.

(in-package #:assembly.transforms)

(declaim (inline %make-quaternion))
(defstruct (quaternion (:constructor %make-quaternion (x y z w))
                       (:conc-name %q-)
                       (:copier nil)
                       (:predicate quaternion-p))
  "An immutable quaternion x·i + y·j + z·k + w of double-floats."
  (x 0d0 :type double-float :read-only t)
  (y 0d0 :type double-float :read-only t)
  (z 0d0 :type double-float :read-only t)
  (w 1d0 :type double-float :read-only t))

(setf (documentation 'quaternion-p 'function)
      "True when OBJECT is a QUATERNION.")

(defmethod print-object ((q quaternion) stream)
  (print-unreadable-object (q stream :type t)
    (format stream "(~A ~A ~A ~A)" (%compact (%q-x q)) (%compact (%q-y q))
            (%compact (%q-z q)) (%compact (%q-w q)))))

(defmethod make-load-form ((q quaternion) &optional environment)
  (declare (ignore environment))
  `(%make-quaternion ,(%q-x q) ,(%q-y q) ,(%q-z q) ,(%q-w q)))

;;; Readers shared by vectors and quaternions.

(declaim (inline x y z w))
(defun x (object)
  "The x component (a DOUBLE-FLOAT) of the 3D-VECTOR or QUATERNION OBJECT."
  (typecase object
    (3d-vector (%v-x object))
    (quaternion (%q-x object))
    (t (%bad-argument 'object object "a 3d-vector or quaternion"))))

(defun y (object)
  "The y component (a DOUBLE-FLOAT) of the 3D-VECTOR or QUATERNION OBJECT."
  (typecase object
    (3d-vector (%v-y object))
    (quaternion (%q-y object))
    (t (%bad-argument 'object object "a 3d-vector or quaternion"))))

(defun z (object)
  "The z component (a DOUBLE-FLOAT) of the 3D-VECTOR or QUATERNION OBJECT."
  (typecase object
    (3d-vector (%v-z object))
    (quaternion (%q-z object))
    (t (%bad-argument 'object object "a 3d-vector or quaternion"))))

(defun w (quaternion)
  "The scalar part w (a DOUBLE-FLOAT) of QUATERNION."
  (%check-arg quaternion quaternion "a quaternion")
  (%q-w quaternion))

;;; Constructors.

(declaim (inline make-quaternion))
(defun make-quaternion (x y z w)
  "A new immutable QUATERNION x·i + y·j + z·k + w from the reals X Y Z W
(coerced to DOUBLE-FLOAT, not normalised; see Q-NORMALIZE).  Signals
NON-FINITE-VALUE for NaN or infinities, INVALID-ARGUMENT for non-reals."
  (%make-quaternion (%finite x 'x 'make-quaternion) (%finite y 'y 'make-quaternion)
                    (%finite z 'z 'make-quaternion) (%finite w 'w 'make-quaternion)))

(defvar *identity-rotation* (%make-quaternion 0d0 0d0 0d0 1d0))

(declaim (inline make-identity-rotation))
(defun make-identity-rotation ()
  "The identity rotation, the QUATERNION (0 0 0 1).  Quaternions are
immutable, so the same object is returned every time."
  *identity-rotation*)

;;; Algebra.

(declaim (ftype (function (quaternion t) (values double-float &optional)) %nonzero-norm2)
         (ftype (function (quaternion t) (values quaternion &optional)) %unit))

(declaim (inline q-dot q-norm %q-norm2 q* %conjugate))

(defun q-dot (a b)
  "The four-dimensional dot product of the QUATERNIONs A and B, a DOUBLE-FLOAT."
  (%check-arg a quaternion "a quaternion")
  (%check-arg b quaternion "a quaternion")
  (+ (* (%q-x a) (%q-x b)) (* (%q-y a) (%q-y b)) (* (%q-z a) (%q-z b)) (* (%q-w a) (%q-w b))))

(defun %q-norm2 (q)
  (declare (quaternion q))
  (+ (* (%q-x q) (%q-x q)) (* (%q-y q) (%q-y q)) (* (%q-z q) (%q-z q)) (* (%q-w q) (%q-w q))))

(defun q-norm (q)
  "The norm of the QUATERNION Q, a non-negative DOUBLE-FLOAT (1 for rotations)."
  (%check-arg q quaternion "a quaternion")
  (sqrt (%q-norm2 q)))

(defun %nonzero-norm2 (q name)
  "|Q|² of the QUATERNION Q, or INVALID-ARGUMENT (naming NAME) when it is zero."
  (declare (quaternion q))
  (let ((n2 (%q-norm2 q)))
    (if (> n2 0d0) n2 (%bad-argument name q "a quaternion of non-zero norm"))))

(defun q-normalize (q)
  "The unit QUATERNION along Q.  Signals INVALID-ARGUMENT when Q is zero."
  (%check-arg q quaternion "a quaternion")
  (let ((n (sqrt (%nonzero-norm2 q 'q))))
    (%make-quaternion (/ (%q-x q) n) (/ (%q-y q) n) (/ (%q-z q) n) (/ (%q-w q) n))))

(defun %unit (q name)
  "Q normalised, skipping the division when it is already unit to 1e-15."
  (declare (quaternion q))
  (let ((n2 (%nonzero-norm2 q name)))
    (if (< (abs (- n2 1d0)) 1d-15)
        q
        (let ((n (sqrt n2)))
          (%make-quaternion (/ (%q-x q) n) (/ (%q-y q) n) (/ (%q-z q) n) (/ (%q-w q) n))))))

(defun q* (a b)
  "The Hamilton product A·B of the QUATERNIONs A and B.  As rotations: first
B, then A (rotating v by A·B is rotating (rotating v by B) by A)."
  (%check-arg a quaternion "a quaternion")
  (%check-arg b quaternion "a quaternion")
  (let ((ax (%q-x a)) (ay (%q-y a)) (az (%q-z a)) (aw (%q-w a))
        (bx (%q-x b)) (by (%q-y b)) (bz (%q-z b)) (bw (%q-w b)))
    (%make-quaternion (+ (* aw bx) (* ax bw) (* ay bz) (- (* az by)))
                      (+ (* aw by) (- (* ax bz)) (* ay bw) (* az bx))
                      (+ (* aw bz) (* ax by) (- (* ay bx)) (* az bw))
                      (- (* aw bw) (* ax bx) (* ay by) (* az bz)))))

(defun %conjugate (q)
  (declare (quaternion q))
  (%make-quaternion (- (%q-x q)) (- (%q-y q)) (- (%q-z q)) (%q-w q)))

(defun q-inv (q)
  "The inverse of the QUATERNION Q (its conjugate divided by |Q|²; for a
rotation, the inverse rotation).  Signals INVALID-ARGUMENT when Q is zero."
  (%check-arg q quaternion "a quaternion")
  (let ((n2 (%nonzero-norm2 q 'q)))
    (if (= n2 1d0)
        (%conjugate q)
        (%make-quaternion (/ (- (%q-x q)) n2) (/ (- (%q-y q)) n2)
                          (/ (- (%q-z q)) n2) (/ (%q-w q) n2)))))

(declaim (inline %rotate-xyz rotate))
(defun %rotate-xyz (q vx vy vz)
  "The vector (VX VY VZ) rotated by the QUATERNION Q, as three values.
Unboxed when inlined; signals INVALID-ARGUMENT when Q is zero."
  (declare (quaternion q) (double-float vx vy vz))
  ;; v' = v + 2/|q|² · (w (u × v) + u × (u × v)),  u = (x y z)
  (let* ((qx (%q-x q)) (qy (%q-y q)) (qz (%q-z q)) (qw (%q-w q))
         (n2 (+ (* qx qx) (* qy qy) (* qz qz) (* qw qw)))
         (s (if (< (abs (- n2 1d0)) 1d-15) 2d0 (/ 2d0 (%nonzero-norm2 q 'q))))
         ;; c = u × v
         (cx (- (* qy vz) (* qz vy)))
         (cy (- (* qz vx) (* qx vz)))
         (cz (- (* qx vy) (* qy vx)))
         ;; d = u × c
         (dx (- (* qy cz) (* qz cy)))
         (dy (- (* qz cx) (* qx cz)))
         (dz (- (* qx cy) (* qy cx))))
    (values (+ vx (* s (+ (* qw cx) dx)))
            (+ vy (* s (+ (* qw cy) dy)))
            (+ vz (* s (+ (* qw cz) dz))))))

(defun rotate (q v)
  "The 3D-VECTOR V rotated by the QUATERNION Q (q·v·q⁻¹; exact for any
non-zero Q, the usual case being a unit Q).  Signals INVALID-ARGUMENT when Q is zero."
  (%check-arg q quaternion "a quaternion")
  (%check-arg v 3d-vector "a 3d-vector")
  (multiple-value-call #'%make-3d-vector (%rotate-xyz q (%v-x v) (%v-y v) (%v-z v))))

(defun q= (a b &optional (tolerance 1d-9))
  "True when the QUATERNIONs A and B are the same rotation to within
TOLERANCE radians (default 1e-9).  Q and −Q are the same rotation."
  (<= (angle-between-quaternions a b) (%finite tolerance 'tolerance 'q=)))

(defun angle-between-quaternions (a b)
  "The angle in radians, in [0, π], of the rotation that takes the
orientation A to the orientation B (both non-zero QUATERNIONs)."
  (%check-arg a quaternion "a quaternion")
  (%check-arg b quaternion "a quaternion")
  (when (zerop (%q-norm2 a)) (%bad-argument 'a a "a quaternion of non-zero norm"))
  (when (zerop (%q-norm2 b)) (%bad-argument 'b b "a quaternion of non-zero norm"))
  ;; d = conj(a)·b; the angle is 2 atan2(|vec d|, |w d|) — accurate near 0 and π.
  (let* ((ax (- (%q-x a))) (ay (- (%q-y a))) (az (- (%q-z a))) (aw (%q-w a))
         (bx (%q-x b)) (by (%q-y b)) (bz (%q-z b)) (bw (%q-w b))
         (dx (+ (* aw bx) (* ax bw) (* ay bz) (- (* az by))))
         (dy (+ (* aw by) (- (* ax bz)) (* ay bw) (* az bx)))
         (dz (+ (* aw bz) (* ax by) (- (* ay bx)) (* az bw)))
         (dw (- (* aw bw) (* ax bx) (* ay by) (* az bz))))
    (* 2d0 (atan (%hypot3 dx dy dz) (abs dw)))))
