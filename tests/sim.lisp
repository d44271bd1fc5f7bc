;;;; Tests of the simulated robot: RNG, clock, sensor model, presets, and
;;;; (with the physics) the gripper, the motions and injected faults.

(defpackage #:assembly.tests.sim
  (:use #:cl #:fiveam #:assembly.sim)
  (:import-from #:assembly.tests #:approx= #:with-timeout-and-leak-check))

(in-package #:assembly.tests.sim)

(def-suite sim :in assembly.tests:all :description "The simulated robot.")
(in-suite sim)

;;; Helpers: run a sensor model over a synthetic input and collect frames.

(defun collect-frames (config input-fn &key (seconds 1d0) (dt 1d-3) (seed 7))
  "Feed CONFIG's model INPUT-FN(time) → 6-vector every DT for SECONDS; return
the published frames as a list of (stamp . vector), oldest first."
  (let* ((frames '())
         (model (make-sensor-model config :seed seed
                                          :sink (lambda (s v) (push (cons s v) frames)))))
    (loop for i from 1 to (round seconds dt)
          do (sensor-feed model (* i dt) (funcall input-fn (* i dt))))
    (values (nreverse frames) model)))

(defun constant-input (&rest values)
  (let ((v (apply #'make-wrench-vector values)))
    (lambda (time) (declare (ignore time)) v)))

(defun mean (xs) (/ (reduce #'+ xs) (max 1 (length xs))))
(defun sd (xs) (let ((m (mean xs)))
                 (sqrt (/ (reduce #'+ (mapcar (lambda (x) (expt (- x m) 2)) xs))
                          (max 1 (1- (length xs)))))))

;;; RNG

(test rng.same-seed-same-sequence
  (let ((a (make-rng 123)) (b (make-rng 123)) (c (make-rng 124)) (d (make-rng 123 1)))
    (let ((sa (loop repeat 50 collect (rng-next-u64 a)))
          (sb (loop repeat 50 collect (rng-next-u64 b)))
          (sc (loop repeat 50 collect (rng-next-u64 c)))
          (sd (loop repeat 50 collect (rng-next-u64 d))))
      (is (equal sa sb))
      (is (not (equal sa sc)))
      (is (not (equal sa sd)) "streams of one seed are independent"))))

(test rng.known-first-draws
  ;; pins the algorithm: a change of generator would silently change every trace
  (let ((r (make-rng 42)))
    (is (= 13583771085161268 (rng-next-u64 r)))))

(test rng.gaussian-moments
  (let* ((r (make-rng 5))
         (xs (loop repeat 20000 collect (rng-gaussian r 1d0 2d0))))
    (is (approx= 1d0 (mean xs) 0.06d0))
    (is (approx= 2d0 (sd xs) 0.06d0))
    (is (every (lambda (u) (and (<= 0d0 u) (< u 1d0)))
               (loop repeat 1000 collect (rng-uniform r))))))

(test rng.bad-seed
  (signals assembly.core:invalid-argument (make-rng 1.5))
  (signals assembly.core:invalid-argument (make-rng "x")))

;;; Clock

(test clock.advance-and-pace
  (let ((c (make-sim-clock)))
    (is (= 0d0 (clock-now c)))
    (clock-advance c 0.25d0)
    (is (approx= 0.25d0 (clock-now c)))
    (is (null (clock-pace c)) "unpaced clock never blocks"))
  (let ((c (make-sim-clock :real-time-factor 10))
        (start (assembly.core:monotonic-seconds)))
    (clock-pace c)                      ; sets the anchor
    (clock-advance c 0.5d0)             ; 0.5 s simulated = 50 ms wall at 10x
    (clock-pace c)
    (is (>= (- (assembly.core:monotonic-seconds) start) 0.045d0))
    (is (< (- (assembly.core:monotonic-seconds) start) 0.5d0)))
  (signals assembly.core:invalid-argument (make-sim-clock :real-time-factor -1))
  (signals assembly.core:invalid-argument (make-sim-clock :real-time-factor 0)))

;;; Sensor model

(test sensor.publishes-at-its-rate
  (dolist (rate '(125 500 100))
    (let ((frames (collect-frames (make-sensor-config :rate-hz rate)
                                  (constant-input 0 0 1) :seconds 2d0)))
      ;; the first frame is due one period after the start: 2 s × rate
      (is (= (length frames) (* 2 rate)) "~D Hz gave ~D frames in 2 s"
          rate (length frames))
      (let ((gaps (loop for (a b) on frames while b collect (- (car b) (car a)))))
        (is (every (lambda (g) (approx= g (/ 1d0 rate) 1d-9)) gaps))))))

(test sensor.ideal-is-exact
  (let ((frames (collect-frames (sensor-preset :ideal) (constant-input 1 -2 3 0.1d0 -0.2d0 0.3d0))))
    (is (every (lambda (f) (equalp (cdr f) (make-wrench-vector 1 -2 3 0.1d0 -0.2d0 0.3d0)))
               frames))))

(test sensor.lowpass-step-response
  ;; first-order 5 Hz: time constant 1/(2π·5) ≈ 31.8 ms → 63.2 % after τ
  (let* ((tau (/ 1d0 (* 2 pi 5)))
         (frames (collect-frames (make-sensor-config :rate-hz 1000 :lowpass-hz 5)
                                 (lambda (time) (make-wrench-vector 0 0 (if (>= time 0.1d0) 10 0)))
                                 :seconds 0.5d0))
         (at (lambda (time) (aref (cdr (find-if (lambda (f) (>= (car f) (- time 1d-9))) frames)) 2))))
    (is (approx= 0d0 (funcall at 0.099d0) 1d-12))
    (is (approx= 6.32d0 (funcall at (+ 0.1d0 tau)) 0.15d0))
    (is (approx= 10d0 (funcall at 0.45d0) 0.05d0))))

(test sensor.latency-delays-a-step
  (let* ((frames (collect-frames (make-sensor-config :rate-hz 1000 :latency 0.01)
                                 (lambda (time) (make-wrench-vector 0 0 (if (>= time 0.2d0) 1 0)))))
         (first-seen (car (find-if (lambda (f) (> (aref (cdr f) 2) 0.5d0)) frames))))
    (is (approx= 0.21d0 first-seen 1.5d-3) "step at 0.2 s first seen at ~F" first-seen)))

(test sensor.noise-has-configured-sd
  (let* ((frames (collect-frames (make-sensor-config :rate-hz 1000 :force-noise 0.05
                                                     :torque-noise 0.002)
                                 (constant-input 0 0 5) :seconds 4d0))
         (fz (mapcar (lambda (f) (aref (cdr f) 2)) frames))
         (tx (mapcar (lambda (f) (aref (cdr f) 3)) frames)))
    (is (approx= 5d0 (mean fz) 0.01d0))
    (is (approx= 0.05d0 (sd fz) 0.005d0))
    (is (approx= 0.002d0 (sd tx) 0.0002d0))))

(test sensor.bias-drifts-as-random-walk
  ;; a random walk of intensity D has sd D·√t after t seconds: over many
  ;; seeds the spread of the final bias matches
  (let ((finals (loop for seed from 1 to 60
                      collect (let ((frames (collect-frames
                                             (make-sensor-config :rate-hz 125 :force-drift 0.1)
                                             (constant-input 0 0 0) :seconds 4d0 :seed seed)))
                                (aref (cdr (car (last frames))) 0)))))
    (is (approx= 0.2d0 (sd finals) 0.06d0) "sd after 4 s was ~F" (sd finals))
    (is (approx= 0d0 (mean finals) 0.08d0))))

(test sensor.stutter-drops-frames
  (multiple-value-bind (frames model)
      (collect-frames (make-sensor-config :rate-hz 125 :stutter-probability 0.05
                                          :stutter-frames 4)
                      (constant-input 0 0 1) :seconds 8d0)
    (let ((gaps (loop for (a b) on frames while b collect (- (car b) (car a)))))
      (is (plusp (sensor-model-dropped model)))
      (is (= 1000 (+ (length frames) (sensor-model-dropped model))) "every due frame counted")
      (is (some (lambda (g) (> g (* 2.5 (/ 1d0 125)))) gaps) "bursts of several frames")
      ;; ~ p·L/(1+p·(L−1)) of frames lost: 0.05·4/1.15 ≈ 17 %
      (is (< 0.08 (/ (sensor-model-dropped model) 1000) 0.3)))))

(test sensor.dies-at-death-time
  (multiple-value-bind (frames model)
      (collect-frames (make-sensor-config :rate-hz 125 :death-time 0.5)
                      (constant-input 0 0 1))
    (is (every (lambda (f) (< (car f) 0.5d0)) frames))
    (is (approx= 0.496d0 (car (car (last frames))) 1d-6))
    (is (sensor-dead-p model 0.6d0))
    (is (not (sensor-dead-p model 0.4d0)))))

(test sensor.kill-silences
  (let* ((frames '())
         (model (make-sensor-model (make-sensor-config :rate-hz 100)
                                   :sink (lambda (s v) (push (cons s v) frames)))))
    (loop for i from 1 to 100 do (sensor-feed model (* i 1d-3) (make-wrench-vector)))
    (sensor-kill model)
    (let ((n (length frames)))
      (loop for i from 101 to 300 do (sensor-feed model (* i 1d-3) (make-wrench-vector)))
      (is (= n (length frames)))
      (is (= 10 n) "frames at 10 ms … 100 ms"))))

(test sensor.nan-frames-when-scheduled
  (multiple-value-bind (frames model)
      (collect-frames (make-sensor-config :rate-hz 100 :nan-times '(0.3d0 0.55d0))
                      (constant-input 0 0 1))
    (let ((bad (remove-if #'wrench-vector-finite-p frames :key #'cdr)))
      (is (= 2 (length bad)))
      (is (= 2 (sensor-model-nan-frames model)))
      (is (approx= 0.3d0 (car (first bad)) 1d-6))
      (is (approx= 0.55d0 (car (second bad)) 1d-6)))))

(test sensor.same-seed-same-trace
  (let* ((config (sensor-preset :realistic :nan-probability 0.01))
         (input (lambda (time) (make-wrench-vector (sin time) 0 (* 3 time) 0 0.01 0))))
    (flet ((trace-of (seed)
             ;; bit patterns, so NaN frames compare too
             (loop for (stamp . v) in (collect-frames config input :seconds 2d0 :seed seed)
                   collect (cons stamp (map 'list (lambda (x)
                                                    (list (sb-kernel:double-float-high-bits x) (sb-kernel:double-float-low-bits x)))
                                            v)))))
      (is (equal (trace-of 9) (trace-of 9)))
      (is (not (equal (trace-of 9) (trace-of 10)))))))

(test sensor.bad-config
  (signals assembly.core:invalid-argument (make-sensor-config :rate-hz 0))
  (signals assembly.core:invalid-argument (make-sensor-config :force-noise -1))
  (signals assembly.core:invalid-argument (make-sensor-config :stutter-probability 2))
  (signals assembly.core:non-finite-value
    (make-sensor-config :latency sb-ext:double-float-positive-infinity))
  (signals assembly.core:invalid-argument (sensor-preset :nonsense)))

(test presets.numbers
  (let ((r (sensor-preset :realistic)) (i (sensor-preset :ideal)))
    (is (= 125 (sensor-config-rate-hz r)))
    (is (= 5 (sensor-config-lowpass-hz r)))
    (is (approx= 0.05d0 (sensor-config-force-noise r)))
    (is (approx= 0.002d0 (sensor-config-torque-noise r)))
    (is (approx= 0.01d0 (sensor-config-latency r)))
    (is (= 500 (sensor-config-rate-hz i)))
    (is (zerop (sensor-config-force-noise i)))
    (is (= 1 (sensor-config-rate-hz (sensor-preset :ideal :rate-hz 1))) "overrides win")))

;;; The simulation (true world, gripper, wrench from the joint feedback)

(defun down () (assembly.transforms:axis-angle->quaternion
                (assembly.transforms:make-3d-vector 1 0 0) pi))
(defun tool-at (x y z) (assembly.transforms:make-pose (assembly.transforms:make-3d-vector x y z)
                                                     (down)))
(defun box-spec (name x y z &optional (size 0.06d0))
  (list :name name :type :box :shape (list :box size size size)
        :pose (assembly.transforms:make-pose (assembly.transforms:make-3d-vector x y z)
                                             (assembly.transforms:make-identity-rotation))))

(defun press-trace (&key (sensor :ideal) (pen 0.002d0) (seed 1) sensor-options
                      wrist-options (hold 0.3d0))
  "Press the bare hand's fingertips (tool 0.3 m up, pointing down) onto a
static box; return (values frames sim-time-at-end steady-fz)."
  (with-sim (s :sensor sensor :seed seed :sensor-options sensor-options
               :wrist-options wrist-options
               :scene (list (box-spec :target 0.5d0 0d0 -0.04d0 0.2d0))
               :gripper-pose (tool-at 0.5d0 0d0 0.2d0))
    (let ((get (sim-record-trace s)))
      ;; the fingertips end at the tool origin and the table top is at 0.06 m
      (sim-move-gripper s (list (tool-at 0.5d0 0d0 (- 0.06d0 pen))) :motion :pushing
                                                                      :watch-sensor t)
      (sim-idle s hold)
      (let* ((frames (funcall get))
             (tail (last frames 20)))
        (values frames (sim-time s)
                (/ (reduce #'+ (mapcar (lambda (f) (aref (cdr f) 2)) tail)) (length tail)))))))

(test sim.contact-force-is-stiffness-times-penetration
  ;; the force grows by k × the extra commanded penetration (within 10 %)
  (dolist (k '(2000 20000))
    (let ((f1 (nth-value 2 (press-trace :pen 0.002d0 :wrist-options (list :linear-stiffness k))))
          (f2 (nth-value 2 (press-trace :pen 0.004d0 :wrist-options (list :linear-stiffness k)))))
      (is (plusp f1) "pressing down reads +Fz in the sensor frame")
      (is (approx= (* k 0.002d0) (- f2 f1) (* 0.1d0 k 0.002d0))
          "k=~D: ΔF = ~,3F N for 2 mm more, expected ~,3F" k (- f2 f1) (* k 0.002d0)))))

(test sim.free-hand-reads-zero-after-taring
  (with-sim (s :sensor :ideal :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
    (let ((get (sim-record-trace s)))
      (sim-idle s 0.2d0)
      (let ((last (cdr (car (last (funcall get))))))
        (is (every (lambda (x) (< (abs x) 1d-3)) last) "tared free hand reads ~S" last)))))

(test sim.same-seed-same-wrench-trace
  (flet ((trace-for (seed) (press-trace :sensor :realistic :seed seed :pen 0.003d0 :hold 0.1d0)))
    (let ((a (trace-for 4)) (b (trace-for 4)) (c (trace-for 5)))
      (is (> (length a) 50))
      (is (equalp a b) "same seed, same trace")
      (is (not (equalp a c)) "another seed, another trace"))))

(test sim.realistic-rate-and-latency
  (let ((frames (press-trace :sensor :realistic :pen 0.003d0 :hold 0.2d0)))
    (let ((gaps (loop for (a b) on frames while b collect (- (car b) (car a)))))
      (is (every (lambda (g) (approx= g 0.008d0 1d-9)) gaps) "125 Hz frames"))))

(test sim.sensor-death-stops-push-within-two-periods
  (with-sim (s :sensor :realistic :sensor-options '(:death-time 1.0)
               :scene (list (box-spec :target 0.5d0 0d0 -0.04d0 0.2d0))
               :gripper-pose (tool-at 0.5d0 0d0 0.2d0))
    (let* ((period (sensor-period (sim-sensor-config s)))
           (failure (handler-case
                        (progn (sim-move-gripper s (list (tool-at 0.5d0 0d0 0.05d0))
                                                 :motion :pushing :watch-sensor t)
                               nil)
                      (wrench-sensor-silent (e) e))))
      (is (typep failure 'wrench-sensor-silent))
      (when failure
        (is (<= 1.0d0 (wrench-sensor-silent-at failure) (+ 1.0d0 (* 2 period)))
            "stopped at ~,4F s" (wrench-sensor-silent-at failure))
        (is (typep failure 'assembly.core:plan-failure)))
      ;; the gripper stopped where it was: it stays put, far above the goal
      (let ((stopped (measured-tool-pose s)))
        (sim-idle s 0.1d0)
        (is (assembly.transforms:pose= stopped (measured-tool-pose s) 1d-9))
        (is (> (assembly.transforms:z (assembly.transforms:origin stopped)) 0.1d0))))))

(test sim.nan-frame-is-rejected-with-typed-condition
  (with-sim (s :sensor :ideal :sensor-options '(:nan-times (0.45d0)) :settle 0.4d0
               :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
    (let ((get (sim-record-trace s))
          (rejected '()))
      (handler-bind ((invalid-wrench-frame (lambda (c) (push (invalid-wrench-frame-stamp c) rejected))))
        (sim-idle s 0.1d0))
      (is (= 1 (length rejected)))
      (is (approx= 0.45d0 (first rejected) 1d-6))
      (is (every (lambda (f) (wrench-vector-finite-p (cdr f))) (funcall get)))
      (is (not (find-if (lambda (f) (approx= (car f) (first rejected) 1d-9)) (funcall get)))
          "the NaN frame never reaches the consumer"))))

(test sim.bad-goals-fail-typed-and-nothing-moves
  (with-sim (s :sensor :ideal :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
    (let ((before (measured-tool-pose s)) (t0 (sim-time s)))
      (signals unreachable-gripper-goal (sim-move-gripper s (list (tool-at 5d0 0d0 0.3d0))))
      (signals unreachable-gripper-goal
        (sim-move-gripper s (list (tool-at 0.5d0 0d0 0.2d0) (tool-at 0.5d0 3d0 0.3d0))))
      (signals unreachable-gripper-goal (sim-move-gripper s (list '(0.5 0 0.3))))
      (signals unreachable-gripper-goal (sim-move-gripper s :not-a-list))
      (signals assembly.core:non-finite-value
        (sim-move-gripper s (list (tool-at 0.5d0 sb-ext:double-float-positive-infinity 0.3d0))))
      (is (assembly.transforms:pose= before (measured-tool-pose s) 1d-12))
      (is (= t0 (sim-time s)) "no simulated time passed"))))

(test sim.grasp-and-release-move-the-true-object
  (with-sim (s :sensor :ideal :scene (list (box-spec :part 0.5d0 0d0 0.03d0 0.04d0))
               :gripper-pose (tool-at 0.5d0 0d0 0.03d0))
    (sim-grasp s :part)
    (is (eq :part (truth-object-name (sim-held s))))
    (sim-move-gripper s (list (tool-at 0.6d0 0.1d0 0.2d0)))
    (is (eq :part (sim-release s)))
    (let ((o (assembly.transforms:origin (true-object-pose s :part))))
      (is (approx= 0.6d0 (assembly.transforms:x o) 0.005d0))
      (is (approx= 0.1d0 (assembly.transforms:y o) 0.005d0))
      (is (approx= 0.2d0 (assembly.transforms:z o) 0.005d0)))
    (sim-move-gripper s (list (tool-at 0.6d0 0.1d0 0.3d0)))
    (signals grasp-failed (sim-grasp s :part) "the part is now far from the fingers")))

(test sim.belief-errors-are-seeded
  (let* ((specs (list (box-spec :a 0.5d0 0d0 0.03d0)))
         (e1 (make-scene-errors specs :seed 3 :localisation-error :random :object-offsets :random))
         (e2 (make-scene-errors specs :seed 3 :localisation-error :random :object-offsets :random))
         (e0 (make-scene-errors specs :localisation-error '(0.01 0 0))))
    (is (equal (scene-errors-localisation e1) (scene-errors-localisation e2)))
    (is (not (equal '(0d0 0d0 0d0) (scene-errors-localisation e1))))
    (let ((p (believed-pose e0 :a (getf (first specs) :pose))))
      (is (approx= 0.51d0 (assembly.transforms:x (assembly.transforms:origin p)) 1d-9)))))

;;; The platform robot (SIM-ROBOT): the motion vocabulary through PERFORM,
;;; the wrench fluent, the belief kept in step, preemption.

(defun pose-at (x y z) (tool-at x y z))
(defun origin-of (pose) (assembly.transforms:origin pose))
(defun zc (pose) (assembly.transforms:z (origin-of pose)))
(defun motion (type &rest props)
  (assembly.designators:make-designator :motion (cons (list :type type)
                                                      (loop for (k v) on props by #'cddr
                                                            collect (list k v)))))
(defun perform-motion (type &rest props)
  (assembly.designators:perform (apply #'motion type props)))

(defun robot-scene ()
  (list (box-spec :table 0.5d0 0d0 -0.04d0 0.2d0)            ; top at z = 0.06
        (box-spec :part 0.45d0 0.05d0 0.08d0 0.04d0)          ; rests on the table
        (box-spec :socket 0.55d0 -0.05d0 0.08d0 0.04d0)))

(test robot.motion-vocabulary-and-belief
  (with-sim-robot (r :scene (robot-scene) :errors '(:localisation-error (0.01 0 0))
                     :gripper-pose (pose-at 0.45d0 0.05d0 0.25d0))
    (let ((belief assembly.belief:*belief*))
      (is (eq r assembly.platform:*robot*))
      (is (eq belief (sim-robot-belief r)))
      ;; the belief was built from the scene with the localisation error
      (is (approx= 0.46d0 (assembly.transforms:x (origin-of (assembly.belief:object-pose :part)))
                   1d-9))
      ;; reaching lands where commanded (measured = encoders)
      (let ((p (perform-motion :reaching :poses (list (pose-at 0.45d0 0.05d0 0.08d0)))))
        (is (assembly.transforms:pose= p (pose-at 0.45d0 0.05d0 0.08d0) 1d-6))
        (is (assembly.transforms:pose= p (assembly.platform:measured-gripper-pose r) 1d-12))
        (is (assembly.transforms:pose= (assembly.platform:commanded-gripper-pose r)
                                       (pose-at 0.45d0 0.05d0 0.08d0) 1d-12)))
      (is (zerop (perform-motion :closing-gripper)))
      ;; grasping attaches in truth and in the belief
      (is (eq :part (perform-motion :grasping :object :part)))
      (is (eq :part (assembly.platform:held-object r)))
      (is (eq :gripper (assembly.belief:object-holder :part)))
      (is (eq :rigid (assembly.belief:object-attachment-kind :part)))
      (let ((believed (origin-of (assembly.belief:object-pose :part))))
        (perform-motion :retracting :poses (list (pose-at 0.45d0 0.05d0 0.2d0)
                                                 (pose-at 0.55d0 -0.05d0 0.2d0)))
        ;; both the truth and the belief carried the part along
        (let ((moved (origin-of (assembly.belief:object-pose :part)))
              (truth (origin-of (true-object-pose (sim-robot-sim r) :part))))
          (is (approx= (+ (assembly.transforms:x believed) 0.1d0) (assembly.transforms:x moved) 1d-6))
          (is (approx= 0.2d0 (assembly.transforms:z truth) 0.003d0))
          (is (approx= 0.55d0 (assembly.transforms:x truth) 0.003d0))))
      ;; releasing onto a target: detached from the gripper, loose on the target
      (is (eq :part (perform-motion :releasing :object :part :target :socket)))
      (is (null (assembly.platform:held-object r)))
      (is (eq :socket (assembly.belief:object-holder :part)))
      (is (eq :loose (assembly.belief:object-attachment-kind :part)))
      ;; detecting: the true pose with perception noise, written into the belief
      (let ((seen (perform-motion :detecting :object :socket))
            (truth (true-object-pose (sim-robot-sim r) :socket)))
        (is (< (assembly.transforms:v-dist (origin-of seen) (origin-of truth)) 0.006d0))
        (is (assembly.transforms:pose= seen (assembly.belief:object-pose :socket) 1d-12)))
      ;; going: the base moves and the arm with it
      (let ((before (assembly.platform:measured-gripper-pose r))
            (base (assembly.transforms:make-pose (assembly.transforms:make-3d-vector 0.02d0 0 0)
                                                 (assembly.transforms:make-identity-rotation))))
        (perform-motion :going :pose base)
        (is (approx= (+ 0.02d0 (assembly.transforms:x (origin-of before)))
                     (assembly.transforms:x (origin-of (assembly.platform:measured-gripper-pose r)))
                     1d-6)))
      (is (approx= 0.08d0 (perform-motion :opening-gripper)))
      (signals assembly.designators:motion-failure
        (assembly.designators:pm-execute r (motion :dancing)))
      (signals assembly.designators:unreachable-goal
        (perform-motion :reaching :poses (list (pose-at 3d0 0d0 0.2d0)))))))

;;; Physics sanity with a held part (thesis §3.2.1, Fig. 3.3): a 4 cm cube
;;; held in the gripper is pressed onto an equal static cube with an offset.

(defun press-held (sensor dx dy &key (pen 0.003d0))
  "Hold a 4 cm cube, tare at the push pose 5 mm above contact, press it
PEN metres (from the first touch) onto an equal cube under it offset by
(DX DY); return the mean of the last 20 frames (a 6-vector) and the
wrist's linear stiffness."
  (with-sim (s :sensor sensor :seed 1
               :scene (list (box-spec :target 0.5d0 0d0 0.02d0 0.04d0)     ; top at 0.04
                            (box-spec :part 0.7d0 0d0 0.02d0 0.04d0))
               :gripper-pose (tool-at 0.7d0 0d0 0.02d0))
    (sim-grasp s :part)
    ;; the part's centre sits at the measured tool origin: it touches the
    ;; target when the tool is 0.02 m above the target's top
    (sim-move-gripper s (list (tool-at 0.7d0 0d0 0.2d0)
                              (tool-at (+ 0.5d0 dx) dy (+ 0.06d0 0.005d0))))
    (sim-zero-sensor s :frames 10 :settle 0.3d0)
    (let ((get (sim-record-trace s)))
      (sim-move-gripper s (list (tool-at (+ 0.5d0 dx) dy (- 0.06d0 pen))) :motion :pushing
                                                                         :watch-sensor t)
      (sim-idle s 0.5d0)
      (let ((tail (last (funcall get) 20))
            (mean (make-wrench-vector)))
        (dolist (f tail) (dotimes (i 6) (incf (aref mean i) (/ (aref (cdr f) i) (length tail)))))
        (values mean (wrist-config-linear-stiffness (sim-wrist-config s)))))))

(test sim.fig-3.3-dominant-torque-signs
  ;; +X offset → strongest torque +Ty; −X → −Ty; +Y → −Tx; −Y → +Tx
  (dolist (sensor '(:ideal :realistic))
    (loop for (dx dy axis sign) in '((0.01 0 4 1) (-0.01 0 4 -1) (0 0.01 3 -1) (0 -0.01 3 1))
          do (let* ((w (press-held sensor dx dy))
                    (tx (aref w 3)) (ty (aref w 4))
                    (dominant (if (> (abs ty) (abs tx)) 4 3))
                    (value (aref w axis))
                    (other (aref w (if (= axis 3) 4 3))))
               (is (= axis dominant) "~A offset (~A ~A): Tx ~,4F Ty ~,4F, expected T~:[x~;y~] dominant"
                   sensor dx dy tx ty (= axis 4))
               (is (= sign (round (signum value))) "~A offset (~A ~A): T~:[x~;y~] = ~,4F has the wrong sign"
                   sensor dx dy (= axis 4) value)
               (is (> (abs value) (* 3 (abs other))) "~A offset (~A ~A): ~,4F vs ~,4F not clearly dominant"
                   sensor dx dy value other)))))

(test sim.held-contact-force-is-stiffness-times-penetration
  ;; tared at the push pose, the steady reading is the contact force, and
  ;; it is the wrist stiffness times the penetration commanded past the
  ;; first touch (within 10 %; the soft contacts are in series with it)
  (dolist (sensor '(:ideal :realistic))
    (dolist (pen '(0.002d0 0.004d0))
      (multiple-value-bind (w k) (press-held sensor 0d0 0d0 :pen pen)
        (is (approx= (* k pen) (aref w 2) (* 0.1d0 k pen))
            "~A: Fz ~,3F N for ~,1F mm at ~,0F N/m, expected ~,3F" sensor (aref w 2)
            (* 1000 pen) k (* k pen))))))

(test sim.weight-offset-is-the-hand-on-the-table
  ;; tared in free air, pressing the bare fingertips PEN past the table top
  ;; reads k·PEN + m·g: the free hand hangs m·g/k low, so it touches that
  ;; much earlier, and the table then also carries the hand's weight.
  (with-sim (s :sensor :ideal :contact-stiffness nil
               :scene (list (box-spec :table 0.5d0 0d0 -0.04d0 0.2d0))
               :gripper-pose (tool-at 0.5d0 0d0 0.2d0))
    (let ((k (wrist-config-linear-stiffness (sim-wrist-config s)))
          (weight (* 9.81d0 (sim-hand-mass s))))
      (sim-move-gripper s (list (tool-at 0.5d0 0d0 0.058d0)))
      (sim-idle s 0.3d0)
      (let ((fz (- (aref (assembly.sim::sim-last-raw s) 2) (aref (assembly.sim::sim-zero s) 2))))
        (is (approx= (+ (* k 0.002d0) weight) fz (* 0.01d0 fz))
            "Fz ~,3F, k·pen ~,3F, m·g ~,3F" fz (* k 0.002d0) weight)))))

;;; Preemption: a push inside PURSUE against a contact fluent stops on contact.

(defun pursue-push (sensor &key guard)
  "On a fresh robot, PURSUE a contact watcher (aggregate force > 3 N on
*WRENCH-STATE-FLUENT*) against a push 16 cm into a table (top at z 0.06);
with GUARD the push also carries the watcher's fluent as its guard.
Returns the pursue's value (the watcher's reading of the measured and sensor
poses on contact, when it won), the measured stop pose, that pose after 0.2 s
of idling, the force then, the simulated seconds the push took and the
measured tool height at which the (sagging) hand first touches."
  (with-sim-robot (r :sensor sensor :belief nil
                     :scene (list (box-spec :table 0.5d0 0d0 -0.04d0 0.2d0))
                     :gripper-pose (tool-at 0.5d0 0d0 0.1d0))
    (assembly.platform:zero-wrench-sensor r)
    (let* ((sim (sim-robot-sim r))
           (touch (+ 0.06d0 (- (zc (measured-tool-pose sim)) (zc (actual-hand-tool-pose sim)))))
           (fluent assembly.platform:*wrench-state-fluent*)
           (contact (assembly.fluents:fl>
                     (assembly.fluents:fl-funcall #'assembly.platform:aggregate-force fluent)
                     3d0))
           (t0 (assembly.platform:robot-time r))
           ;; 16 cm into the table: only the contact can end it early
           (goal (list (tool-at 0.5d0 0d0 -0.1d0)))
           (result (assembly.language:pursue
                     ;; the watcher reads the pose while the push still runs:
                     ;; pose readers never wait for the stepping thread
                     (progn (assembly.fluents:wait-for contact)
                            (list (assembly.platform:measured-gripper-pose r)
                                  (assembly.platform:sensor-frame-pose r)))
                     (if guard
                         (perform-motion :pushing :poses goal :guard contact)
                         (perform-motion :pushing :poses goal))))
           (stopped (assembly.platform:measured-gripper-pose r))
           (took (- (assembly.platform:robot-time r) t0)))
      (assembly.platform:robot-sleep r 0.2d0)
      (values result stopped (assembly.platform:measured-gripper-pose r)
              (assembly.platform:aggregate-force (assembly.fluents:value fluent)) took touch))))

(test robot.pursue-stops-push-on-contact
  ;; unguarded: the watcher thread preempts the motion thread; how far the
  ;; push overshoots depends on how soon the watcher is scheduled (wall
  ;; time), while the simulation runs ~100x faster than real time: a few
  ;; mm on an idle machine, centimetres on a loaded one (hence the guard)
  (dolist (sensor '(:ideal :realistic))
    (with-timeout-and-leak-check (60)
      (multiple-value-bind (result stopped later force took touch) (pursue-push sensor)
        (declare (ignore force))
        (is (and (consp result) (typep (first result) 'assembly.transforms:pose))
            "~A: the contact branch won (got ~S)" sensor result)
        (when (consp result)
          (is (< -0.09d0 (zc (first result)) touch) "~A: the watcher read z = ~,4F on contact"
              sensor (zc (first result)))
          ;; (the push moves on between the two reads)
          (is (approx= (zc (first result)) (- (zc (second result)) 0.1d0) 0.002d0)
              "the sensor frame is 0.1 m behind (above) the tool frame: ~,4F vs ~,4F"
              (zc (first result)) (zc (second result))))
        (is (< -0.09d0 (zc stopped) touch)
            "~A: stopped at z = ~,4F, past the first touch (~,4F) but before the goal (-0.1)"
            sensor (zc stopped) touch)
        (is (< 0.5d0 took 3.2d0) "~A: the push took ~,3F s of simulated time" sensor took)
        (is (assembly.transforms:pose= stopped later 1d-12)
            "~A: the gripper stays where it stopped" sensor)))))

(test robot.guarded-push-stops-in-simulated-time
  ;; with the guard the push stops in the physics step of the first frame
  ;; over the threshold: the same place every run, whatever the scheduling
  (dolist (sensor '(:ideal :realistic))
    (with-timeout-and-leak-check (60)
      (multiple-value-bind (result stopped later force took touch) (pursue-push sensor :guard t)
        (declare (ignore took))
        (multiple-value-bind (result2 stopped2) (pursue-push sensor :guard t)
          (is (consp result))
          (is (consp result2))
          (is (assembly.transforms:pose= stopped stopped2 1d-12)
              "~A: stops at ~,5F and ~,5F" sensor (zc stopped) (zc stopped2)))
        ;; 3 N on the wrist spring is 0.15 mm (ideal) / 2 mm (realistic) past the touch
        (is (< (- touch 0.004d0) (zc stopped) touch) "~A: stopped at z = ~,5F, touch at ~,5F"
            sensor (zc stopped) touch)
        (is (assembly.transforms:pose= stopped later 1d-12))
        (is (< force 15d0) "~A: steady force after the stop ~,2F N" sensor force)))))

(test robot.wrench-fluent-gets-every-frame
  (let ((fluent (assembly.fluents:make-fluent :name :test-wrench)))
    (with-sim-robot (r :sensor :realistic :belief nil :wrench-fluent fluent
                       :sensor-options '(:nan-times (0.9d0))
                       :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
      (is (eq fluent (assembly.platform:robot-wrench-fluent r)))
      (let ((pulses (assembly.fluents:fluent-pulse-count fluent))
            (t0 (assembly.platform:robot-time r))
            (rejected 0))
        (handler-bind ((invalid-wrench-frame (lambda (c) (declare (ignore c)) (incf rejected))))
          (assembly.platform:robot-sleep r 1d0))
        (is (approx= (+ t0 1d0) (assembly.platform:robot-time r) 1d-9) "simulated time advanced")
        (is (= 1 rejected) "the NaN frame was rejected with a typed condition")
        ;; 125 frames in a second, one of them NaN and not published
        (is (= 124 (- (assembly.fluents:fluent-pulse-count fluent) pulses)))
        (let ((w (assembly.fluents:value fluent)))
          (is (typep w 'assembly.platform:wrench))
          (is (approx= (assembly.platform:robot-time r) (assembly.platform:wrench-stamp w) 0.0081d0))
          (is (< (assembly.platform:force-magnitude w) 0.5d0) "tared free hand"))))))

;;; Grasp slip (the :realistic preset)

(defun press-held-far (sensor pen)
  "Press a held 4 cm cube PEN past the first touch onto a table; return the
steady Fz, the slip reported and the part's true z in the tool frame before
and after."
  (with-sim (s :sensor sensor :seed 2
               :scene (list (box-spec :table 0.5d0 0d0 -0.06d0 0.2d0) ; top at 0.04
                            (box-spec :part 0.7d0 0d0 0.02d0 0.04d0))
               :gripper-pose (tool-at 0.7d0 0d0 0.02d0))
    (flet ((part-in-tool ()
             (assembly.transforms:z
              (assembly.transforms:transform-point
               (assembly.transforms:transform-inv (actual-hand-tool-pose s))
               (origin-of (true-object-pose s :part))))))
      (sim-grasp s :part)
      (sim-move-gripper s (list (tool-at 0.7d0 0d0 0.2d0) (tool-at 0.5d0 0d0 0.065d0)))
      (sim-zero-sensor s :frames 10 :settle 0.3d0)
      (let ((before (part-in-tool))
            (get (sim-record-trace s)))
        (sim-move-gripper s (list (tool-at 0.5d0 0d0 (- 0.06d0 pen))) :motion :pushing)
        (sim-idle s 0.5d0)
        (let ((tail (last (funcall get) 20)))
          (values (/ (reduce #'+ (mapcar (lambda (f) (aref (cdr f) 2)) tail)) (length tail))
                  (sim-grasp-slipped s) before (part-in-tool)))))))

(test sim.realistic-grasp-slips-beyond-breakaway
  (multiple-value-bind (fz slipped before after) (press-held-far :realistic 0.02d0)
    ;; 1500 N/m × 2 cm would be 30 N: the part slides about 1 cm into the
    ;; hand instead, until the load is down to the breakaway force
    (is (approx= 15d0 fz 2d0) "steady Fz ~,2F N, the breakaway force is 15 N" fz)
    (is (> slipped 0.007d0) "slipped ~,4F m" slipped)
    (is (approx= 0.01d0 (- before after) 0.003d0) "the part moved ~,4F m into the hand"
        (- before after)))
  (multiple-value-bind (fz slipped before after) (press-held-far :realistic 0.005d0)
    ;; below the breakaway force it holds
    (is (< fz 12d0))
    (is (< slipped 1d-3) "slipped ~,5F under ~,2F N" slipped fz)
    (is (approx= before after 1d-3)))
  (multiple-value-bind (fz slipped before after) (press-held-far :ideal 0.005d0)
    (is (> fz 60d0) "the ideal grasp is rigid: ~,2F N" fz)
    (is (zerop slipped))
    (is (approx= before after 1d-3))))

(test robot.sensor-death-fails-the-push-typed
  (with-sim-robot (r :sensor :realistic :belief nil :sensor-options '(:death-time 1.0)
                     :scene (list (box-spec :table 0.5d0 0d0 -0.04d0 0.2d0))
                     :gripper-pose (tool-at 0.5d0 0d0 0.2d0))
    (let ((failure (handler-case (progn (perform-motion :pushing
                                                        :poses (list (tool-at 0.5d0 0d0 0.05d0)))
                                        nil)
                     (assembly.core:plan-failure (e) e))))
      (is (typep failure 'wrench-sensor-silent))
      (is (typep failure 'assembly.designators:motion-failure))
      (is (typep failure 'assembly.fluents:fluent-inactive))
      (when failure
        (is (<= 1d0 (wrench-sensor-silent-at failure) 1.016d0))
        (is (> (zc (assembly.platform:measured-gripper-pose r)) 0.1d0) "it stopped high up")))))

(test robot.going-to-a-non-pose-changes-nothing
  (with-sim-robot (r :belief nil :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
    (let ((before (assembly.platform:measured-gripper-pose r))
          (base (assembly.sim::sim-base-pose (sim-robot-sim r))))
      ;; the arm moves along with the base, so only a non-pose is refused
      (signals assembly.designators:unreachable-goal (perform-motion :going :pose '(1 2 3)))
      (is (assembly.transforms:pose= before (assembly.platform:measured-gripper-pose r) 1d-12))
      (is (eq base (assembly.sim::sim-base-pose (sim-robot-sim r)))))))

(test robot.sleep-in-pursue-ends-a-motion-in-simulated-time
  ;; ROBOT-SLEEP while another thread moves the arm waits for that thread's
  ;; simulated time, so it works as a timeout branch (ending it takes the
  ;; evaporation's wall-time latency, so the motion runs on a little)
  (with-timeout-and-leak-check (60)
    (with-sim-robot (r :belief nil :gripper-pose (tool-at 0.4d0 0d0 0.3d0))
      (let* ((t0 (assembly.platform:robot-time r))
             (result (assembly.language:pursue
                       (progn (assembly.platform:robot-sleep r 0.5d0) :slept)
                       ;; 30 cm at 5 cm/s: over 6 s of simulated time
                       (perform-motion :reaching :poses (list (tool-at 0.7d0 0d0 0.3d0)))))
             (took (- (assembly.platform:robot-time r) t0)))
        (is (eq :slept result))
        (is (< 0.49d0 took 5d0) "the motion was stopped after ~,3F s" took)
        (is (< (assembly.transforms:x (origin-of (assembly.platform:measured-gripper-pose r)))
               0.65d0))))))

(test robot.zeroing-leaves-a-compensated-reading
  (with-sim-robot (r :sensor :realistic :belief nil :zero nil
                     :gripper-pose (tool-at 0.5d0 0d0 0.3d0))
    ;; untared, the fluent shows the hand's weight (about -7.8 N in z)
    (assembly.platform:robot-sleep r 0.1d0)
    (is (< (assembly.transforms:z (assembly.platform:wrench-force
                                   (assembly.fluents:value assembly.platform:*wrench-state-fluent*)))
           -7d0))
    (is (eq :software (assembly.platform:zero-wrench-sensor r)))
    (is (< (assembly.platform:force-magnitude
            (assembly.fluents:value assembly.platform:*wrench-state-fluent*))
           0.3d0)
        "the fluent already holds a tared frame")))

(test sim.grasp-reaches-by-the-bounding-box
  ;; a long bar grasped 8 cm from its centre: near its surface, far from its origin
  (with-sim (s :sensor :ideal
               :scene (list (list :name :bar :type :bar :shape '(:box 0.3 0.02 0.02)
                                  :pose (assembly.transforms:make-pose
                                         (assembly.transforms:make-3d-vector 0.5d0 0d0 0.01d0)
                                         (assembly.transforms:make-identity-rotation))))
               :gripper-pose (tool-at 0.58d0 0d0 0.015d0))
    (let ((relative (sim-grasp s :bar)))
      (is (approx= -0.08d0 (assembly.transforms:x (origin-of relative)) 0.002d0))
      (is (eq :bar (truth-object-name (sim-held s))))))
  (with-sim (s :sensor :ideal
               :scene (list (box-spec :cube 0.5d0 0d0 0.02d0 0.04d0))
               :gripper-pose (tool-at 0.5d0 0d0 0.1d0))
    (signals grasp-failed (sim-grasp s :cube) "6 cm above the cube")))

(defun relative-pose (s name)
  "The true pose of NAME in the (deflected) hand's tool frame."
  (assembly.transforms:transform-pose
   (assembly.transforms:transform-inv (actual-hand-tool-pose s)) (true-object-pose s name)))

(test sim.realistic-grasp-slips-along-the-pads-not-across
  ;; a held cube pushed sideways 2 cm into a wall (1500 N/m: 30 N > 15 N):
  ;; along map y (the tool's y, along the finger pads) it slides in the
  ;; hand; along map x (the closing axis) the fingers block it
  (loop for (axis wall-x wall-y) in '((:y 0.5d0 0.1d0) (:x 0.6d0 0d0))
        do (with-sim (s :sensor :realistic :seed 3
                        :scene (list (box-spec :part 0.5d0 -0.1d0 0.2d0 0.04d0)
                                     (box-spec :wall wall-x wall-y 0.2d0 0.1d0))
                        :gripper-pose (tool-at 0.5d0 -0.1d0 0.2d0))
             (sim-grasp s :part)
             ;; the part's face touches the wall when its centre is 7 cm off
             (let* ((start (if (eq axis :y) (tool-at 0.5d0 0.02d0 0.2d0) (tool-at 0.52d0 0d0 0.2d0)))
                    (press (if (eq axis :y) (tool-at 0.5d0 0.05d0 0.2d0) (tool-at 0.55d0 0d0 0.2d0)))
                    (before (relative-pose s :part)))
               (sim-move-gripper s (list (tool-at 0.5d0 0d0 0.2d0) start))
               (sim-idle s 0.3d0)
               (setf before (relative-pose s :part))
               (sim-move-gripper s (list press) :motion :pushing)
               (sim-idle s 0.5d0)
               (let ((moved (assembly.transforms:v-dist (origin-of before)
                                                        (origin-of (relative-pose s :part)))))
                 (if (eq axis :y)
                     (is (> moved 0.003d0) "pushed along the pads, the part slid ~,4F m" moved)
                     (is (< moved 0.002d0) "pushed along the closing axis, it slid ~,4F m" moved)))))))

(test sim.realistic-grasp-turns-about-the-closing-axis
  ;; a 20 cm bar along the pads, held at its middle; its +y end is pressed
  ;; onto a table 1 cm past the first touch: the end's load (lever 0.1 m)
  ;; exceeds the 0.3 N·m the grip holds and the bar turns, end up
  (with-sim (s :sensor :realistic :seed 4
               :scene (list (list :name :bar :type :bar :shape '(:box 0.02 0.2 0.02)
                                  :pose (assembly.transforms:make-pose
                                         (assembly.transforms:make-3d-vector 0.5d0 -0.3d0 0.3d0)
                                         (assembly.transforms:make-identity-rotation)))
                            (box-spec :table 0.5d0 0.2d0 0.05d0 0.1d0)) ; top at 0.1, y 0.15..0.25
               :gripper-pose (tool-at 0.5d0 -0.3d0 0.3d0))
    (sim-grasp s :bar)
    ;; bar end (y + 0.1) over the table; its underside touches at tool z 0.11
    (sim-move-gripper s (list (tool-at 0.5d0 0.1d0 0.3d0) (tool-at 0.5d0 0.1d0 0.12d0)))
    (sim-idle s 0.3d0)
    (let ((before (sim-grasp-slipped s)))
      (sim-move-gripper s (list (tool-at 0.5d0 0.1d0 0.1d0)) :motion :pushing)
      (sim-idle s 0.5d0)
      (let* ((pose (true-object-pose s :bar))
             (tip (assembly.transforms:transform-point pose (assembly.transforms:make-3d-vector 0 0.1 0)))
             (tail (assembly.transforms:transform-point pose (assembly.transforms:make-3d-vector 0 -0.1 0))))
        (is (> (- (sim-grasp-slipped s) before) 0.01d0) "slipped ~,4F" (- (sim-grasp-slipped s) before))
        (is (> (- (assembly.transforms:z tip) (assembly.transforms:z tail)) 0.004d0)
            "the pressed end went up: tip ~,4F tail ~,4F" (assembly.transforms:z tip)
            (assembly.transforms:z tail))))))

(test sim.torque-is-about-the-sensor-origin
  ;; a held cube pushed sideways (+y) against a wall: the wall's push acts
  ;; at the cube's face centre, 0.1 m below the sensor origin, so in the
  ;; (map-aligned) sensor frame Tx = 0.1 m × Fy and Ty, Tz stay near zero
  (with-sim (s :sensor :ideal :seed 5
               :scene (list (box-spec :part 0.5d0 -0.1d0 0.2d0 0.04d0)
                            (box-spec :wall 0.5d0 0.1d0 0.2d0 0.1d0))   ; face at y 0.05
               :gripper-pose (tool-at 0.5d0 -0.1d0 0.2d0))
    (sim-grasp s :part)
    (sim-move-gripper s (list (tool-at 0.5d0 0.025d0 0.2d0)))
    (sim-zero-sensor s :frames 10 :settle 0.3d0)
    (let ((get (sim-record-trace s)))
      ;; the cube touches at tool y 0.03; 2 mm further
      (sim-move-gripper s (list (tool-at 0.5d0 0.032d0 0.2d0)) :motion :pushing)
      (sim-idle s 0.3d0)
      (let ((w (cdr (car (last (funcall get))))))
        (is (< (aref w 1) -20d0) "the wall pushes back along -y: Fy ~,3F" (aref w 1))
        (is (approx= (* 0.1d0 (aref w 1)) (aref w 3) (abs (* 0.005d0 (aref w 1))))
            "Tx ~,4F, 0.1 m × Fy = ~,4F" (aref w 3) (* 0.1d0 (aref w 1)))
        (is (< (abs (aref w 4)) (* 0.05d0 (abs (aref w 3)))) "Ty ~,4F" (aref w 4))
        (is (< (abs (aref w 5)) (* 0.05d0 (abs (aref w 3)))) "Tz ~,4F" (aref w 5))))))

(test sim.mesh-and-hull-objects-are-solid-where-their-surface-is
  ;; a 1 m cube from an STL file (corner at its origin) and an equal hull:
  ;; the fingertips meet their top face within a millimetre of it
  (dolist (shape (list (list :mesh (namestring (asdf:system-relative-pathname
                                                "assembly/core" "tests/data/meshes/cube-ascii.stl")))
                       (list :hull '(0 0 0) '(1 0 0) '(0 1 0) '(1 1 0)
                             '(0 0 1) '(1 0 1) '(0 1 1) '(1 1 1))))
    (with-sim (s :sensor :ideal
                 :scene (list (list :name :block :type :block :shape shape
                                    :pose (assembly.transforms:make-pose
                                           (assembly.transforms:make-3d-vector 0d0 -0.5d0 -1d0)
                                           (assembly.transforms:make-identity-rotation))))
                 :gripper-pose (tool-at 0.5d0 0d0 0.05d0))
      (let ((get (sim-record-trace s)))
        ;; a guard function: stop on the first frame over 3 N
        (sim-move-gripper s (list (tool-at 0.5d0 0d0 -0.01d0)) :motion :pushing
                          :guard (lambda () (let ((f (cdr (car (last (funcall get))))))
                                              (and f (> (aref f 2) 3d0)))))
        (is (approx= 0d0 (zc (actual-hand-tool-pose s)) 0.001d0)
            "~S: the hand stopped at z = ~,5F" (first shape) (zc (actual-hand-tool-pose s)))))))
