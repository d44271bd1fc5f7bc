;;;; The thesis' experiments as batch trials on the simulated robot (thesis
;;;; chapter 4): push-adjust (Table 4.1, Fig. 4.3, 4.4), the classifier
;;;; (Table 4.2, Fig. 4.5, App. A) and touch (Table 4.3).  Each trial builds
;;;; its own simulated robot and belief, so trials run in parallel over the
;;;; cores with lparallel; outcomes come from the physics and the truth.

(in-package #:assembly.plans)

(defvar *trial-debug* nil "When true, trials print the plan failures they absorb.")

;;; One trial's world

(defun %tool-pose-for (part-pose grasp) (grasp-tool-pose part-pose grasp))

(defun call-with-trial-robot (thunk &rest make-sim-robot-args)
  "Call THUNK with a fresh simulated robot (ASSEMBLY.SIM:MAKE-SIM-ROBOT with
MAKE-SIM-ROBOT-ARGS: :SENSOR :SEED :SCENE :GRIPPER-POSE :MAX-SPEED :REACH
…) bound to *ROBOT* and running as process module; the robot is freed when
THUNK exits.  The robot publishes into a wrench fluent of its own, so trials
run in parallel threads of one process, and keeps no belief of its own
(:BELIEF NIL): the caller binds BELIEF:*BELIEF*, which the robot's motions
keep in step (grasped objects follow a :GRIPPER object)."
  (apply #'assembly.sim:call-with-sim-robot thunk
         :wrench-fluent (make-fluent :name :trial-wrench :value (assembly.platform:make-wrench))
         :belief nil make-sim-robot-args))

(defun call-with-trial-world (rig thunk &key (sensor :ideal) (seed 0))
  "Build the true world of RIG on a fresh simulated robot (sensor preset
SENSOR, SEED) with the held part grasped, and a belief holding the target
at its believed pose; call THUNK with the robot and the belief bound to
*ROBOT* and BELIEF:*BELIEF* (also passed as arguments).  Frees both."
  (let* ((held (getf rig :held))
         (held-spec (find held (getf rig :objects) :key (lambda (o) (getf o :name))))
         (grasp-tool (and held (%tool-pose-for (getf held-spec :pose) (getf rig :grasp)))))
    (call-with-trial-robot
     (lambda (robot)
       (belief:with-belief-state (belief)
         (let ((belief:*belief* belief) (*grasps* (make-hash-table)))
           (dolist (o (getf rig :objects))
             (let ((pose (if (eq (getf o :name) (getf rig :target))
                             (getf rig :believed-target (getf o :pose))
                             (getf o :pose))))
               (belief:add-object (getf o :name) (getf o :type) (getf o :shape) pose)))
           (when held
             (%perform-motion :grasping :object held)
             ;; the plan believes the part sits in the hand as grasped
             (setf (gethash held *grasps*)
                   (transform-pose (transform-inv (pose->transform grasp-tool))
                                   (getf held-spec :pose))))
           (funcall thunk robot belief))))
     :sensor sensor :seed seed :scene (getf rig :objects)
     :gripper-pose (or grasp-tool (getf rig :gripper-pose))
     :max-speed (getf rig :max-speed 0.05d0) :reach (getf rig :reach 1.3d0)
     :physics-rate (getf rig :physics-rate 1000))))

