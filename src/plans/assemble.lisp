;;;; The airplane assembly on the simulated robot: the five steps of thesis
;;;; Fig. 4.2, each "touch what matters, grasp, carry, push-adjust, release",
;;;; with a localisation error between the robot's belief and the truth.

(in-package #:assembly.plans)

(defun %scene-specs-for-sim (scene)
  "SCENE's objects as object specs for the true world and the belief."
  (mapcar (lambda (o) (list :name (getf o :name) :type (getf o :type) :shape (getf o :shape)
                            :pose (getf o :pose) :holder (getf o :holder)))
          (scene-objects scene)))

(defun %believed (pose dx dy)
  (translate-pose pose :x dx :y dy))

(defun %touch-board (&key (method :exact) (robot *robot*) (both-sides t))
  "Touch the board's edges (thesis §4.2.2 test 1) along x and y; moving the
board in the belief moves every holder and part on it."
  (dolist (dir '(:+x :+y))
    (if both-sides
        (touch-both-sides :board dir :method method :robot robot :height -0.012d0)
        (touch :board dir :method method :robot robot :height -0.012d0))))

(defun assemble-step (scene step &key (method :cop) (robot *robot*) (random-state *random-state*))
  "Perform one assembly STEP (a plist of SCENE): grasp the held part at its
believed pose, carry it above its believed goal, PUSH-ADJUST it down with
METHOD, release it, and record in the belief where it went.  Returns a
PUSH-RESULT (or NIL when push-adjust failed)."
  (let* ((held (getf step :held))
         (target (getf step :target))
         (spec (scene-object scene held))
         (grasp (getf spec :grasp))
         (part-pose (belief:object-pose held))
         (grasp-tool (grasp-tool-pose part-pose grasp))
         (goal-part (step-goal-pose step (belief:object-pose target)))
         (goal-tool (grasp-tool-pose goal-part grasp))
         (lift (getf step :lift))
         (start (translate-pose goal-tool :z lift)))
    (open-gripper)
    (reach-over grasp-tool held :robot robot)
    (%perform-motion :grasping :object held)
    (setf (gethash held *grasps*)
          (transform-pose (transform-inv (pose->transform grasp-tool)) part-pose))
    (reach-over start target :robot robot :clearance (+ lift 0.03d0))
    (let ((result (handler-case
                      (push-adjust (make-linear-trajectory start goal-tool :count 10)
                                   :method method :contact-sign (getf step :contact-sign)
                                   :search-radius 0.03d0 :seat-tolerance *seat-tolerance*
                                   :step 0.002d0 :random-state random-state :robot robot
                                   :reference (let ((d (v- (origin goal-part) (origin goal-tool))))
                                                (cons (x d) (y d))))
                    (plan-failure (e)
                      (emit-event :step-failed :step (getf step :name) :reason (princ-to-string e))
                      nil))))
      ;; where the plan thinks the part went: seated, its goal shifted by the
      ;; correction push-adjust settled on (the gripper may stop above the
      ;; seat: a compliant wrist sags, and the seat tolerance allows it)
      (let ((placed (if (and result (push-result-success result))
                        (let ((c (push-result-correction result)))
                          (translate-pose goal-part :x (car c) :y (cdr c)))
                        (transform-pose (pose->transform (gripper-pose robot))
                                        (gethash held *grasps*)))))
        (%perform-motion :releasing :object held :target target)
        (remhash held *grasps*)
        (setf (belief:object-pose held) placed)
        (belief:attach-object held target :kind :loose))
      (move-along (list (translate-pose (gripper-pose robot) :z 0.05d0)) :type :retracting)
      result)))

(defun assemble-airplane (&key (seed 0) (offset-mm 25d0) (touch t) (sensor :ideal)
                               (method :cop) (scene (load-scene)) (steps :all))
  "Assemble the airplane of SCENE in simulation: the belief is off the truth
by OFFSET-MM millimetres in a random direction (from SEED), as the thesis'
localisation error; with TOUCH the board is touched first (both sides, the
exact estimate) to correct it.  Runs STEPS (:ALL or a list of step names)
with push-adjust METHOD.  Returns a list of plists per step: :STEP :SUCCESS
:PUSHES :TOUCHES :ERROR-MM :SIM-S."
  (let* ((rs (sb-ext:seed-random-state seed))
         (angle (random (* 2 pi) rs))
         (dx (* 1d-3 offset-mm (cos angle))) (dy (* 1d-3 offset-mm (sin angle)))
         (specs (%scene-specs-for-sim scene))
         (rows '()))
    (call-with-trial-robot
     (lambda (robot)
       (belief:with-belief-state (belief)
         (let ((belief:*belief* belief) (*grasps* (make-hash-table)))
           (dolist (o specs)
             (belief:add-object (getf o :name) (getf o :type) (getf o :shape)
                                (%believed (getf o :pose) dx dy)))
           ;; holders on the board, parts on their holders
           (dolist (o specs)
             (when (getf o :holder)
               (belief:attach-object (getf o :name) (getf o :holder) :kind :loose)))
           (let ((touches 0) (t0 (robot-time robot)))
             (when touch
               (handler-case (progn (%touch-board :robot robot) (setf touches 8))
                 (plan-failure (e) (emit-event :touch-failed :reason (princ-to-string e)))))
             (emit-event :touched :sim-s (- (robot-time robot) t0))
             (dolist (step (scene-steps scene))
               (when (or (eq steps :all) (member (getf step :name) steps))
                 (let* ((s0 (robot-time robot))
                        (result (handler-case (assemble-step scene step :method method :robot robot
                                                                         :random-state rs)
                                  (plan-failure (e)
                                    (emit-event :step-failed :step (getf step :name)
                                                             :reason (princ-to-string e))
                                    nil)))
                        (part (%true-pose robot (getf step :held)))
                        (goal (step-goal-pose step (%true-pose robot (getf step :target))))
                        (d (v- (origin part) (origin goal)))
                        ;; square sockets and holes: the larger axis error
                        (xy (max (abs (x d)) (abs (y d)))))
                   (push (list :step (getf step :name)
                               :success (and result (push-result-success result)
                                             (<= xy (+ (getf step :clearance) 1d-3))
                                             (< (abs (z d)) 0.002d0) t)
                               :pushes (if result (push-result-pushes result) 0)
                               :touches touches
                               :error-mm (* 1000 xy) :z-error-mm (* 1000 (z d))
                               :sim-s (- (robot-time robot) s0))
                         rows)
                   (setf touches 0))))))))
     :sensor sensor :seed seed :scene specs
     :gripper-pose (make-pose (make-3d-vector 0 0 0.3d0)
                              (axis-angle->quaternion (make-3d-vector 1 0 0) pi)))
    (nreverse rows)))
