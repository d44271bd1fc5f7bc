;;;; Ways to write down a rotation, and back: axis-angle, roll-pitch-yaw,
;;;; 3×3 matrices; interpolation (SLERP).
;;;;
;;;; Conventions: a matrix M maps column vectors, M·v = (ROTATE q v).
;;;; Roll, pitch, yaw rotate about the fixed axes x, then y, then z:
;;;; q = q_z(yaw) · q_y(pitch) · q_x(roll), as ROS tf's setRPY.
;;;; Conversions that return a quaternion return a unit one with w ≥ 0
;;;; where the input leaves the sign free (matrices).

(in-package #:assembly.transforms)

(define-condition not-a-rotation (invalid-argument)
  ((reason :initarg :reason :reader not-a-rotation-reason))
  (:default-initargs :expected "a proper rotation matrix")
  (:report (lambda (c s)
             (format s "Not a rotation matrix (~A): ~S"
                     (not-a-rotation-reason c) (invalid-argument-value c))))
  (:documentation "MATRIX->QUATERNION was given a matrix that is not
orthonormal with determinant +1 (to 1e-6).  REASON says what is wrong."))

(setf (documentation 'not-a-rotation-reason 'function)
      "A string saying why the matrix of a NOT-A-ROTATION is not a rotation.")

;;; Axis-angle.

(defun axis-angle->quaternion (axis angle)
  "The unit QUATERNION rotating by ANGLE radians (a finite real) about AXIS,
a 3D-VECTOR of any non-zero length (right-hand rule).  Signals
INVALID-ARGUMENT for a zero AXIS."
  (%check-arg axis 3d-vector "a 3d-vector")
  (let* ((angle (%finite angle 'angle 'axis-angle->quaternion))
         (n (v-norm axis)))
    (unless (> n 0d0) (%bad-argument 'axis axis "a non-zero rotation axis"))
    (let* ((half (* 0.5d0 angle))
           (k (/ (sin half) n)))
      (%make-quaternion (* k (%v-x axis)) (* k (%v-y axis)) (* k (%v-z axis))
                        (cos half)))))

(defun quaternion->axis-angle (q)
  "The rotation of the non-zero QUATERNION Q as (values AXIS ANGLE): AXIS a
unit 3D-VECTOR, ANGLE in [0, π].  For the identity AXIS is +x."
  (%check-arg q quaternion "a quaternion")
  (let* ((q (%unit q 'q))
         (sign (if (minusp (%q-w q)) -1d0 1d0))
         (vx (* sign (%q-x q))) (vy (* sign (%q-y q))) (vz (* sign (%q-z q)))
         (s (%hypot3 vx vy vz)))
    (if (zerop s)
        (values (%make-3d-vector 1d0 0d0 0d0) 0d0)
        (values (%make-3d-vector (/ vx s) (/ vy s) (/ vz s))
                (* 2d0 (atan s (* sign (%q-w q))))))))

;;; Roll, pitch, yaw.

(defun rpy->quaternion (roll pitch yaw)
  "The unit QUATERNION that rotates by ROLL about x, then PITCH about y, then
YAW about z (fixed axes; radians, finite reals)."
  (let* ((hr (* 0.5d0 (%finite roll 'roll 'rpy->quaternion)))
         (hp (* 0.5d0 (%finite pitch 'pitch 'rpy->quaternion)))
         (hy (* 0.5d0 (%finite yaw 'yaw 'rpy->quaternion)))
         (sr (sin hr)) (cr (cos hr))
         (sp (sin hp)) (cp (cos hp))
         (sy (sin hy)) (cy (cos hy)))
    (%make-quaternion (- (* sr cp cy) (* cr sp sy))
                      (+ (* cr sp cy) (* sr cp sy))
                      (- (* cr cp sy) (* sr sp cy))
                      (+ (* cr cp cy) (* sr sp sy)))))

(defun quaternion->rpy (q)
  "The roll, pitch and yaw of the non-zero QUATERNION Q as (values ROLL
PITCH YAW), radians: roll and yaw in [−π, π], pitch in [−π/2, π/2].  At
pitch ±π/2 (gimbal lock) roll is 0 and yaw carries the whole rotation."
  (%check-arg q quaternion "a quaternion")
  (let* ((s (/ 2d0 (%nonzero-norm2 q 'q)))
         (qx (%q-x q)) (qy (%q-y q)) (qz (%q-z q)) (qw (%q-w q))
         ;; the matrix entries we need (row, column; 1-based)
         (m11 (- 1d0 (* s (+ (* qy qy) (* qz qz)))))
         (m12 (* s (- (* qx qy) (* qw qz))))
         (m21 (* s (+ (* qx qy) (* qw qz))))
         (m22 (- 1d0 (* s (+ (* qx qx) (* qz qz)))))
         (m31 (* s (- (* qx qz) (* qw qy))))
         (m32 (* s (+ (* qy qz) (* qw qx))))
         (m33 (- 1d0 (* s (+ (* qx qx) (* qy qy)))))
         (c (sqrt (+ (* m32 m32) (* m33 m33))))
         (pitch (atan (- m31) c)))
    (if (< c 1d-12)
        (values 0d0 pitch (atan (- m12) m22))
        (values (atan m32 m33) pitch (atan m21 m11)))))

;;; Matrices.

(defun quaternion->matrix (q)
  "The 3×3 rotation matrix of the non-zero QUATERNION Q, a fresh
(SIMPLE-ARRAY DOUBLE-FLOAT (3 3)) M with M·v = (ROTATE Q v).  Q and −Q give
the same matrix.  The caller owns the array."
  (%check-arg q quaternion "a quaternion")
  (let* ((s (/ 2d0 (%nonzero-norm2 q 'q)))
         (qx (%q-x q)) (qy (%q-y q)) (qz (%q-z q)) (qw (%q-w q))
         (m (make-array '(3 3) :element-type 'double-float)))
    (setf (aref m 0 0) (- 1d0 (* s (+ (* qy qy) (* qz qz))))
          (aref m 0 1) (* s (- (* qx qy) (* qw qz)))
          (aref m 0 2) (* s (+ (* qx qz) (* qw qy)))
          (aref m 1 0) (* s (+ (* qx qy) (* qw qz)))
          (aref m 1 1) (- 1d0 (* s (+ (* qx qx) (* qz qz))))
          (aref m 1 2) (* s (- (* qy qz) (* qw qx)))
          (aref m 2 0) (* s (- (* qx qz) (* qw qy)))
          (aref m 2 1) (* s (+ (* qy qz) (* qw qx)))
          (aref m 2 2) (- 1d0 (* s (+ (* qx qx) (* qy qy)))))
    m))

(declaim (ftype (function (t) (values (simple-array double-float (3 3)) &optional))
                %read-matrix))
(defun %read-matrix (matrix)
  "The upper-left 3×3 block of MATRIX (a 2d array of reals, at least 3×3) as a
fresh double-float array, every entry checked finite."
  (unless (and (typep matrix '(array * (* *)))
               (>= (array-dimension matrix 0) 3)
               (>= (array-dimension matrix 1) 3))
    (%bad-argument 'matrix matrix "a 3×3 (or 4×4 homogeneous) array of reals"))
  (let ((m (make-array '(3 3) :element-type 'double-float)))
    (if (typep matrix '(simple-array double-float (3 3)))
        (dotimes (i 3)
          (dotimes (j 3)
            (setf (aref m i j) (%finite (aref matrix i j) 'matrix 'matrix->quaternion))))
        (dotimes (i 3)
          (dotimes (j 3)
            (setf (aref m i j) (%finite (aref matrix i j) 'matrix 'matrix->quaternion)))))
    m))

(defun %check-rotation (m original)
  (declare (type (simple-array double-float (3 3)) m))
  (let ((worst 0d0))
    (dotimes (i 3)
      (dotimes (j 3)
        (let ((dot (+ (* (aref m 0 i) (aref m 0 j)) (* (aref m 1 i) (aref m 1 j))
                      (* (aref m 2 i) (aref m 2 j)))))
          (setf worst (max worst (abs (- dot (if (= i j) 1d0 0d0))))))))
    (when (> worst 1d-6)
      (error 'not-a-rotation :name 'matrix :value original
                             :reason (format nil "columns not orthonormal, error ~,2E" worst))))
  (let ((det (- (+ (* (aref m 0 0) (aref m 1 1) (aref m 2 2))
                   (* (aref m 0 1) (aref m 1 2) (aref m 2 0))
                   (* (aref m 0 2) (aref m 1 0) (aref m 2 1)))
                (+ (* (aref m 0 2) (aref m 1 1) (aref m 2 0))
                   (* (aref m 0 0) (aref m 1 2) (aref m 2 1))
                   (* (aref m 0 1) (aref m 1 0) (aref m 2 2))))))
    (when (< det 0d0)
      (error 'not-a-rotation :name 'matrix :value original
                             :reason "determinant −1 (a reflection)"))))

(defun matrix->quaternion (matrix)
  "The unit QUATERNION (w ≥ 0) of the rotation MATRIX: a 3×3 array of reals,
or a 4×4 homogeneous one (its upper-left block is used), column-vector
convention as QUATERNION->MATRIX.  Signals NON-FINITE-VALUE for NaN or
infinite entries and NOT-A-ROTATION unless the block is orthonormal with
determinant +1 to within 1e-6."
  (let ((m (%read-matrix matrix)))
    (%check-rotation m matrix)
    ;; Take the square root of the largest of 4w², 4x², 4y², 4z² (Shepperd),
    ;; so the division below never loses precision.
    (let* ((m00 (aref m 0 0)) (m11 (aref m 1 1)) (m22 (aref m 2 2))
           (trace (+ m00 m11 m22))
           (q (cond ((and (>= trace m00) (>= trace m11) (>= trace m22))
                     (let ((r (* 2d0 (sqrt (+ 1d0 trace)))))  ; r = 4w
                       (%make-quaternion (/ (- (aref m 2 1) (aref m 1 2)) r)
                                         (/ (- (aref m 0 2) (aref m 2 0)) r)
                                         (/ (- (aref m 1 0) (aref m 0 1)) r)
                                         (* 0.25d0 r))))
                    ((and (>= m00 m11) (>= m00 m22))
                     (let ((r (* 2d0 (sqrt (max 0d0 (+ 1d0 m00 (- m11) (- m22)))))))  ; 4x
                       (%make-quaternion (* 0.25d0 r)
                                         (/ (+ (aref m 0 1) (aref m 1 0)) r)
                                         (/ (+ (aref m 0 2) (aref m 2 0)) r)
                                         (/ (- (aref m 2 1) (aref m 1 2)) r))))
                    ((>= m11 m22)
                     (let ((r (* 2d0 (sqrt (max 0d0 (+ 1d0 m11 (- m00) (- m22)))))))  ; 4y
                       (%make-quaternion (/ (+ (aref m 0 1) (aref m 1 0)) r)
                                         (* 0.25d0 r)
                                         (/ (+ (aref m 1 2) (aref m 2 1)) r)
                                         (/ (- (aref m 0 2) (aref m 2 0)) r))))
                    (t
                     (let ((r (* 2d0 (sqrt (max 0d0 (+ 1d0 m22 (- m00) (- m11)))))))  ; 4z
                       (%make-quaternion (/ (+ (aref m 0 2) (aref m 2 0)) r)
                                         (/ (+ (aref m 1 2) (aref m 2 1)) r)
                                         (* 0.25d0 r)
                                         (/ (- (aref m 1 0) (aref m 0 1)) r))))))
           (q (%unit q 'matrix)))
      (if (minusp (%q-w q))
          (%make-quaternion (- (%q-x q)) (- (%q-y q)) (- (%q-z q)) (- (%q-w q)))
          q))))

;;; Interpolation.

(defun slerp (q1 q2 s)
  "Spherical linear interpolation between the orientations Q1 (S = 0) and Q2
(S = 1), both non-zero QUATERNIONs, along the shorter arc; S a finite real
(values outside [0, 1] extrapolate).  Returns a unit QUATERNION.  When the
shorter arc needs it, the result at S = 1 is −Q2 (the same rotation)."
  (%check-arg q1 quaternion "a quaternion")
  (%check-arg q2 quaternion "a quaternion")
  (let* ((s (%finite s 's 'slerp))
         (a (%unit q1 'q1))
         (b (%unit q2 'q2))
         (sign (if (minusp (q-dot a b)) -1d0 1d0))
         ;; the half angle between a and ±b, from the chord lengths |a ∓ b|
         ;; and |a ± b| (precise for small and large angles, unlike acos)
         (dx (- (%q-x a) (* sign (%q-x b)))) (sx (+ (%q-x a) (* sign (%q-x b))))
         (dy (- (%q-y a) (* sign (%q-y b)))) (sy (+ (%q-y a) (* sign (%q-y b))))
         (dz (- (%q-z a) (* sign (%q-z b)))) (sz (+ (%q-z a) (* sign (%q-z b))))
         (dw (- (%q-w a) (* sign (%q-w b)))) (sw (+ (%q-w a) (* sign (%q-w b))))
         (theta (* 2d0 (atan (sqrt (+ (* dx dx) (* dy dy) (* dz dz) (* dw dw)))
                             (sqrt (+ (* sx sx) (* sy sy) (* sz sz) (* sw sw)))))))
    (multiple-value-bind (ka kb)
        (if (< theta 1d-9)
            ;; (nearly) the same orientation: linear interpolation, normalised below
            (values (- 1d0 s) (* sign s))
            (let ((st (sin theta)))
              (values (/ (sin (* (- 1d0 s) theta)) st)
                      (* sign (/ (sin (* s theta)) st)))))
      (%unit (%make-quaternion (+ (* ka (%q-x a)) (* kb (%q-x b)))
                               (+ (* ka (%q-y a)) (* kb (%q-y b)))
                               (+ (* ka (%q-z a)) (* kb (%q-z b)))
                               (+ (* ka (%q-w a)) (* kb (%q-w b))))
             'slerp))))
