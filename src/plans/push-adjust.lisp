;;;; Push-adjust: end-effector pose adjustment (thesis §3.2, listings 5, 8).
;;;;
;;;; The gripper holds a part above its target and pushes it down along a
;;;; trajectory.  A contact before the end means the gripper is off: the
;;;; contact wrench is classified, the trajectory shifted against the
;;;; offset, re-spaced randomly, and the push retried — up to 100 attempts.
;;;; Methods (the :METHOD argument):
;;;;   :thesis  listing-4 heuristic, dominance voting (> 50 % of ≥ 3, reset
;;;;            after 10), fixed STEP per trusted class, 1 N trigger;
;;;;   :voting  a classifier (heuristic or CoP) with sequential Bayesian
;;;;            voting, fixed STEP;
;;;;   :cop     centre-of-pressure estimate averaged over a window, step
;;;;            size from the estimate, bracketed per axis (COP-SEARCH),
;;;;            higher trigger force and re-taring just above the contact;
;;;;   :spiral  the industrial baseline: every contact moves to the next
;;;;            point of an Archimedean spiral round the start.

(in-package #:assembly.plans)

(defstruct (push-result (:constructor %make-push-result))
  "What one PUSH-ADJUST did: SUCCESS (reached the end or seated), PUSHES
(contacts), ATTEMPTS, CLASSES (classified results, first first), PATH (the
corrections (UX . UY) tried, first first), CORRECTION (final (UX . UY)),
SIM-TIME (robot seconds), TRACES (when recorded: per contact a list of
(time fx fy fz tx ty tz) samples)."
  success (pushes 0) (attempts 0) classes path correction (sim-time 0d0) traces)

(defparameter *push-methods* '(:thesis :voting :cop :spiral)
  "The methods PUSH-ADJUST knows.")

(defun %method-defaults (method)
  "Per-method defaults: trigger force (N), samples averaged after settling,
settle time (s), classifier."
  (ecase method
    (:thesis (list :trigger 1d0 :press 3d0 :samples 1 :settle 0.3d0 :classifier :heuristic))
    (:voting (list :trigger 1d0 :press 3d0 :samples 5 :settle 0.2d0 :classifier :cop))
    (:cop (list :trigger 2d0 :press nil :samples 10 :settle 0.3d0 :classifier :cop))
    (:spiral (list :trigger 2d0 :press nil :samples 1 :settle 0d0 :classifier nil))))

(defun %record-trace (fluent robot duration)
  "Samples (time fx fy fz tx ty tz) of FLUENT every *SENSOR-PERIOD* for
DURATION robot seconds (the robot holds still meanwhile)."
  (loop for elapsed from 0d0 below duration by *sensor-period*
        collect (let* ((w (value fluent)) (f (wrench-force w)) (tq (wrench-torque w)))
                  (list elapsed (x f) (y f) (z f) (x tq) (y tq) (z tq)))
        do (robot-sleep robot *sensor-period*)))

(defun contact-lever (&key (robot *robot*))
  "The height (m, negative: below) of the held part's lowest point relative
to the wrench sensor, from the belief's bounding box of the part placed at
the measured gripper pose — the lever arm that friction forces act on.  0
when nothing is held."
  (let ((held (held-object robot)))
    (if (null held)
        0d0
        (let* ((at-gripper (%held-pose-at held (gripper-pose robot)))
               (believed (belief:object-pose held)))
          (multiple-value-bind (lo hi) (belief:object-aabb held)
            (declare (ignore hi))
            (- (+ (z lo) (- (z (origin at-gripper)) (z (origin believed))))
               (z (origin (sensor-frame-pose robot)))))))))

(defun push-adjust (trajectory &key (method :thesis) (step 0.1d0) trigger (press :default) samples settle
                                    classifier (max-attempts 100) (contact-sign 1)
                                    (lever :auto) (search-radius 0.04d0) seat-tolerance
                                    (hop 0.012d0) (retare-height 0.01d0)
                                    (spiral-pitch 0.002d0) (random-state *random-state*)
                                    (reference '(0d0 . 0d0)) max-step
                                    (robot *robot*) record-traces (trace-duration 0.5d0))
  "Push the held part along TRAJECTORY (tool poses ending at the goal) and
correct the gripper from contact wrenches until the end is reached, with
METHOD (:THESIS :VOTING :COP :SPIRAL, see the file header).  STEP: the fixed
shift per trusted class (:THESIS, :VOTING).  TRIGGER (N, contact), PRESS
(N, the load under which the wrench is read; NIL: none), SAMPLES, SETTLE
(s) and CLASSIFIER (:HEURISTIC or :COP) default per method.  CONTACT-SIGN
-1 for a peg into a hole; REFERENCE (RX . RY): where (world x-y, relative
to the gripper) the contact should be when on target — torques are taken
about it (a part grasped away from its socket); MAX-STEP: the :COP
method's longest move per contact (NIL: none); LEVER: contact height below the sensor (m,
negative) for the CoP's friction correction, :AUTO for CONTACT-LEVER.  A contact within
SEAT-TOLERANCE (m, default 0) of the goal height counts as seated.
After each contact the gripper retracts HOP above the contact and the
trajectory is re-spaced from there (thesis: starts just above the gripper);
:COP re-tares the sensor RETARE-HEIGHT above the contact height.  Returns a
PUSH-RESULT; signals PUSH-ADJUST-FAILED after MAX-ATTEMPTS."
  (%check-trajectory trajectory)
  (unless (member method *push-methods*)
    (error 'invalid-argument :name 'method :value method
                             :expected (format nil "one of ~{~S~^ ~}" *push-methods*)))
  (let* ((defaults (%method-defaults method))
         (trigger (check-finite (or trigger (getf defaults :trigger)) 'trigger))
         (samples (or samples (getf defaults :samples)))
         (press (if (eq press :default) (getf defaults :press) press))
         (settle (check-finite (or settle (getf defaults :settle)) 'settle))
         (classifier (or classifier (getf defaults :classifier)))
         (voter (case method
                  (:thesis (make-dominance-voter))
                  (:voting (make-bayes-voter :accuracy 0.7d0 :threshold 0.95d0))))
         (search (when (eq method :cop) (make-cop-search :radius search-radius :max-step max-step)))
         (spiral (when (eq method :spiral)
                   (rest (spiral-offsets :pitch spiral-pitch :spacing (* 0.75d0 spiral-pitch)
                                         :max-radius search-radius))))
         (lever (if (eq lever :auto) (contact-lever :robot robot) (check-finite lever 'lever)))
         (goal (trajectory-goal trajectory))
         (goal-z (z (origin goal)))
         (seat (ensure-double (or seat-tolerance 0d0)))
         (ux 0d0) (uy 0d0)
         (current trajectory)
         (fluent (robot-wrench-fluent robot))
         (t0 (robot-time robot))
         (result (%make-push-result)))
    (flet ((finish (success)
             (setf (push-result-success result) success
                   (push-result-correction result) (cons ux uy)
                   (push-result-sim-time result) (- (robot-time robot) t0)
                   (push-result-classes result) (reverse (push-result-classes result))
                   (push-result-path result) (reverse (push-result-path result))
                   (push-result-traces result) (reverse (push-result-traces result)))
             (return-from push-adjust result)))
      (with-retry-counters ((attempts (1- max-attempts)))
        (with-failure-handling
            ((force-detected (e)
               (incf (push-result-pushes result))
               (let* ((contact-pose (or (force-detected-pose e) (gripper-pose robot)))
                      (contact-z (z (origin contact-pose))))
                 (emit-event :contact :method method :push (push-result-pushes result)
                                      :pose (pose->list contact-pose))
                 (when (<= contact-z (+ goal-z seat))
                   (finish t))
                 ;; keep pushing until the contact carries PRESS newtons
                 ;; (the thesis' arm kept pressing; a guarded stop at the
                 ;; first newton leaves the part barely loaded)
                 (when press
                   (press-until (remove-if-not (lambda (p) (< (z (origin p)) contact-z)) current)
                                press :robot robot))
                 (when record-traces
                   (push (%record-trace fluent robot trace-duration) (push-result-traces result)))
                 (when (plusp settle) (robot-sleep robot settle))
                 (let ((tw (task-wrench-about (sample-task-wrench samples :robot robot)
                                              (car reference) (cdr reference))))
                   (ecase method
                     ((:thesis :voting)
                      (let* ((class (classify-wrench classifier tw :lever lever
                                                                   :contact-sign contact-sign))
                             (trusted (voter-add voter class)))
                        (push class (push-result-classes result))
                        (when trusted
                          (multiple-value-bind (dx dy) (offset-class-vector trusted)
                            (decf ux (* dx step)) (decf uy (* dy step))))))
                     (:cop
                      (multiple-value-bind (dx dy)
                          (cop-offset-estimate tw :lever lever :contact-sign contact-sign)
                        (push (and dx (vector->offset-class dx dy)) (push-result-classes result))
                        (multiple-value-setq (ux uy) (cop-search-next search dx dy))))
                     (:spiral
                      (let ((next (pop spiral)))
                        (unless next (finish nil))
                        (setf ux (car next) uy (cdr next))))))
                 (push (cons ux uy) (push-result-path result))
                 (emit-event :adjust :method method :correction (list ux uy))
                 ;; re-space from just above the contact towards the shifted goal
                 (let* ((shifted (shift-trajectory trajectory ux uy))
                        (above (make-pose (make-3d-vector (x (origin (trajectory-goal shifted)))
                                                          (y (origin (trajectory-goal shifted)))
                                                          (min (z (origin (first shifted)))
                                                               ;; :cop re-tares in the push pose
                                                               (+ contact-z (if (eq method :cop)
                                                                                retare-height
                                                                                hop))))
                                          (orientation (first shifted)))))
                   (setf current (respace-trajectory shifted :from above
                                                             :random-state random-state))
                   (retract-to (first current))
                   (do-retry attempts
                     (retry))
                   (finish nil)))))
          (incf (push-result-attempts result))
          (gate-sensor :robot robot)
          (reach (first current) :collision-mode :allow-all)
          (tare-sensor :robot robot)
          (move-until-contact (rest current) (contact-fluent trigger :robot robot) :robot robot)
          (finish t))))))
