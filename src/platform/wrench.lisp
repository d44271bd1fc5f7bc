;;;; Wrenches (force + torque in the sensor frame) and the wrench fluent.

(in-package #:assembly.platform)

(defstruct (wrench (:constructor %make-wrench (force torque stamp frame)))
  "A force-torque reading: FORCE (N) and TORQUE (N·m) as 3d-vectors in the
frame FRAME (a keyword, normally :sensor), taken at STAMP (seconds on the
robot's clock).  Immutable."
  (force nil :type 3d-vector :read-only t)
  (torque nil :type 3d-vector :read-only t)
  (stamp 0d0 :type double-float :read-only t)
  (frame :sensor :type symbol :read-only t))

(defmethod print-object ((w wrench) s)
  (print-unreadable-object (w s :type t)
    (format s "F(~,3F ~,3F ~,3F) T(~,4F ~,4F ~,4F) @~,3F"
            (x (wrench-force w)) (y (wrench-force w)) (z (wrench-force w))
            (x (wrench-torque w)) (y (wrench-torque w)) (z (wrench-torque w))
            (wrench-stamp w))))

(defun make-wrench (&key (force (make-3d-vector 0 0 0))
                      (torque (make-3d-vector 0 0 0))
                      (stamp 0d0) (frame :sensor))
  "Make a WRENCH.  FORCE and TORQUE are 3d-vectors (finite by construction);
STAMP is a finite real (seconds).  Signals NON-FINITE-VALUE for a bad stamp."
  (unless (typep force '3d-vector)
    (error 'invalid-argument :name 'force :value force :expected "a 3d-vector"))
  (unless (typep torque '3d-vector)
    (error 'invalid-argument :name 'torque :value torque :expected "a 3d-vector"))
  (%make-wrench force torque (check-finite stamp 'stamp 'make-wrench) frame))

(defparameter +zero-wrench+ (make-wrench)
  "A wrench with zero force and torque, stamped 0.")

(defun wrench- (a b)
  "The wrench A minus B, component-wise, keeping A's stamp and frame."
  (%make-wrench (v- (wrench-force a) (wrench-force b))
                (v- (wrench-torque a) (wrench-torque b))
                (wrench-stamp a) (wrench-frame a)))

(defun aggregate-force (wrench)
  "|Fx| + |Fy| + |Fz| of WRENCH: the thesis' contact measure (listing 10).
NIL when WRENCH is NIL (no reading yet)."
  (when wrench
    (let ((f (wrench-force wrench)))
      (+ (abs (x f)) (abs (y f)) (abs (z f))))))

(defun force-magnitude (wrench)
  "Euclidean norm of WRENCH's force (N)."
  (v-norm (wrench-force wrench)))

(defun torque-magnitude (wrench)
  "Euclidean norm of WRENCH's torque (N·m)."
  (v-norm (wrench-torque wrench)))

(defvar *wrench-state-fluent* (make-fluent :name :wrench-state :value +zero-wrench+)
  "The fluent every backend writes its zero-compensated wrench readings to (a
WRENCH in the sensor frame).  Pulsed on every reading, also when unchanged,
so FL-ACTIVE / FL-GATE on it detect a silent sensor.  Global: one sensor.")

;;; Software zeroing: what the thesis had to do when its driver failed.
;;; A backend keeps the raw reading; the published one is raw minus offset.

;;; Software zeroing: what the thesis had to do when its driver failed.
;;; A backend keeps the raw reading; the published one is raw minus offset.

(defstruct (software-zero (:constructor make-software-zero ()))
  "Offset subtraction for a wrench sensor: the raw wrench taken at the last
zeroing (or none) is subtracted from every later raw reading."
  (%offset nil)
  (lock (bt:make-lock "software zero") :read-only t))

(defun software-zero-offset (zero)
  "The raw wrench ZERO subtracts, or NIL when never zeroed."
  (bt:with-lock-held ((software-zero-lock zero)) (software-zero-%offset zero)))

(defun reset-software-zero (zero raw)
  "Make RAW (a wrench, or NIL to stop compensating) the new offset of ZERO.
Safe from any thread."
  (bt:with-lock-held ((software-zero-lock zero))
    (setf (software-zero-%offset zero) raw)))

(defun wrench-sensor-state (zero raw)
  "RAW compensated by ZERO's offset (RAW itself when never zeroed)."
  (let ((offset (software-zero-offset zero)))
    (if offset (wrench- raw offset) raw)))
