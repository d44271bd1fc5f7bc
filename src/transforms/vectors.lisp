;;;; 3d vectors: an immutable structure of three double-floats, the
;;;; finite-number gate every public constructor of this layer goes through,
;;;; and the vector arithmetic (v+ v- v* v-dot v-cross …).
;;;;
;;;; Public constructors check their arguments; internal arithmetic builds
;;;; results with the unchecked %MAKE-3D-VECTOR, because finite inputs give
;;;; finite results under SBCL's default float traps (an overflow signals
;;;; FLOATING-POINT-OVERFLOW instead of producing an infinity).

(in-package #:assembly.transforms)

;;; The finite-number gate.
;;;
;;; ASSEMBLY.CORE:CHECK-FINITE compares a NaN with itself, which signals
;;; FLOATING-POINT-INVALID-OPERATION under the default traps before it can
;;; signal NON-FINITE-VALUE.  So we classify floats by their bits (trap free)
;;; and only hand non-reals to CHECK-FINITE, which types them INVALID-ARGUMENT.

(declaim (inline %finite-double-p))
(defun %finite-double-p (d)
  "True when the double-float D is neither NaN nor an infinity (bit test, no traps)."
  (declare (double-float d))
  (< (ldb (byte 11 20) (sb-kernel:double-float-high-bits d)) #x7ff))

(declaim (ftype (function (t t t) (values double-float &optional)) %coerce-finite)
         (ftype (function (t t t) nil) %bad-argument))

(defun %coerce-finite (value name where)
  ;; The slow path of %FINITE: anything that is not already a double-float.
  (typecase value
    (double-float
     (if (%finite-double-p value)
         value
         (error 'non-finite-value :name name :value value :where where)))
    (single-float
     (if (or (sb-ext:float-nan-p value) (sb-ext:float-infinity-p value))
         (error 'non-finite-value :name name :value value :where where)
         (coerce value 'double-float)))
    (rational
     (if (< (abs value) most-positive-double-float)
         (coerce value 'double-float)
         (error 'non-finite-value :name name :value value :where where)))
    (t (check-finite value name where))))

(declaim (inline %finite))
(defun %finite (value name where)
  "VALUE as a finite DOUBLE-FLOAT, or signal NON-FINITE-VALUE (NaN, infinity,
a rational too big for a double) or INVALID-ARGUMENT (not a real)."
  (if (and (typep value 'double-float) (%finite-double-p value))
      value
      (the (values double-float &optional) (%coerce-finite value name where))))

(defun %bad-argument (name value expected)
  "Signal INVALID-ARGUMENT for the argument NAME with VALUE; EXPECTED says what is accepted."
  (error 'invalid-argument :name name :value value :expected expected))

(defmacro %check-arg (var type expected)
  "Signal INVALID-ARGUMENT unless VAR is of TYPE.  After it the compiler knows the type."
  `(unless (typep ,var ',type)
     (%bad-argument ',var ,var ,expected)))

;;; The structure.

(declaim (inline %make-3d-vector))
(defstruct (3d-vector (:constructor %make-3d-vector (x y z))
                      (:conc-name %v-)
                      (:copier nil)
                      (:predicate 3d-vector-p))
  "An immutable 3d vector of double-floats (metres, newtons … in SI units)."
  (x 0d0 :type double-float :read-only t)
  (y 0d0 :type double-float :read-only t)
  (z 0d0 :type double-float :read-only t))

(setf (documentation '3d-vector-p 'function)
      "True when OBJECT is a 3D-VECTOR.")

(declaim (inline make-3d-vector))
(defun make-3d-vector (x y z)
  "A new immutable 3D-VECTOR with components X, Y, Z (reals, coerced to
DOUBLE-FLOAT).  Signals NON-FINITE-VALUE for NaN or infinities and
INVALID-ARGUMENT for non-reals."
  (%make-3d-vector (%finite x 'x 'make-3d-vector)
                   (%finite y 'y 'make-3d-vector)
                   (%finite z 'z 'make-3d-vector)))

(defvar *zero-vector* (%make-3d-vector 0d0 0d0 0d0))

(declaim (inline zero-vector))
(defun zero-vector ()
  "The 3D-VECTOR (0 0 0).  Vectors are immutable, so the same object is
returned every time."
  *zero-vector*)

(defmethod print-object ((v 3d-vector) stream)
  (print-unreadable-object (v stream :type t)
    (format stream "(~A ~A ~A)" (%fixed (%v-x v)) (%fixed (%v-y v)) (%fixed (%v-z v)))))

(defmethod make-load-form ((v 3d-vector) &optional environment)
  (declare (ignore environment))
  `(%make-3d-vector ,(%v-x v) ,(%v-y v) ,(%v-z v)))

(defun %fixed (d)
  "D printed with three decimals (millimetres for metres); -0 prints as 0."
  (format nil "~,3F" (+ d 0d0)))

(defun %compact (d)
  "D printed with up to four decimals, trailing zeros dropped (1.0 prints as 1)."
  (let* ((s (format nil "~,4F" (+ d 0d0)))
         (end (length s)))
    (when (find #\. s)
      (loop while (char= (char s (1- end)) #\0) do (decf end))
      (when (char= (char s (1- end)) #\.) (decf end)))
    (let ((r (subseq s 0 end)))
      (if (string= r "-0") "0" r))))

;;; Arithmetic.  All inline: in a caller that knows its argument types the
;;; checks vanish and no intermediate vector is boxed more than needed.

(declaim (inline v+ v- v* v-neg v-dot v-cross v-norm v-dist))

(defun v+ (a b)
  "The sum of the 3D-VECTORs A and B, a new vector."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (%make-3d-vector (+ (%v-x a) (%v-x b)) (+ (%v-y a) (%v-y b)) (+ (%v-z a) (%v-z b))))

(defun v- (a b)
  "The difference A − B of the 3D-VECTORs A and B, a new vector."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (%make-3d-vector (- (%v-x a) (%v-x b)) (- (%v-y a) (%v-y b)) (- (%v-z a) (%v-z b))))

(defun v* (v s)
  "The 3D-VECTOR V scaled by the finite real S, a new vector."
  (%check-arg v 3d-vector "a 3d-vector")
  (let ((s (%finite s 's 'v*)))
    (%make-3d-vector (* s (%v-x v)) (* s (%v-y v)) (* s (%v-z v)))))

(defun v-neg (v)
  "The 3D-VECTOR −V."
  (%check-arg v 3d-vector "a 3d-vector")
  (%make-3d-vector (- (%v-x v)) (- (%v-y v)) (- (%v-z v))))

(defun v-dot (a b)
  "The dot product of the 3D-VECTORs A and B, a DOUBLE-FLOAT."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (+ (* (%v-x a) (%v-x b)) (* (%v-y a) (%v-y b)) (* (%v-z a) (%v-z b))))

(defun v-cross (a b)
  "The cross product A × B of the 3D-VECTORs A and B (right-handed), a new vector."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (let ((ax (%v-x a)) (ay (%v-y a)) (az (%v-z a))
        (bx (%v-x b)) (by (%v-y b)) (bz (%v-z b)))
    (%make-3d-vector (- (* ay bz) (* az by))
                     (- (* az bx) (* ax bz))
                     (- (* ax by) (* ay bx)))))

(declaim (inline %hypot3))
(defun %hypot3 (a b c)
  (declare (double-float a b c))
  (sqrt (+ (* a a) (* b b) (* c c))))

(defun v-norm (v)
  "The Euclidean length of the 3D-VECTOR V, a non-negative DOUBLE-FLOAT."
  (%check-arg v 3d-vector "a 3d-vector")
  (%hypot3 (%v-x v) (%v-y v) (%v-z v)))

(defun v-dist (a b)
  "The Euclidean distance between the points A and B (3D-VECTORs), a DOUBLE-FLOAT."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (%hypot3 (- (%v-x a) (%v-x b)) (- (%v-y a) (%v-y b)) (- (%v-z a) (%v-z b))))

(defun v-normalize (v)
  "The unit 3D-VECTOR along V.  Signals INVALID-ARGUMENT when V has zero length."
  (%check-arg v 3d-vector "a 3d-vector")
  (let ((n (%hypot3 (%v-x v) (%v-y v) (%v-z v))))
    (if (> n 0d0)
        (%make-3d-vector (/ (%v-x v) n) (/ (%v-y v) n) (/ (%v-z v) n))
        (%bad-argument 'v v "a vector of non-zero length"))))

(defun v= (a b &optional (tolerance 1d-9))
  "True when the 3D-VECTORs A and B are at most TOLERANCE (metres, a
non-negative real; default 1e-9) apart."
  (%check-arg a 3d-vector "a 3d-vector")
  (%check-arg b 3d-vector "a 3d-vector")
  (<= (v-dist a b) (%finite tolerance 'tolerance 'v=)))
