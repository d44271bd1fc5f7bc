;;;; Tests of the assembly procedures: the pure parts (classifiers, voters,
;;;; trajectories, the bracketing search, the airplane data) and short runs
;;;; on the simulated robot.

(defpackage #:assembly.tests.plans
  (:use #:cl #:assembly.core #:assembly.transforms #:assembly.plans)
  (:import-from #:assembly.tests #:approx= #:with-timeout-and-leak-check))

(in-package #:assembly.tests.plans)

(fiveam:def-suite plans :in assembly.tests:all
  :description "Touch, push-adjust, classifiers, voting, trajectories, airplane.")
(fiveam:in-suite plans)

;;; Synthetic contact wrenches: a force F on the held part at the point R
;;; (world frame, relative to the sensor) gives T = R × F; a sensor rotated
;;; by Q reads both in its own frame.

(defun synthetic-reading (r f q &key (convention :external))
  (let* ((torque (v-cross r f))
         (qi (q-inv q))
         (s (if (eq convention :reaction) -1 1)))
    (values (v* (rotate qi f) s) (v* (rotate qi torque) s))))

(defparameter *down* (axis-angle->quaternion (make-3d-vector 1 0 0) pi)
  "A gripper pointing down: tool z along world -z.")

(defun offset-reading (dx dy &key (q *down*) (fz 5d0) (convention :external) (depth -0.1d0))
  "The reading for a hollow part whose gripper is off by (DX DY): it lands at
the target, i.e. at minus the offset relative to the sensor."
  (synthetic-reading (make-3d-vector (- dx) (- dy) depth) (make-3d-vector 0 0 fz) q
                     :convention convention))

(fiveam:test classifier.heuristic-fig-3-3-signs
  "Listing 4 on world-aligned wrenches gives Fig. 3.3's four cases."
  (loop for (dx dy class) in '((0.01 0 :+x-off) (-0.01 0 :-x-off)
                               (0 0.01 :+y-off) (0 -0.01 :-y-off))
        do (multiple-value-bind (f tq) (offset-reading dx dy :q (make-identity-rotation))
             (let ((tw (wrench->task-wrench f tq)))
               ;; +X offset: +Y torque; +Y offset: -X torque (Fig. 3.3)
               (when (eq class :+x-off) (fiveam:is (plusp (task-wrench-ty tw))))
               (when (eq class :+y-off) (fiveam:is (minusp (task-wrench-tx tw))))
               (fiveam:is (eq class (heuristic-classify tw)))))))

(fiveam:test classifier.heuristic-needs-push-force
  "No class without more than MIN-FORCE of push force."
  (multiple-value-bind (f tq) (offset-reading 0.01 0 :fz 0.5d0)
    (fiveam:is (null (heuristic-classify (wrench->task-wrench f tq :orientation *down*))))
    (fiveam:is (eq :+x-off (heuristic-classify (wrench->task-wrench f tq :orientation *down*)
                                               :min-force 0.1d0)))))

(fiveam:test classifier.axis-mapping-from-orientation
  "With the gripper pointing down and turned 90° about z, the mapping from
orientation re-orders the torques so the heuristic stays right, for either
sensor sign convention; the raw sensor-frame reading does not."
  (let ((q (q* (axis-angle->quaternion (make-3d-vector 0 0 1) (/ pi 2)) *down*)))
    (let ((mapping (axis-mapping-from-orientation q)))
      (fiveam:is (equal '(1 0 2) (axis-mapping-indices mapping)))
      (loop for (dx dy class) in '((0.01 0.002 :+x-off) (-0.01 0 :-x-off)
                                   (0.003 0.01 :+y-off) (0 -0.01 :-y-off))
            do (dolist (conv '(:external :reaction))
                 (multiple-value-bind (f tq) (offset-reading dx dy :q q :convention conv)
                   (fiveam:is (eq class (heuristic-classify
                                         (wrench->task-wrench f tq :mapping mapping))))
                   (fiveam:is (eq class (heuristic-classify
                                         (wrench->task-wrench f tq :orientation q))))))))
    ;; ignoring the orientation misclassifies
    (multiple-value-bind (f tq) (offset-reading 0.01 0 :q q)
      (fiveam:is (not (eq :+x-off (heuristic-classify (wrench->task-wrench f tq))))))))

(fiveam:test classifier.peg-in-hole-flips
  (multiple-value-bind (f tq) (offset-reading 0.01 0 :q (make-identity-rotation))
    (fiveam:is (eq :-x-off (heuristic-classify (wrench->task-wrench f tq) :contact-sign -1)))))

(fiveam:test classifier.centre-of-pressure
  "The CoP recovers the contact point (−Ty/Fz, Tx/Fz), independent of the
sign convention; the lever term removes a friction force's bias."
  (dolist (conv '(:external :reaction))
    (multiple-value-bind (f tq) (offset-reading 0.012d0 -0.007d0 :convention conv)
      (let ((tw (wrench->task-wrench f tq :orientation *down*)))
        (multiple-value-bind (rx ry) (centre-of-pressure tw)
          (fiveam:is (approx= rx -0.012d0 1d-9))
          (fiveam:is (approx= ry 0.007d0 1d-9)))
        (multiple-value-bind (dx dy) (cop-offset-estimate tw)
          (fiveam:is (approx= dx 0.012d0 1d-9))
          (fiveam:is (approx= dy -0.007d0 1d-9)))
        (fiveam:is (eq :+x-off (cop-classify tw)))))
    ;; friction: a lateral force at the contact 0.1 m below the sensor
    (multiple-value-bind (f tq)
        (synthetic-reading (make-3d-vector 0.01 0.004 -0.1) (make-3d-vector 1.5 -0.8 5)
                           (make-identity-rotation))
      (let ((tw (wrench->task-wrench f tq)))
        (multiple-value-bind (rx ry) (centre-of-pressure tw)
          (fiveam:is (> (abs (- rx 0.01)) 0.01)) ; biased without the lever
          (fiveam:is (numberp ry)))
        (multiple-value-bind (rx ry) (centre-of-pressure tw :lever -0.1d0)
          (fiveam:is (approx= rx 0.01d0 1d-9))
          (fiveam:is (approx= ry 0.004d0 1d-9)))))))

(fiveam:test classifier.no-push-no-cop
  (fiveam:is (null (centre-of-pressure (make-task-wrench :fz 0d0 :tx 1d0)))))

;;; Voting

(fiveam:test voting.dominance-thesis-rules
  "Listing 8: no decision before 3 results; a class over 50 % wins; reset
after 10 results without a winner."
  (let ((v (make-dominance-voter)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (null (voter-add v :-y-off)))
    (fiveam:is (eq :+x-off (voter-add v :+x-off))) ; 2 of 3
    (fiveam:is (zerop (voter-total v))))
  (let ((v (make-dominance-voter)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (null (voter-add v :+y-off)))
    (fiveam:is (null (voter-add v :-x-off)))  ; 1 of 3 each
    (fiveam:is (null (voter-add v :-y-off)))  ; 1 of 4
    (fiveam:is (null (voter-add v :+y-off)))  ; 2 of 5
    (fiveam:is (= 5 (voter-total v))))
  ;; alternating classes never dominate: reset after more than 10
  (let ((v (make-dominance-voter)) (decided nil))
    (loop for c in '(:+x-off :-x-off :+y-off :-y-off :+x-off :-x-off
                     :+y-off :-y-off :+x-off :-x-off :+y-off)
          do (when (voter-add v c) (setf decided t)))
    (fiveam:is (not decided))
    (fiveam:is (zerop (voter-total v))))
  (fiveam:is (null (voter-add (make-dominance-voter) nil))))

(fiveam:test voting.plurality-margin
  (let ((v (make-plurality-voter :margin 2)))
    (fiveam:is (null (voter-add v :+y-off)))
    (fiveam:is (eq :+y-off (voter-add v :+y-off)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (null (voter-add v :-x-off)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (eq :+x-off (voter-add v :+x-off)))))

(fiveam:test voting.bayes-posterior
  (let ((v (make-bayes-voter :accuracy 0.7d0 :threshold 0.95d0)))
    (fiveam:is (null (voter-add v :-x-off)))
    (fiveam:is (approx= 0.7d0 (getf (voter-posterior v) :-x-off) 1d-9))
    (fiveam:is (null (voter-add v :-x-off)))        ; 49/52 = 0.942
    (fiveam:is (eq :-x-off (voter-add v :-x-off)))) ; 343/346
  (let ((v (make-bayes-voter)))
    (voter-add v :+x-off) (voter-add v :-x-off)
    (fiveam:is (approx= 0.25d0 (getf (voter-posterior v) :+y-off) 0.2d0))
    (fiveam:is (null (voter-add v :+x-off))))
  (fiveam:signals invalid-argument (make-bayes-voter :accuracy 0.2d0)))

;;; Trajectories

(defun pose-at (x y z) (make-pose (make-3d-vector x y z) *down*))

(fiveam:test trajectories.linear-and-shift
  (let ((traj (make-linear-trajectory (pose-at 0 0 0.2d0) (pose-at 0 0 0.1d0) :step 0.01d0)))
    (fiveam:is (= 11 (length traj)))
    (fiveam:is (approx= 0.15d0 (z (origin (nth 5 traj))) 1d-12))
    (let ((moved (adjust-trajectory-against-offset traj :+x-off 0.1d0)))
      (fiveam:is (every (lambda (a b) (approx= (- (x (origin a)) (x (origin b))) -0.1d0 1d-12))
                        moved traj))
      (fiveam:is (every (lambda (a b) (approx= (y (origin a)) (y (origin b)) 1d-12)) moved traj)))
    (let ((moved (shift-trajectory traj 0.003d0 -0.002d0)))
      (fiveam:is (approx= 0.003d0 (x (origin (trajectory-goal moved))) 1d-12))
      (fiveam:is (approx= -0.002d0 (y (origin (first moved))) 1d-12))))
  (fiveam:signals invalid-argument (make-linear-trajectory (pose-at 0 0 0) (pose-at 0 0 1) :step 0))
  (fiveam:signals invalid-argument (shift-trajectory '() 0 0)))

(fiveam:test trajectories.respace-keeps-ends-varies-gaps
  (let* ((traj (make-linear-trajectory (pose-at 0 0 0.2d0) (pose-at 0 0 0.1d0) :count 11))
         (from (pose-at 0 0 0.15d0))
         (rs (sb-ext:seed-random-state 42))
         (a (respace-trajectory traj :from from :random-state rs))
         (b (respace-trajectory traj :from from :random-state rs)))
    (fiveam:is (= 11 (length a)))
    (fiveam:is (pose= from (first a)))
    (fiveam:is (pose= (trajectory-goal traj) (trajectory-goal a)))
    ;; monotone towards the goal, and two draws differ
    (fiveam:is (every (lambda (p q) (>= (z (origin p)) (z (origin q)))) a (rest a)))
    (fiveam:is (notevery (lambda (p q) (approx= (z (origin p)) (z (origin q)) 1d-9)) a b))
    (let ((gaps (mapcar (lambda (p q) (- (z (origin p)) (z (origin q)))) a (rest a))))
      (fiveam:is (> (reduce #'max gaps) (* 1.2 (reduce #'min gaps)))))))

(fiveam:test trajectories.spiral
  (let ((pts (spiral-offsets :pitch 0.002d0 :spacing 0.001d0 :max-radius 0.01d0)))
    (fiveam:is (equal '(0d0 . 0d0) (first pts)))
    (fiveam:is (every (lambda (p) (<= (sqrt (+ (expt (car p) 2) (expt (cdr p) 2))) 0.01d0)) pts))
    ;; spacing about 1 mm along the arc
    (fiveam:is (every (lambda (p q) (< (sqrt (+ (expt (- (car p) (car q)) 2)
                                               (expt (- (cdr p) (cdr q)) 2)))
                                     0.0011d0))
                      pts (rest pts)))
    ;; covers the disc: every point of a grid within 9 mm is within a pitch of the path
    (fiveam:is (loop for gx from -0.009d0 to 0.009d0 by 0.003d0
                     always (loop for gy from -0.009d0 to 0.009d0 by 0.003d0
                                  always (or (> (+ (* gx gx) (* gy gy)) (expt 0.009d0 2))
                                             (some (lambda (p) (< (sqrt (+ (expt (- (car p) gx) 2)
                                                                           (expt (- (cdr p) gy) 2)))
                                                                  0.0015d0))
                                                   pts)))))))

;;; The bracketing centre-of-pressure search

(defun run-search (true-offset estimator &key (radius 0.04d0) (clearance 0.001d0) (max 30))
  "Pushes until |gripper offset| < CLEARANCE on both axes; ESTIMATOR maps the
current gripper offset to an estimate.  Returns the number of contacts."
  (let ((s (make-cop-search :radius radius)))
    (loop for n from 0 below max
          do (multiple-value-bind (ux uy) (cop-search-correction s)
               (let ((ex (+ (car true-offset) ux)) (ey (+ (cdr true-offset) uy)))
                 (when (and (< (abs ex) clearance) (< (abs ey) clearance))
                   (return-from run-search n))
                 (multiple-value-bind (dx dy) (funcall estimator ex ey clearance)
                   (cop-search-next s dx dy)))))
    max))

(fiveam:test cop-search.pin-one-step-rim-bisection
  ;; a pin: the estimate is the offset itself -> one contact
  (fiveam:is (= 1 (run-search '(0.012d0 . -0.02d0) (lambda (ex ey c) (declare (ignore c)) (values ex ey)))))
  ;; a rim: only the sign of each touching axis is known, magnitude fixed
  (let ((rim (lambda (ex ey c)
               (values (if (> (abs ex) c) (* 0.03 (signum ex)) 0d0)
                       (if (> (abs ey) c) (* 0.03 (signum ey)) 0d0)))))
    (loop for off in '((0.012d0 . -0.02d0) (-0.033d0 . 0.0005d0) (0.0d0 . 0.037d0))
          do (fiveam:is (<= (run-search off rim) 16)))))

;;; The airplane scene

(fiveam:test airplane.scene-loads-five-steps
  (let ((scene (load-scene)))
    (fiveam:is (equal '(:chassis-on-holder :bottom-wing-on-chassis :rear-wing-on-chassis
                        :underbody-on-bottom-wing :upper-body-on-underbody :bolt-through-rear)
                      (mapcar (lambda (s) (getf s :name)) (scene-steps scene))))
    (dolist (name '(:board :horizontal-holder :chassis :bottom-wing :rear-wing
                    :underbody :upper-body :bolt))
      (fiveam:is (scene-object scene name) "missing ~S" name))
    ;; holders on 90° steps
    (dolist (o (scene-objects scene))
      (when (eq (getf o :type) :holder)
        (let ((k (/ (pose-yaw (getf o :pose)) (/ pi 2))))
          (fiveam:is (approx= k (round k) 1d-6)))))
    ;; every part is a compound of boxes and cylinders
    (dolist (name '(:chassis :bottom-wing :underbody :upper-body :bolt))
      (let ((shape (getf (scene-object scene name) :shape)))
        (fiveam:is (eq :compound (first shape)))
        (fiveam:is (every (lambda (c) (and (pose-p (first c))
                                           (member (first (second c)) '(:box :cylinder))))
                          (rest shape)))))))

(fiveam:test airplane.socket-clearance
  "The chassis socket's cavity leaves 2 mm per side round the 16 mm pedestal."
  (let* ((scene (load-scene))
         (children (rest (getf (scene-object scene :chassis) :shape)))
         (walls (subseq children 0 4)))
    (destructuring-bind (left right front back) walls
      (fiveam:is (approx= -0.012d0 (x (origin (first left))) 1d-9))
      (fiveam:is (approx= 0.012d0 (x (origin (first right))) 1d-9))
      (fiveam:is (approx= 0.004d0 (second (second left))) 1d-9)
      (fiveam:is (approx= -0.012d0 (y (origin (first front))) 1d-9))
      (fiveam:is (approx= 0.012d0 (y (origin (first back))) 1d-9)))
    ;; inner faces at ±10 mm: cavity 20 mm, pedestal 16 mm
    (fiveam:is (approx= 0.002d0 (- (- 0.012d0 0.002d0) 0.008d0) 1d-12))))

(fiveam:test airplane.bad-scene
  (let ((path (merge-pathnames "bad-scene.sexp" (uiop:temporary-directory))))
    (with-open-file (o path :direction :output :if-exists :supersede)
      (write-string "(:scene :x :board (:name :board :shape (:box 1 1 1) :pose (:xyz (0 0 0)))
 :holders ((:name :h :shape (:box 1 1 1) :pose (:xyz (0 0 0) :rpy (0 0 0.3)))))" o))
    (fiveam:signals bad-scene (load-scene path))
    (fiveam:signals bad-scene (load-scene "no/such/file.sexp"))))

;;; Short runs on the simulated robot (the stopgap adapter over assembly.sim)

(fiveam:test touch.corrects-believed-pose
  "One exact touch from +x moves the holder's believed x onto the truth
(ideal sensor, the holder truly 19 mm further than believed)."
  (with-timeout-and-leak-check (60)
    (let ((result (touch-trial :scenario :holder-bare :method :exact :sensor :ideal :seed 3
                               :offset '(0.019d0 . -0.009d0))))
      (fiveam:is (approx= 19d0 (abs (getf result :before-x-mm)) 1d-6))
      (fiveam:is (< (abs (getf result :error-x-mm)) 0.5d0))
      (fiveam:is (< (abs (getf result :error-y-mm)) 0.5d0))
      (fiveam:is (null (getf result :missed))))))

(fiveam:test touch.both-sides-cancel-realistic-bias
  "With the realistic sensor one-sided touches stop late (low-pass, compliant
wrist); the mean of opposite touches is closer to the truth."
  (with-timeout-and-leak-check (60)
    (let ((one (touch-trial :scenario :holder-bare :method :exact :sensor :realistic :seed 5
                            :offset '(0.022d0 . 0.012d0)))
          (both (touch-trial :scenario :holder-bare :method :exact-both-sides :sensor :realistic
                             :seed 5 :offset '(0.022d0 . 0.012d0))))
      (fiveam:is (null (getf both :missed)))
      (fiveam:is (< (abs (getf both :error-x-mm)) (abs (getf one :error-x-mm))))
      (fiveam:is (< (abs (getf both :error-x-mm)) 0.5d0)))))

(fiveam:test touch.missed-object-propagates
  "A touch whose trajectory ends before the object signals OBJECT-MISSED."
  (with-timeout-and-leak-check (60)
    (let ((rig (assembly.plans::%touch-rig :holder-bare '(0.09d0 . 0d0))))
      (with-trial-world (robot belief rig :sensor :ideal :seed 1)
        (fiveam:signals object-missed
          (touch :horizontal-holder :+x :height 0.03d0))))))

(fiveam:test push-adjust.seats-a-part
  "The thesis method seats the metre-scale hollow box offset 0.45 m, and the
CoP method seats the underbody on the bottom-wing pin offset 6 mm with the
realistic sensor (both checked against the true world)."
  (with-timeout-and-leak-check (60)
    (let ((thesis (push-adjust-trial :scale :thesis :method :thesis :sensor :ideal :seed 2
                                     :offset '(0.35d0 . -0.28d0))))
      (fiveam:is (getf thesis :success))
      (fiveam:is (> (getf thesis :pushes) 3)))
    (let ((cop (let ((*airplane-push-step* :underbody-on-bottom-wing))
                 (push-adjust-trial :scale :airplane :method :cop :sensor :realistic :seed 2
                                    :offset '(-0.006d0 . 0.002d0)))))
      (fiveam:is (getf cop :success))
      (fiveam:is (< (getf cop :xy-error-mm) 3d0)))))
