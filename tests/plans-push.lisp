;;;; Tests of the plans' integration with the simulated robot and of
;;;; push-adjust at airplane scale: trial robots are the sim layer's
;;;; SIM-ROBOT with wrench fluents of their own, guarded contact motions stop
;;;; at the contact, and the chassis seats on its holder (it used to meet the
;;;; pedestal 25 mm above the seat even when centred: the open fingertip sat
;;;; on the chassis' wing pin and pushed the hand aside while grasping).

(defpackage #:assembly.tests.plans-push
  (:use #:cl #:assembly.core #:assembly.transforms #:assembly.plans)
  (:import-from #:assembly.tests #:with-timeout-and-leak-check))

(in-package #:assembly.tests.plans-push)

(fiveam:def-suite plans-push :in assembly.tests:all
  :description "Plans on the sim-robot: trial robots, guarded contacts, push-adjust at airplane scale.")
(fiveam:in-suite plans-push)

(defun chassis-rig (offset)
  (airplane-step-rig :chassis-on-holder offset))

(fiveam:test plans-push.trial-robot-is-a-sim-robot-with-its-own-fluent
  "A trial world runs on an ASSEMBLY.SIM:SIM-ROBOT publishing into a fluent
of its own (not the global wrench fluent), so parallel trials do not share
a sensor; the held part is grasped in the truth."
  (with-timeout-and-leak-check (30)
    (let ((fluents '()))
      (dotimes (i 2)
        (with-trial-world (robot belief (chassis-rig '(0d0 . 0d0)) :sensor :ideal :seed i)
          (fiveam:is (typep robot 'assembly.sim:sim-robot))
          (fiveam:is (eq :chassis (assembly.platform:held-object robot)))
          (push (assembly.platform:robot-wrench-fluent robot) fluents)))
      (fiveam:is (not (eq (first fluents) (second fluents))))
      (fiveam:is (notany (lambda (f) (eq f assembly.platform:*wrench-state-fluent*)) fluents)))))

(fiveam:test plans-push.chassis-grasp-leaves-the-part-where-the-plan-believes
  "After the trial world's grasp and a second of settling, the held chassis
sits in the hand within 0.5 mm (x-y) of where the plan believes it (the
grasp no longer deflects the hand on the part's own pin)."
  (with-timeout-and-leak-check (30)
    (dolist (sensor '(:ideal :realistic))
      (with-trial-world (robot belief (chassis-rig '(0d0 . 0d0)) :sensor sensor :seed 3)
        (assembly.platform:robot-sleep robot 1d0)
        (let* ((truth (assembly.sim:held-true-pose (assembly.sim:sim-robot-sim robot)))
               (believed (transform-pose (pose->transform (gripper-pose robot))
                                         (gethash :chassis *grasps*)))
               (d (v- (origin truth) (origin believed))))
          (fiveam:is (< (max (abs (x d)) (abs (y d))) 5d-4)
                     "~A: held chassis ~,2F mm / ~,2F mm off its believed place in the hand"
                     sensor (* 1000 (x d)) (* 1000 (y d))))))))

(fiveam:test plans-push.centred-chassis-seats-without-contact
  "Pushed straight down onto a holder exactly where believed, the chassis
seats at the first attempt with no contact above the seat (it used to stop
on the pedestal top, 25 mm high), with both sensors; checked in the truth."
  (with-timeout-and-leak-check (60)
    (let ((*airplane-push-step* :chassis-on-holder))
      (dolist (sensor '(:ideal :realistic))
        (let ((trial (push-adjust-trial :scale :airplane :method :cop :sensor sensor :seed 4
                                        :offset '(0d0 . 0d0))))
          (fiveam:is (getf trial :success) "~A: not seated" sensor)
          (fiveam:is (= 0 (getf trial :pushes)) "~A: ~D pushes" sensor (getf trial :pushes))
          (fiveam:is (< (getf trial :xy-error-mm) 1d0)))))))

(fiveam:test plans-push.guarded-contact-stops-on-the-pedestal
  "With the holder 5 mm off, the chassis' socket wall meets the pedestal's
top: the guarded motion stops there (tool within 3 mm of 25 mm above the
goal) in simulated time, however late the watcher thread runs."
  (with-timeout-and-leak-check (30)
    (let ((rig (chassis-rig '(0.005d0 . 0d0))))
      (with-trial-world (robot belief rig :sensor :ideal :seed 5)
        (let* ((traj (rig-push-trajectory rig))
               (goal-z (z (origin (car (last traj)))))
               (stop nil))
          (reach (first traj) :collision-mode :allow-all)
          (tare-sensor :robot robot)
          (handler-case (move-until-contact (rest traj) (contact-fluent 2d0))
            (force-detected (e) (setf stop (force-detected-pose e))))
          (fiveam:is (not (null stop)) "no contact")
          (when stop
            (fiveam:is (< (abs (- (z (origin stop)) goal-z 0.025d0)) 0.003d0)
                       "stopped ~,1F mm above the goal" (* 1000 (- (z (origin stop)) goal-z)))))))))

(fiveam:test plans-push.cop-seats-an-offset-chassis
  "The CoP method finds the holder 7 mm off (fresh offsets, realistic
sensor) and seats the chassis over the pedestal, truth-checked."
  (with-timeout-and-leak-check (60)
    (let ((*airplane-push-step* :chassis-on-holder))
      (dolist (offset '((0.007d0 . -0.003d0) (-0.004d0 . 0.006d0)))
        (let ((trial (push-adjust-trial :scale :airplane :method :cop :sensor :realistic :seed 6
                                        :offset offset)))
          (fiveam:is (getf trial :success) "offset ~S: not seated" offset)
          (fiveam:is (plusp (getf trial :pushes)))
          (fiveam:is (< (getf trial :xy-error-mm) 3d0)))))))
