;;;; Tests for src/transforms: randomized properties with a fixed seed, plus
;;;; hand-picked edge cases (half turns, gimbal lock, bad input).

(defpackage #:assembly.tests.transforms
  (:use #:cl #:assembly.transforms)
  (:import-from #:assembly.tests #:approx=)
  (:import-from #:assembly.core #:invalid-argument #:non-finite-value))

(in-package #:assembly.tests.transforms)

(fiveam:def-suite transforms :in assembly.tests:all
  :description "3d vectors, quaternions, poses and transforms.")
(fiveam:in-suite transforms)

;;; Random geometry from a fixed seed, so a failure reproduces.

(defparameter *cases* 500 "Random cases per property.")

(defvar *rs* (sb-ext:seed-random-state 20240611))

(defmacro with-fixed-seed ((&optional (seed 20240611)) &body body)
  `(let ((*rs* (sb-ext:seed-random-state ,seed))) ,@body))

(defun rnd (lo hi) (+ lo (random (- hi lo) *rs*)))

(defun random-vector (&optional (scale 10d0))
  (make-3d-vector (rnd (- scale) scale) (rnd (- scale) scale) (rnd (- scale) scale)))

(defun random-unit-vector ()
  (loop for v = (random-vector 1d0)
        when (> (v-norm v) 1d-3) return (v-normalize v)))

(defun random-quaternion ()
  "A uniformly distributed unit quaternion (Shoemake), either sign of w."
  (let* ((u1 (rnd 0d0 1d0)) (u2 (rnd 0d0 (* 2 pi))) (u3 (rnd 0d0 (* 2 pi)))
         (a (sqrt (- 1 u1))) (b (sqrt u1)))
    (make-quaternion (* a (sin u2)) (* a (cos u2)) (* b (sin u3)) (* b (cos u3)))))

(defun random-transform ()
  (make-transform (random-vector) (random-quaternion)))

(defun neg-q (q) (make-quaternion (- (x q)) (- (y q)) (- (z q)) (- (w q))))

(defun q-close (a b tol)
  "A and B equal componentwise within TOL, or equal up to sign."
  (flet ((same (s) (every (lambda (f) (<= (abs (- (funcall f a) (* s (funcall f b)))) tol))
                           (list #'x #'y #'z #'w))))
    (or (same 1) (same -1))))

(defun identity-transform-p (tf tol)
  (and (<= (v-norm (translation tf)) tol)
       (<= (angle-between-quaternions (rotation tf) (make-identity-rotation)) tol)))

(defun nan () (sb-kernel:make-double-float -524288 0))

;;; Properties.

(fiveam:test transforms.inverse-compose-is-identity
  (with-fixed-seed ()
    (let ((worst 0d0) (bad 0))
      (dotimes (i *cases*)
        (let* ((tf (random-transform)) (p (random-vector))
               (left (transform* (transform-inv tf) tf))
               (right (transform* tf (transform-inv tf)))
               (back (transform-point (transform-inv tf) (transform-point tf p))))
          (setf worst (max worst (v-norm (translation left)) (v-norm (translation right))
                           (v-dist back p)))
          (unless (and (identity-transform-p left 1d-12) (identity-transform-p right 1d-12)
                       (v= back p 1d-12))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D cases off identity (worst ~,2E)" bad *cases* worst))))

(fiveam:test transforms.rotation-preserves-length-and-angles
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let* ((q (random-quaternion)) (a (random-vector)) (b (random-vector))
               (ra (rotate q a)) (rb (rotate q b))
               ;; a non-unit quaternion is the same rotation
               (q3 (make-quaternion (* 3 (x q)) (* 3 (y q)) (* 3 (z q)) (* 3 (w q)))))
          (unless (and (approx= (v-norm ra) (v-norm a) 1d-12)
                       (approx= (v-dot ra rb) (v-dot a b) 1d-11)
                       (v= (v-cross ra rb) (rotate q (v-cross a b)) 1d-11)
                       (v= (rotate q3 a) ra 1d-12)
                       (v= (rotate (neg-q q) a) ra 1d-12)
                       (v= (rotate (q-inv q) ra) a 1d-12))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D rotations distorted" bad *cases*))))

(fiveam:test transforms.product-is-composition
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let ((a (random-quaternion)) (b (random-quaternion)) (v (random-vector)))
          (unless (v= (rotate (q* a b) v) (rotate a (rotate b v)) 1d-11)
            (incf bad))))
      (fiveam:is (zerop bad)))))

(defun matrix-times (m v)
  (flet ((row (i) (+ (* (aref m i 0) (x v)) (* (aref m i 1) (y v)) (* (aref m i 2) (z v)))))
    (make-3d-vector (row 0) (row 1) (row 2))))

(fiveam:test transforms.matrix-round-trip-both-signs
  (with-fixed-seed ()
    (let ((bad 0) (signs (list 0 0)))
      (dotimes (i *cases*)
        (let* ((q (random-quaternion)) (nq (neg-q q))
               (m (quaternion->matrix q)) (mn (quaternion->matrix nq))
               (back (matrix->quaternion m)) (v (random-vector)))
          (incf (nth (if (minusp (w q)) 1 0) signs))
          (unless (and (loop for i below 3 always
                             (loop for j below 3 always (approx= (aref m i j) (aref mn i j) 1d-15)))
                       (v= (matrix-times m v) (rotate q v) 1d-11)
                       (>= (w back) 0d0)
                       (q-close back q 1d-12)
                       (q-close (matrix->quaternion mn) nq 1d-12)
                       (approx= (q-norm back) 1d0 1d-14))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D matrix round trips failed" bad *cases*)
      (fiveam:is (every (lambda (n) (> n 100)) signs) "both signs of w sampled: ~S" signs))))

(fiveam:test transforms.matrix-half-turns-and-homogeneous
  ;; trace = −1: the branches of Shepperd's method other than the w one
  (dolist (axis (list (make-3d-vector 1 0 0) (make-3d-vector 0 1 0) (make-3d-vector 0 0 1)
                      (make-3d-vector 1 1 0) (make-3d-vector 0 1 -1) (make-3d-vector 1 1 1)))
    (let ((q (axis-angle->quaternion axis pi)))
      (fiveam:is (q-close (matrix->quaternion (quaternion->matrix q)) q 1d-12)
                 "half turn about ~S" axis)))
  (let* ((q (rpy->quaternion 0.3d0 -0.2d0 1.1d0)) (m3 (quaternion->matrix q))
         (m4 (make-array '(4 4) :initial-element 0)))
    (dotimes (i 3) (dotimes (j 3) (setf (aref m4 i j) (aref m3 i j))))
    (setf (aref m4 0 3) 5 (aref m4 3 3) 1)
    (fiveam:is (q-close (matrix->quaternion m4) q 1d-12)))
  (fiveam:is (q-close (matrix->quaternion #2A((1 0 0) (0 1 0) (0 0 1)))
                      (make-identity-rotation) 0d0)))

(fiveam:test transforms.rpy-round-trip
  (with-fixed-seed ()
    (let ((bad-angles 0) (bad-quats 0))
      (dotimes (i *cases*)
        (let ((r (rnd (- pi) pi)) (p (rnd -1.5d0 1.5d0)) (yw (rnd (- pi) pi)))
          (multiple-value-bind (r2 p2 y2) (quaternion->rpy (rpy->quaternion r p yw))
            (unless (and (approx= r r2 1d-9) (approx= p p2 1d-9) (approx= yw y2 1d-9))
              (incf bad-angles))))
        (let ((q (random-quaternion)))
          (unless (q= (multiple-value-call #'rpy->quaternion (quaternion->rpy q)) q 1d-9)
            (incf bad-quats))))
      (fiveam:is (zerop bad-angles) "rpy → q → rpy failed ~D times" bad-angles)
      (fiveam:is (zerop bad-quats) "q → rpy → q failed ~D times" bad-quats)))
  ;; gimbal lock: pitch ±π/2 still round-trips as a rotation
  (dolist (p (list (/ pi 2) (- (/ pi 2))))
    (let ((q (rpy->quaternion 0.4d0 p -0.7d0)))
      (fiveam:is (q= (multiple-value-call #'rpy->quaternion (quaternion->rpy q)) q 1d-9))
      (fiveam:is (approx= (nth-value 1 (quaternion->rpy q)) p 1d-7))))
  ;; fixed axes x, y, z: q = q_z(yaw) q_y(pitch) q_x(roll)
  (let ((ex (make-3d-vector 1 0 0)) (ey (make-3d-vector 0 1 0)) (ez (make-3d-vector 0 0 1)))
    (fiveam:is (q= (rpy->quaternion 0.1d0 0.2d0 0.3d0)
                   (q* (axis-angle->quaternion ez 0.3d0)
                       (q* (axis-angle->quaternion ey 0.2d0) (axis-angle->quaternion ex 0.1d0)))
                   1d-14))
    (fiveam:is (v= (rotate (rpy->quaternion 0 0 (/ pi 2)) ex) ey 1d-15))))

(fiveam:test transforms.axis-angle
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let* ((axis (random-unit-vector)) (angle (rnd 0d0 pi))
               (q (axis-angle->quaternion (v* axis (rnd 0.1d0 5d0)) angle))
               (perp (v-normalize (v-cross axis (random-unit-vector))))
               (turned (rotate q perp)))
          (unless (and (approx= (q-norm q) 1d0 1d-14)
                       (v= (rotate q axis) axis 1d-12)
                       (approx= (v-dot perp turned) (cos angle) 1d-12)
                       ;; right-hand rule: perp × turned points along +axis
                       (v= (v-cross perp turned) (v* axis (sin angle)) 1d-12)
                       (approx= (angle-between-quaternions (make-identity-rotation) q) angle 1d-12)
                       (multiple-value-bind (axis2 angle2) (quaternion->axis-angle q)
                         (and (v= axis2 axis 1d-9) (approx= angle2 angle 1d-12))))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D axis-angle cases failed" bad *cases*)))
  (multiple-value-bind (axis angle) (quaternion->axis-angle (make-identity-rotation))
    (fiveam:is (v= axis (make-3d-vector 1 0 0) 0d0))
    (fiveam:is (= angle 0d0))))

(fiveam:test transforms.slerp-endpoints-and-midpoint
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let* ((a (random-quaternion)) (b (random-quaternion))
               (total (angle-between-quaternions a b))
               (mid (slerp a b 0.5d0)) (quarter (slerp a b 0.25d0)))
          (unless (and (q= (slerp a b 0) a 1d-9)
                       (q= (slerp a b 1) b 1d-9)
                       (approx= (q-norm mid) 1d0 1d-14)
                       (approx= (angle-between-quaternions a mid) (/ total 2) 1d-9)
                       (approx= (angle-between-quaternions mid b) (/ total 2) 1d-9)
                       (approx= (angle-between-quaternions a quarter) (/ total 4) 1d-9))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D slerp cases failed" bad *cases*)))
  ;; nearly identical orientations take the linear branch and stay unit
  (let* ((a (rpy->quaternion 0.1d0 0.2d0 0.3d0))
         (b (rpy->quaternion 0.1d0 0.2d0 (+ 0.3d0 1d-10)))
         (m (slerp a b 0.5d0)))
    (fiveam:is (approx= (q-norm m) 1d0 1d-15))
    (fiveam:is (approx= (nth-value 2 (quaternion->rpy m)) (+ 0.3d0 5d-11) 1d-13)))
  ;; −q is the same orientation: no motion at all along the shorter arc
  (let ((a (rpy->quaternion 0.5d0 -0.5d0 2d0)))
    (fiveam:is (q= (slerp a (neg-q a) 0.5d0) a 1d-12)))
  ;; a half turn apart (q·q' = 0): the midpoint is a quarter turn from both
  (let* ((a (make-identity-rotation)) (b (axis-angle->quaternion (make-3d-vector 0 0 1) pi))
         (m (slerp a b 0.5d0)))
    (fiveam:is (approx= (angle-between-quaternions a m) (/ pi 2) 1d-12))
    (fiveam:is (approx= (angle-between-quaternions m b) (/ pi 2) 1d-12))))

(fiveam:test transforms.compose-is-associative
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let* ((a (random-transform)) (b (random-transform)) (c (random-transform))
               (p (random-vector)))
          (unless (and (transform= (transform* (transform* a b) c)
                                   (transform* a (transform* b c)) 1d-12)
                       (transform= (transform* a b c) (transform* a (transform* b c)) 1d-12)
                       (v= (transform-point (transform* a b) p)
                           (transform-point a (transform-point b p)) 1d-12))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D compositions failed" bad *cases*))))

;;; Poses.

(fiveam:test transforms.poses
  (with-fixed-seed ()
    (let ((bad 0))
      (dotimes (i *cases*)
        (let* ((tf (random-transform)) (p (make-pose (random-vector) (random-quaternion)))
               (moved (transform-pose tf p)) (d (random-vector)))
          (unless (and (pose= (list->pose (pose->list p)) p 1d-15)
                       (pose= (transform->pose (pose->transform p)) p 1d-15)
                       (pose= (transform-pose (transform-inv tf) moved) p 1d-12)
                       (v= (origin moved) (transform-point tf (origin p)) 1d-12)
                       (v= (transform-direction tf d) (rotate (rotation tf) d) 0d0)
                       ;; a pose read as a transform is the same transform
                       (transform= (transform* p tf) (transform* (pose->transform p) tf) 1d-15))
            (incf bad))))
      (fiveam:is (zerop bad) "~D of ~D pose cases failed" bad *cases*)))
  (let* ((p (make-pose (make-3d-vector 1 2 3) (rpy->quaternion 0 0 0.5d0)))
         (q (translate-pose p :x 0.1d0 :z -1)))
    (fiveam:is (v= (origin q) (make-3d-vector 1.1d0 2 2) 1d-15))
    (fiveam:is (eq (orientation q) (orientation p)))
    (fiveam:is (approx= (pose-yaw p) 0.5d0 1d-15))
    (multiple-value-bind (metres radians) (pose-distance p q)
      (fiveam:is (approx= metres (sqrt 1.01d0) 1d-15))
      (fiveam:is (approx= radians 0d0 1d-15)))
    (fiveam:is (pose= p (make-pose (origin p) (neg-q (orientation p)))) "q and -q")
    (fiveam:is (not (pose= p q 0.5d0)))
    (fiveam:is (pose= p q 1.1d0)))
  ;; orientations are normalised on construction
  (fiveam:is (approx= (q-norm (orientation (make-pose (zero-vector) (make-quaternion 0 0 2 2))))
                      1d0 1d-15))
  (fiveam:is (equal (pose->list (list->pose '(1 2 3 0 0 0 1)))
                    '(1d0 2d0 3d0 0d0 0d0 0d0 1d0))))

(fiveam:test transforms.readers-and-arithmetic
  (let ((v (make-3d-vector 1 2 3)) (q (make-quaternion 0.5d0 -0.5d0 0.5d0 -0.5d0)))
    (fiveam:is (equal (list (x v) (y v) (z v)) '(1d0 2d0 3d0)))
    (fiveam:is (equal (list (x q) (y q) (z q) (w q)) '(0.5d0 -0.5d0 0.5d0 -0.5d0)))
    (fiveam:is (v= (v+ v (v-neg v)) (zero-vector) 0d0))
    (fiveam:is (v= (v- v (make-3d-vector 1 1 1)) (make-3d-vector 0 1 2) 0d0))
    (fiveam:is (v= (v* v 2) (make-3d-vector 2 4 6) 0d0))
    (fiveam:is (= (v-dot v v) 14d0))
    (fiveam:is (v= (v-cross (make-3d-vector 1 0 0) (make-3d-vector 0 1 0)) (make-3d-vector 0 0 1) 0d0))
    (fiveam:is (approx= (v-norm (v-normalize v)) 1d0 1d-15))
    (fiveam:is (= (v-dist v (make-3d-vector 1 2 5)) 2d0))
    (fiveam:is (v= v (make-3d-vector 1 2 (+ 3 1d-10))))
    (fiveam:is (not (v= v (make-3d-vector 1 2 (+ 3 1d-8)))))
    (fiveam:is (q= (q* q (q-inv q)) (make-identity-rotation) 1d-15))))

(fiveam:test transforms.print-forms
  (fiveam:is (string= (princ-to-string (make-pose (make-3d-vector 0.1d0 0 0.7d0)
                                                  (make-identity-rotation)))
                      "#<POSE (0.100 0.000 0.700) (0 0 0 1)>"))
  (fiveam:is (string= (princ-to-string (make-3d-vector -0d0 1.23456d0 -2))
                      "#<3D-VECTOR (0.000 1.235 -2.000)>"))
  (fiveam:is (string= (princ-to-string (make-quaternion 0 0 0.5d0 0.70710678d0))
                      "#<QUATERNION (0 0 0.5 0.7071)>"))
  (fiveam:is (string= (princ-to-string (make-transform (make-3d-vector 1 0 0)
                                                       (make-identity-rotation)))
                      "#<TRANSFORM (1.000 0.000 0.000) (0 0 0 1)>")))

;;; Bad input: every case must signal the typed condition, never a raw
;;; arithmetic or type error.

(defmacro signals-exactly (type form)
  "Assert FORM signals a condition of TYPE (and, for INVALID-ARGUMENT, not the
NON-FINITE-VALUE subtype, which is for NaN and infinities)."
  `(fiveam:is (eq :ok (handler-case (progn ,form :no-condition)
                        (,type (c) (if (and (eq ',type 'invalid-argument)
                                            (typep c 'non-finite-value))
                                       :wrong-subtype :ok))
                        (error (c) (type-of c))))
              "~S should signal ~S" ',form ',type))

(fiveam:test transforms.bad-input-is-typed
  (let ((v (make-3d-vector 1 2 3)) (q (make-identity-rotation))
        (+inf sb-ext:double-float-positive-infinity)
        (-inf sb-ext:double-float-negative-infinity)
        (single-nan (sb-kernel:make-single-float -4194304)))
    (dolist (bad (list (nan) +inf -inf single-nan sb-ext:single-float-positive-infinity
                       (expt 10 400)))
      (signals-exactly non-finite-value (make-3d-vector bad 0 0))
      (signals-exactly non-finite-value (make-3d-vector 0 0 bad))
      (signals-exactly non-finite-value (make-quaternion 0 0 0 bad))
      (signals-exactly non-finite-value (rpy->quaternion 0 bad 0))
      (signals-exactly non-finite-value (axis-angle->quaternion v bad))
      (signals-exactly non-finite-value (v* v bad))
      (signals-exactly non-finite-value (slerp q q bad))
      (signals-exactly non-finite-value (translate-pose (make-identity-pose) :y bad))
      (signals-exactly non-finite-value (list->pose (list 0 0 0 0 0 bad 1)))
      (signals-exactly non-finite-value
                       (matrix->quaternion (make-array '(3 3) :initial-element bad))))
    (dolist (bad (list "1" :one nil #c(1 2) (list 1)))
      (signals-exactly invalid-argument (make-3d-vector bad 0 0))
      (signals-exactly invalid-argument (make-quaternion 0 bad 0 1))
      (signals-exactly invalid-argument (rpy->quaternion bad 0 0))
      (signals-exactly invalid-argument (v* v bad))
      (signals-exactly invalid-argument (v+ v bad))
      (signals-exactly invalid-argument (x bad))
      (signals-exactly invalid-argument (w bad))
      (signals-exactly invalid-argument (rotate q bad))
      (signals-exactly invalid-argument (rotate bad v))
      (signals-exactly invalid-argument (make-pose bad q))
      (signals-exactly invalid-argument (make-pose v bad))
      (signals-exactly invalid-argument (make-transform v bad))
      (signals-exactly invalid-argument (transform-point bad v))
      (signals-exactly invalid-argument (transform* (make-identity-pose) bad))
      (signals-exactly invalid-argument (origin bad))
      (signals-exactly invalid-argument (list->pose bad))
      (signals-exactly invalid-argument (matrix->quaternion bad)))
    ;; values that are finite but meaningless
    (signals-exactly invalid-argument (v-normalize (zero-vector)))
    (signals-exactly invalid-argument (q-normalize (make-quaternion 0 0 0 0)))
    (signals-exactly invalid-argument (make-pose v (make-quaternion 0 0 0 0)))
    (signals-exactly invalid-argument (rotate (make-quaternion 0 0 0 0) v))
    (signals-exactly invalid-argument (axis-angle->quaternion (zero-vector) 1))
    (signals-exactly invalid-argument (list->pose '(1 2 3)))
    (signals-exactly invalid-argument (list->pose '(1 2 3 0 0 0 . 1)))
    (signals-exactly not-a-rotation (matrix->quaternion #2A((2 0 0) (0 1 0) (0 0 1))))
    (signals-exactly not-a-rotation (matrix->quaternion #2A((-1 0 0) (0 1 0) (0 0 1))))
    (signals-exactly invalid-argument (matrix->quaternion #2A((1 0) (0 1))))
    ;; the report names the argument
    (fiveam:is (search "NaN" (handler-case (make-3d-vector 0 (nan) 0)
                               (non-finite-value (c) (princ-to-string c)))))))

;;; Library hygiene.

(fiveam:test transforms.literals-survive-compile-file
  ;; make-load-form: a literal pose in a compiled file loads back equal
  (uiop:with-temporary-file (:pathname src :type "lisp" :keep nil)
    (with-open-file (out src :direction :output :if-exists :supersede)
      (write-string "(in-package #:assembly.tests.transforms)
(defparameter *literal* '#.(list (make-pose (make-3d-vector 1 2 3) (rpy->quaternion 0.1d0 0 0))
                                 (make-transform (make-3d-vector 0 0 1) (make-identity-rotation))))"
                    out))
    (let ((fasl (let ((*error-output* (make-broadcast-stream)))
                  (compile-file src :output-file (make-pathname :type "fasl" :defaults src)))))
      (unwind-protect
           (progn
             (load fasl)
             (let ((p (first (symbol-value '*literal*))) (tf (second (symbol-value '*literal*))))
               (fiveam:is (pose= p (make-pose (make-3d-vector 1 2 3) (rpy->quaternion 0.1d0 0 0)) 1d-15))
               (fiveam:is (transform= tf (make-transform (make-3d-vector 0 0 1)
                                                         (make-identity-rotation)) 1d-15))))
        (delete-file fasl)))))

(fiveam:test transforms.every-export-documented
  (let ((missing '()))
    (do-external-symbols (s '#:assembly.transforms)
      (unless (or (documentation s 'function) (documentation s 'type)
                  (documentation s 'structure))
        (push s missing)))
    (fiveam:is (null missing) "undocumented: ~S" missing)))