(defmacro with-trial-world ((robot belief rig &rest keys) &body body)
  "Run BODY with ROBOT and BELIEF bound to a fresh trial world for RIG (see
CALL-WITH-TRIAL-WORLD; KEYS :SENSOR :SEED)."
  `(call-with-trial-world ,rig (lambda (,robot ,belief)
                                 (declare (ignorable ,robot ,belief)) ,@body)
                          ,@keys))

(defun %true-pose (robot name)
  (assembly.sim:true-object-pose (assembly.sim:sim-robot-sim robot) name))

(defun rig-push-trajectory (rig &key (count 10))
  "The push trajectory the plan believes in: from the gripper's current
pose straight down to the tool pose that seats the held part on the
target's believed pose.  Second value: the contact reference (RX . RY),
where the held part's socket (its frame origin) lies relative to the
gripper."
  (let* ((goal-part (transform-pose (pose->transform (getf rig :believed-target))
                                    (getf rig :goal)))
         (goal-tool (%tool-pose-for goal-part (getf rig :grasp)))
         (d (v- (origin goal-part) (origin goal-tool))))
    (values (make-linear-trajectory (gripper-pose) goal-tool :count count)
            (cons (x d) (y d)))))

(defun %seated-error (robot rig)
  "After release: the held part's true x-y error from its true goal (m, the
larger of |dx| and |dy|: sockets and holes are square), its height error
(m) and the difference vector."
  (let* ((part (%true-pose robot (getf rig :held)))
         (goal (transform-pose (pose->transform (%true-pose robot (getf rig :target)))
                               (getf rig :goal)))
         (d (v- (origin part) (origin goal))))
    (values (max (abs (x d)) (abs (y d))) (abs (z d)) d)))

;;; Push-adjust trials

(defparameter *airplane-push-step* '(:chassis-on-holder :underbody-on-bottom-wing)
  "The airplane step (a step name) or steps (a list: trial seed S uses the
(S mod length)th) of the airplane-scale push-adjust experiment: the chassis'
socket over the horizontal holder's pedestal (20 mm cavity, 16 mm
pedestal) and the underbody's socket over the bottom-wing's pin (12 mm
cavity, 8 mm pin), 2 mm clearance per side each.")

(defun %airplane-push-step (seed)
  (let ((steps *airplane-push-step*))
    (if (listp steps) (nth (mod seed (length steps)) steps) steps)))

(defun push-adjust-trial (&key (scale :thesis) (method :thesis) (sensor :ideal) (seed 0)
                               offset record-traces)
  "One push-adjust trial: a rig of SCALE (:THESIS or :AIRPLANE — a step of
*AIRPLANE-PUSH-STEP*, chosen by SEED) with a random target offset drawn from SEED (or
OFFSET, a cons), pushed with METHOD.  Returns a plist :SUCCESS :STEP (the
airplane step, NIL at thesis scale) :PUSHES :DX :DY :SIM-S :XY-ERROR-MM
:PATH."
  (let* ((rs (sb-ext:seed-random-state seed))
         (offset (or offset
                     (ecase scale
                       (:thesis (random-planar-offset rs 0.3d0 1.2d0))
                       (:airplane (random-planar-offset rs 0.003d0 0.012d0)))))
         (rig (ecase scale
                (:thesis (thesis-rig offset))
                (:airplane (airplane-step-rig (%airplane-push-step seed) offset)))))
    (with-trial-world (robot belief rig :sensor sensor :seed seed)
      (multiple-value-bind (traj reference) (rig-push-trajectory rig)
       (let* ((t0 (robot-time robot))
             (result (handler-case
                         (push-adjust traj :method method :step (getf rig :step)
                                           :contact-sign (getf rig :contact-sign)
                                           :search-radius (getf rig :search-radius)
                                           :seat-tolerance (getf rig :seat-tolerance)
                                           :hop (getf rig :hop) :random-state rs
                                           :reference reference :max-step (getf rig :max-step)
                                           :record-traces record-traces)
                       (plan-failure (e) (emit-event :push-adjust-failed :reason (princ-to-string e)) (when *trial-debug* (format *error-output* "~&trial failure: ~A~%" e)) nil)))
             (sim-s (- (robot-time robot) t0)))
        (%perform-motion :releasing :object (getf rig :held) :target (getf rig :target))
        (multiple-value-bind (xy-error z-error) (%seated-error robot rig)
          (let ((seated (and result (push-result-success result)
                             (<= xy-error (+ (getf rig :clearance) 1d-3))
                             (<= z-error (getf rig :seated-z 0.002d0)))))
            (list :success (and seated t) :step (and (eq scale :airplane) (%airplane-push-step seed))
                  :pushes (if result (push-result-pushes result) 0)
                  :dx (car offset) :dy (cdr offset) :sim-s sim-s
                  :xy-error-mm (* 1000 xy-error) :z-error-mm (* 1000 z-error)
                  :path (and result (push-result-path result))
                  :traces (and result (push-result-traces result))))))))))

;;; Parallel batches

(defun %kernel-workers () 2)

(defun run-trials (n function &key (label "trials") (workers (%kernel-workers)) (progress t))
  "Run (FUNCTION i) for i below N across WORKERS lparallel workers and
return the results in order.  Prints a progress line on *ERROR-OUTPUT*.
The event sinks of the caller (e.g. a --log file) are passed on to the
workers."
  (let* ((done 0) (lock (bt:make-lock "progress")) (t0 (monotonic-seconds))
         (sinks *event-sinks*) (err *error-output*)
         (lparallel:*kernel* (lparallel:make-kernel (max 1 workers) :name "assembly trials")))
    (unwind-protect
         (lparallel:pmap 'list
                         (lambda (i)
                           (prog1 (let ((*event-sinks* sinks)) (funcall function i))
                             (bt:with-lock-held (lock)
                               (incf done)
                               (when progress
                                 (format err "~C~A: ~D/~D  ~,1F s" #\Return label done n
                                         (- (monotonic-seconds) t0))
                                 (finish-output err)))))
                         (alexandria:iota n))
      (when progress (format err "~%") (finish-output err))
      (lparallel:end-kernel :wait t))))

(defun summarise-push-trials (trials wall-s)
  "The JSON fields of Table 4.1 for TRIALS (plists from PUSH-ADJUST-TRIAL)."
  (let* ((ok (remove-if-not (lambda (tr) (getf tr :success)) trials))
         (pushes (mapcar (lambda (tr) (getf tr :pushes)) ok)))
    (list :trials (length trials)
          :successes (length ok)
          :success_rate (if trials (/ (length ok) (float (length trials) 1d0)) 0d0)
          :pushes_mean (if pushes (/ (reduce #'+ pushes) (float (length pushes) 1d0)) 0d0)
          :pushes_median (if pushes (percentile pushes 50) 0)
          :pushes_min (if pushes (reduce #'min pushes) 0)
          :pushes_max (if pushes (reduce #'max pushes) 0)
          :wall_s wall-s
          :sim_s (reduce #'+ trials :key (lambda (tr) (getf tr :sim-s 0d0))))))
