;;;; A small, seeded, deterministic random generator of our own, so that
;;;; sensor traces and world errors are reproducible across runs, machines
;;;; and SBCL versions (CL:RANDOM's sequence is implementation-defined).
;;;;
;;;; xoshiro256** (Blackman & Vigna) seeded through splitmix64; Gaussian
;;;; deviates by the Marsaglia polar method.

(in-package #:assembly.sim)

(deftype u64 () '(unsigned-byte 64))

(defmacro %u64 (form) `(ldb (byte 64 0) ,form))

(declaim (inline %rotl))
(defun %rotl (x k)
  (declare (type u64 x) (type (integer 0 63) k))
  (%u64 (logior (ash x k) (ash x (- k 64)))))

(defstruct (rng (:constructor %make-rng (s0 s1 s2 s3)) (:copier nil))
  "State of a xoshiro256** generator.  Not thread-safe: each user (a sensor,
the world-error sampler) owns its own generator."
  (s0 0 :type u64) (s1 0 :type u64) (s2 0 :type u64) (s3 0 :type u64)
  (spare nil :type (or null double-float)))

(defun %splitmix64 (state)
  "One splitmix64 step: returns (values output new-state)."
  (declare (type u64 state))
  (let* ((s (%u64 (+ state #x9E3779B97F4A7C15)))
         (z s))
    (setf z (%u64 (* (logxor z (ash z -30)) #xBF58476D1CE4E5B9)))
    (setf z (%u64 (* (logxor z (ash z -27)) #x94D049BB133111EB)))
    (values (logxor z (ash z -31)) s)))

(defun make-rng (seed &optional (stream 0))
  "A generator seeded with the integer SEED.  STREAM (an integer) selects an
independent sub-stream, so one user seed can feed several generators (the
sensor, the localisation error, the object offsets) without one's draws
shifting another's.  Signals INVALID-ARGUMENT for a non-integer SEED."
  (unless (integerp seed)
    (error 'invalid-argument :name 'seed :value seed :expected "an integer"))
  (unless (integerp stream)
    (error 'invalid-argument :name 'stream :value stream :expected "an integer"))
  (let ((state (%u64 (logxor (%u64 seed) (%u64 (* (1+ stream) #xD1B54A32D192ED03)))))
        (words '()))
    (dotimes (i 4)
      (multiple-value-bind (out next) (%splitmix64 state)
        (push out words) (setf state next)))
    (apply #'%make-rng (nreverse words))))

(defun rng-next-u64 (rng)
  "The next 64-bit unsigned integer of RNG."
  (let* ((s0 (rng-s0 rng)) (s1 (rng-s1 rng)) (s2 (rng-s2 rng)) (s3 (rng-s3 rng))
         (result (%u64 (* (%rotl (%u64 (* s1 5)) 7) 9)))
         (tt (%u64 (ash s1 17))))
    (declare (type u64 s0 s1 s2 s3 result tt))
    (setf s2 (logxor s2 s0)
          s3 (logxor s3 s1)
          s1 (logxor s1 s2)
          s0 (logxor s0 s3)
          s2 (logxor s2 tt)
          s3 (%rotl s3 45))
    (setf (rng-s0 rng) s0 (rng-s1 rng) s1 (rng-s2 rng) s2 (rng-s3 rng) s3)
    result))

(defun rng-uniform (rng)
  "A double-float uniform on [0, 1) from the top 53 bits of the next draw."
  (* (ash (rng-next-u64 rng) -11) #.(scale-float 1d0 -53)))

(defun rng-uniform-range (rng lo hi)
  "A double-float uniform on [LO, HI)."
  (+ lo (* (- hi lo) (rng-uniform rng))))

(defun rng-gaussian (rng &optional (mean 0d0) (sd 1d0))
  "A normal deviate with MEAN and standard deviation SD (doubles).  An SD of
zero returns MEAN without consuming a draw, so a noiseless configuration
leaves the stream untouched."
  (if (zerop sd)
      (coerce mean 'double-float)
      (let ((z (or (shiftf (rng-spare rng) nil)
                   (loop
                     (let* ((u (- (* 2d0 (rng-uniform rng)) 1d0))
                            (v (- (* 2d0 (rng-uniform rng)) 1d0))
                            (s (+ (* u u) (* v v))))
                       (when (and (< 0d0 s) (< s 1d0))
                         (let ((f (sqrt (/ (* -2d0 (log s)) s))))
                           (setf (rng-spare rng) (* v f))
                           (return (* u f)))))))))
        (+ mean (* sd z)))))

(defun rng-bernoulli (rng p)
  "True with probability P (0 never draws)."
  (and (plusp p) (< (rng-uniform rng) p)))
