;;;; The touch experiment (thesis §4.2.2, Table 4.3) as batch trials on the
;;;; simulated robot: a target truly off its believed pose, corrected by
;;;; touching it with one of *TOUCH-METHODS*; residuals read from the truth.

(in-package #:assembly.plans)

;;; Touch trials (Table 4.3)

(defparameter *touch-scenarios*
  '((:holder-bare :target :horizontal-holder :height 0.03d0 :directions (:+x :+y))
    (:bottom-wing-bare :target :bottom-wing :height 0.023d0 :directions (:+x :+y))
    (:chassis-on-holder-bare :target :chassis :height 0.06d0 :directions (:+x :+y)))
  "Touch scenarios after thesis §4.2.2: bare fingertips touching the
horizontal holder's base, the bottom-wing on its holder, the chassis on the
horizontal holder; each from two perpendicular sides.")

(defparameter *touch-methods* '(:none :thesis :exact :exact-both-sides)
  "Touch methods compared: no touch, the thesis (pseudo ray cast, two
touches per side), the exact estimate, and the exact estimate from both
sides of each axis.")

(defun %touch-rig (scenario offset)
  (let* ((spec (rest (assoc scenario *touch-scenarios*)))
         (scene (load-scene))
         (target (scene-object scene (getf spec :target)))
         (pose (getf target :pose))
         ;; a chassis on the horizontal holder: put it there
         (pose (if (eq (getf spec :target) :chassis)
                   (step-goal-pose (scene-step scene :chassis-on-holder)
                                   (getf (scene-object scene :horizontal-holder) :pose))
                   pose))
         (true (translate-pose pose :x (car offset) :y (cdr offset))))
    (list :objects (list (list :name (getf target :name) :type (getf target :type)
                               :shape (getf target :shape) :pose true))
          :target (getf target :name) :believed-target pose
          :gripper-pose (make-pose (v+ (origin pose) (make-3d-vector -0.1d0 -0.1d0 0.12d0))
                                   (axis-angle->quaternion (make-3d-vector 1 0 0) pi))
          :height (getf spec :height) :directions (getf spec :directions))))

(defun touch-trial (&key (scenario :holder-bare) (method :exact) (sensor :ideal) (seed 0)
                         offset)
  "One touch trial: the target of SCENARIO truly 20–30 mm off (random
direction from SEED, or OFFSET) from its belief; correct the belief with
METHOD (see *TOUCH-METHODS*).  Returns :ERROR-X-MM :ERROR-Y-MM (belief −
truth after), :BEFORE-X-MM :BEFORE-Y-MM, :TOUCHES, :MISSED."
  (let* ((rs (sb-ext:seed-random-state seed))
         (offset (or offset (random-planar-offset rs 0.02d0 0.03d0)))
         (rig (%touch-rig scenario offset))
         (target (getf rig :target)) (touches 0) (missed nil))
    (with-trial-world (robot belief rig :sensor sensor :seed seed)
      (handler-case
          (dolist (dir (getf rig :directions))
            (let ((traj-args (list :height (getf rig :height))))
              (ecase method
                (:none)
                ((:thesis :exact)
                 (touch target dir :method (if (eq method :thesis) :pseudo-raycast :exact)
                                   :height (getf traj-args :height) :random-state rs)
                 (incf touches 2))
                (:exact-both-sides
                 (touch-both-sides target dir :method :exact :random-state rs
                                              :height (getf rig :height))
                 (incf touches 4)))))
        (plan-failure (e)
          (setf missed (princ-to-string e))
          (when *trial-debug* (format *error-output* "~&touch failure: ~A~%" e))))
      (let* ((b (origin (belief:object-pose target)))
             (tr (origin (%true-pose robot target)))
             (b0 (origin (getf rig :believed-target))))
        (list :error-x-mm (* 1000 (- (x b) (x tr))) :error-y-mm (* 1000 (- (y b) (y tr)))
              :before-x-mm (* 1000 (- (x b0) (x tr))) :before-y-mm (* 1000 (- (y b0) (y tr)))
              :touches touches :missed missed)))))
