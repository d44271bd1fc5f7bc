;;;; The wrench sensor model: a pure-Lisp pipeline from the true wrench the
;;;; physics computes (every physics step) to the frames the sensor
;;;; publishes (at its own rate), with the imperfections of a real
;;;; force-torque sensor.  Stages, in order:
;;;;
;;;;   true wrench ─► first-order low-pass ─► latency (delay line)
;;;;     ─► sampling at RATE-HZ ─► + bias (slow random walk) + Gaussian noise
;;;;     ─► faults: stutter (dropped frames), NaN frames, death ─► sink
;;;;
;;;; Everything random comes from the model's own seeded RNG, so the same
;;;; seed and the same input give the identical frame sequence.

(in-package #:assembly.sim)

(deftype wrench-vector () '(simple-array double-float (6)))

(defun make-wrench-vector (&optional (fx 0d0) (fy 0d0) (fz 0d0) (tx 0d0) (ty 0d0) (tz 0d0))
  "A fresh 6-vector Fx Fy Fz Tx Ty Tz of doubles."
  (let ((v (make-array 6 :element-type 'double-float)))
    (setf (aref v 0) (float fx 1d0) (aref v 1) (float fy 1d0) (aref v 2) (float fz 1d0)
          (aref v 3) (float tx 1d0) (aref v 4) (float ty 1d0) (aref v 5) (float tz 1d0))
    v))

(defun wrench-vector-finite-p (v)
  "True when no component of the 6-vector V is a NaN or an infinity."
  (every (lambda (x) (not (or (sb-ext:float-nan-p x) (sb-ext:float-infinity-p x)))) v))

(defconstant +quiet-nan-high-word+ -524288
  "High 32 bits of the IEEE double quiet NaN used for injected NaN frames.")

(defun %nan ()
  (sb-kernel:make-double-float +quiet-nan-high-word+ 0))

(defstruct (sensor-config (:constructor %make-sensor-config))
  "The numbers that define a simulated wrench sensor (see SENSOR-PRESET).
Times are simulated seconds.  Immutable by convention."
  (rate-hz 125d0 :type double-float)             ; publishing rate
  (force-noise 0d0 :type double-float)           ; Gaussian sd per frame, N
  (torque-noise 0d0 :type double-float)          ; Gaussian sd per frame, N·m
  (force-drift 0d0 :type double-float)           ; bias random walk, N/√s
  (torque-drift 0d0 :type double-float)          ; bias random walk, N·m/√s
  (lowpass-hz nil :type (or null double-float))  ; first-order cut-off
  (latency 0d0 :type double-float)               ; s between physics and frame
  (stutter-probability 0d0 :type double-float)   ; chance a frame starts a dropout
  (stutter-frames 3d0 :type double-float)        ; mean dropout length, frames
  (nan-probability 0d0 :type double-float)       ; chance a frame is NaN
  (nan-times '() :type list)                     ; frames due at these times are NaN
  (death-time nil :type (or null double-float))) ; sensor falls silent from then on

(defun %check-nonneg (value name)
  (let ((v (check-finite value name 'make-sensor-config)))
    (when (minusp v)
      (error 'invalid-argument :name name :value value :expected "a non-negative real"))
    v))

(defun %check-probability (value name)
  (let ((v (%check-nonneg value name)))
    (when (> v 1d0)
      (error 'invalid-argument :name name :value value :expected "a probability in [0, 1]"))
    v))

(defun make-sensor-config (&key (rate-hz 125) (force-noise 0) (torque-noise 0)
                             (force-drift 0) (torque-drift 0) lowpass-hz (latency 0)
                             (stutter-probability 0) (stutter-frames 3)
                             (nan-probability 0) nan-times death-time)
  "A SENSOR-CONFIG, every argument checked.  RATE-HZ > 0 publishing rate;
FORCE-NOISE / TORQUE-NOISE Gaussian standard deviations (N, N·m) per frame;
FORCE-DRIFT / TORQUE-DRIFT bias random-walk intensities (N/√s, N·m/√s);
LOWPASS-HZ NIL or the cut-off of a first-order low-pass; LATENCY seconds;
STUTTER-PROBABILITY the chance that a frame starts a dropout whose length is
geometric with mean STUTTER-FRAMES; NAN-PROBABILITY the chance a frame is
NaN, NAN-TIMES simulated times whose next frame is NaN; DEATH-TIME NIL or the
simulated time from which the sensor publishes nothing.  Signals
INVALID-ARGUMENT or NON-FINITE-VALUE for a bad value."
  (let ((rate (check-finite rate-hz 'rate-hz 'make-sensor-config)))
    (unless (plusp rate)
      (error 'invalid-argument :name 'rate-hz :value rate-hz :expected "a positive rate"))
    (when lowpass-hz
      (unless (plusp (check-finite lowpass-hz 'lowpass-hz 'make-sensor-config))
        (error 'invalid-argument :name 'lowpass-hz :value lowpass-hz
                                 :expected "NIL or a positive cut-off frequency")))
    (unless (>= (%check-nonneg stutter-frames 'stutter-frames) 1d0)
      (error 'invalid-argument :name 'stutter-frames :value stutter-frames
                               :expected "a mean dropout length of at least 1 frame"))
    (unless (listp nan-times)
      (error 'invalid-argument :name 'nan-times :value nan-times :expected "a list of times"))
    (%make-sensor-config
     :rate-hz rate
     :force-noise (%check-nonneg force-noise 'force-noise)
     :torque-noise (%check-nonneg torque-noise 'torque-noise)
     :force-drift (%check-nonneg force-drift 'force-drift)
     :torque-drift (%check-nonneg torque-drift 'torque-drift)
     :lowpass-hz (and lowpass-hz (check-finite lowpass-hz 'lowpass-hz))
     :latency (%check-nonneg latency 'latency)
     :stutter-probability (%check-probability stutter-probability 'stutter-probability)
     :stutter-frames (check-finite stutter-frames 'stutter-frames)
     :nan-probability (%check-probability nan-probability 'nan-probability)
     :nan-times (sort (mapcar (lambda (x) (%check-nonneg x 'nan-times)) nan-times) #'<)
     :death-time (and death-time (%check-nonneg death-time 'death-time)))))

(defun sensor-period (config)
  "Seconds between two frames of CONFIG's sensor."
  (/ 1d0 (sensor-config-rate-hz config)))

;;; The running model.

(defstruct (sensor-model (:constructor %make-sensor-model))
  "The state of one simulated sensor: filter, delay line, bias, fault state
and counters.  Fed and read by the thread that steps the world only."
  (config nil :type sensor-config)
  (rng nil :type rng)
  (sink nil :type (or null function))      ; (lambda (stamp vector)) per frame
  (filtered (make-wrench-vector) :type wrench-vector)
  (last-time nil :type (or null double-float))
  ;; delay line: adjustable vector of (time . wrench-vector), oldest first
  (delay (make-array 16 :adjustable t :fill-pointer 0))
  (next-frame-time 0d0 :type double-float)
  (start-time 0d0 :type double-float)
  (frame-index 1 :type fixnum)          ; frame N is due at START + N·period
  (bias (make-wrench-vector) :type wrench-vector)
  (stutter-left 0 :type fixnum)
  (pending-nan-times '() :type list)
  (killed nil)
  (frames 0 :type fixnum)
  (dropped 0 :type fixnum)
  (nan-frames 0 :type fixnum))

(defun make-sensor-model (config &key (seed 0) sink (start-time 0d0))
  "A sensor model for CONFIG whose randomness comes from SEED.  SINK, a
function of (STAMP VECTOR), receives every published frame (VECTOR a fresh
6-vector Fx Fy Fz Tx Ty Tz that may hold NaNs).  The first frame is due one
period after START-TIME."
  (check-type config sensor-config)
  (%make-sensor-model :config config :rng (make-rng seed 1) :sink sink
                      :start-time (coerce start-time 'double-float)
                      :next-frame-time (+ (coerce start-time 'double-float)
                                          (sensor-period config))
                      :pending-nan-times (sensor-config-nan-times config)))

(defun sensor-kill (model)
  "Make MODEL fall silent for good (a dead sensor publishes nothing)."
  (setf (sensor-model-killed model) t))

(defun sensor-dead-p (model &optional time)
  "True when MODEL was killed or, given TIME, its death time has come."
  (or (sensor-model-killed model)
      (let ((death (sensor-config-death-time (sensor-model-config model))))
        (and death time (>= time death)))))

(defun %lowpass (model time input)
  (let* ((config (sensor-model-config model))
         (y (sensor-model-filtered model))
         (last (sensor-model-last-time model))
         (fc (sensor-config-lowpass-hz config)))
    (cond ((or (null fc) (null last))
           (replace y input))
          (t (let* ((dt (max 0d0 (- time last)))
                    (alpha (- 1d0 (exp (* -2d0 pi fc dt)))))
               (dotimes (i 6)
                 (incf (aref y i) (* alpha (- (aref input i) (aref y i))))))))
    (setf (sensor-model-last-time model) time)
    y))

(defun %delayed-sample (model time)
  "The filtered sample the sensor sees at TIME (the newest one at least
LATENCY old); drops older samples from the delay line.  Before the line
reaches back that far, the oldest sample (the sensor was already on)."
  (let* ((line (sensor-model-delay model))
         (target (- time (sensor-config-latency (sensor-model-config model))))
         (n (length line))
         (k (loop for i from (1- n) downto 0
                  when (<= (car (aref line i)) (+ target 1d-12)) return i)))
    (cond ((null k) (if (plusp n) (cdr (aref line 0)) (make-wrench-vector)))
          (t (let ((sample (cdr (aref line k))))
               (when (plusp k)          ; keep the chosen sample as the oldest
                 (replace line line :start2 k)
                 (setf (fill-pointer line) (- n k)))
               sample)))))

(defun %frame-faults (model time)
  "Decide the fate of the frame due at TIME: :DEAD, :DROPPED, :NAN or :OK.
Draws from the RNG in a fixed order so the sequence is reproducible."
  (let* ((config (sensor-model-config model))
         (rng (sensor-model-rng model)))
    (cond ((sensor-dead-p model time) :dead)
          ((plusp (sensor-model-stutter-left model))
           (decf (sensor-model-stutter-left model))
           :dropped)
          ((rng-bernoulli rng (sensor-config-stutter-probability config))
           ;; geometric length with mean STUTTER-FRAMES, this frame included
           (let ((p (/ 1d0 (sensor-config-stutter-frames config))))
             (setf (sensor-model-stutter-left model)
                   (loop for extra from 0 below 1000
                         until (rng-bernoulli rng p) finally (return extra))))
           :dropped)
          ((let ((due (sensor-model-pending-nan-times model)))
             (when (and due (<= (first due) (+ time 1d-9)))
               (setf (sensor-model-pending-nan-times model)
                     (member-if (lambda (x) (> x (+ time 1d-9))) due))
               t))
           :nan)
          ((rng-bernoulli rng (sensor-config-nan-probability config)) :nan)
          (t :ok))))

(defun %emit-frame (model time)
  (let* ((config (sensor-model-config model))
         (rng (sensor-model-rng model))
         (period (sensor-period config))
         (sample (%delayed-sample model time))
         (bias (sensor-model-bias model))
         (fate (%frame-faults model time)))
    ;; the bias drifts whether or not the frame gets out
    (let ((fd (* (sensor-config-force-drift config) (sqrt period)))
          (td (* (sensor-config-torque-drift config) (sqrt period))))
      (dotimes (i 6)
        (incf (aref bias i) (rng-gaussian rng 0d0 (if (< i 3) fd td)))))
    (ecase fate
      (:dead nil)
      (:dropped (incf (sensor-model-dropped model)))
      (:nan
       (incf (sensor-model-nan-frames model))
       (let ((v (make-wrench-vector)))
         (fill v (%nan))
         (when (sensor-model-sink model) (funcall (sensor-model-sink model) time v))))
      (:ok
       (let ((v (make-wrench-vector))
             (fn (sensor-config-force-noise config))
             (tn (sensor-config-torque-noise config)))
         (dotimes (i 6)
           (setf (aref v i) (+ (aref sample i) (aref bias i)
                               (rng-gaussian rng 0d0 (if (< i 3) fn tn)))))
         (incf (sensor-model-frames model))
         (when (sensor-model-sink model) (funcall (sensor-model-sink model) time v)))))
    fate))

(defun sensor-feed (model time input)
  "Feed MODEL the true wrench INPUT (a 6-vector in the sensor frame) computed
by the physics at simulated TIME, and publish every frame that has come due
up to TIME (through the sink).  Returns the number of frames that came due
(published or not).  TIME must not decrease."
  (declare (type wrench-vector input))
  (let ((filtered (%lowpass model time input)))
    (vector-push-extend (cons time (copy-seq filtered)) (sensor-model-delay model)))
  (let ((period (sensor-period (sensor-model-config model)))
        (due 0))
    (loop while (<= (sensor-model-next-frame-time model) (+ time 1d-12))
          do (%emit-frame model (sensor-model-next-frame-time model))
             (incf due)
             (setf (sensor-model-next-frame-time model)
                   (+ (sensor-model-start-time model)
                      (* (incf (sensor-model-frame-index model)) period))))
    due))
