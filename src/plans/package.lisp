;;;; The assembly procedures: touch (object pose adjustment, thesis §3.3),
;;;; push-adjust (end-effector pose adjustment, thesis §3.2), the offset
;;;; classifiers and voters they use, trajectories, the airplane scene and
;;;; the batch experiments of thesis chapter 4.

(defpackage #:assembly.plans
  (:use #:cl #:assembly.core #:assembly.transforms #:assembly.fluents #:assembly.language)
  (:import-from #:assembly.designators #:perform #:make-designator)
  (:import-from #:assembly.platform
                #:*robot* #:measured-gripper-pose #:sensor-frame-pose #:held-object
                #:robot-time #:robot-sleep #:zero-wrench-sensor #:robot-wrench-fluent
                #:wrench-force #:wrench-torque #:aggregate-force)
  (:local-nicknames (#:belief #:assembly.belief))
  (:documentation "Force-sensitive assembly procedures on any ROBOT backend:
TOUCH and UPDATE-OBJECT-POSITION correct believed object poses by contact;
PUSH-ADJUST corrects the gripper while pushing a held part onto its target,
with the thesis' heuristic classifier and better methods (centre of
pressure, sequential voting, spiral search).  Pure parts (classifiers,
voters, trajectories) need no robot.")
  (:export
   ;; trajectories
   #:make-linear-trajectory #:shift-trajectory #:respace-trajectory
   #:adjust-trajectory-against-offset #:trajectory-goal #:offset-class-vector
   #:spiral-offsets
   ;; classifiers
   #:+offset-classes+ #:heuristic-classify #:%heuristic-from-components
   #:axis-mapping #:axis-mapping-p #:axis-mapping-indices #:axis-mapping-signs #:make-axis-mapping #:axis-mapping-from-orientation
   #:task-frame-components #:task-wrench #:make-task-wrench #:task-wrench-p
   #:task-wrench-fx #:task-wrench-fy #:task-wrench-fz
   #:task-wrench-tx #:task-wrench-ty #:task-wrench-tz
   #:wrench->task-wrench #:average-task-wrenches #:task-wrench-about
   #:centre-of-pressure #:cop-offset-estimate #:cop-classify #:classify-wrench
   ;; the probing classifier
   #:shape-vertical-extent #:contact-model #:make-contact-model #:contact-model-predict
   #:probe-belief #:make-probe-belief #:probe-belief-observe #:probe-belief-classes
   #:probe-belief-best #:choose-probe-shift #:*probe-noise* #:*probe-sample*
   #:*probe-contact-band* #:*probe-settings* #:rig-contact-model #:rig-probe-shifts
   #:vector->offset-class #:sensor-relative-reference
   ;; voting
   #:voter #:make-dominance-voter #:make-plurality-voter #:make-bayes-voter
   #:voter-add #:voter-reset #:voter-total #:voter-counts #:voter-posterior
   ;; the airplane scene
   #:bad-scene #:bad-scene-path #:bad-scene-reason #:*airplane-scene-path*
   #:scene #:scene-p #:load-scene #:scene-objects #:scene-steps #:scene-path
   #:scene-object #:scene-step #:step-goal-pose #:grasp-tool-pose #:*scene-shapes*
   ;; motions and conditions
   #:force-detected #:force-detected-wrench #:force-detected-pose
   #:object-missed #:object-missed-object #:object-missed-direction
   #:push-adjust-failed #:push-adjust-failed-attempts #:push-adjust-failed-pushes
   #:move-along #:reach #:retract-to #:close-gripper #:open-gripper #:gripper-pose
   #:current-task-wrench #:sample-task-wrench #:push-force-fluent #:contact-fluent
   #:move-until-contact #:gate-sensor #:tare-sensor #:*sensor-period* #:press-until #:*contact-blanking* #:*tare-settle*
   ;; touch
   #:*touch-threshold* #:*touch-approach* #:*touch-overshoot* #:*fingertip-shape* #:*fingertip-half-extents*
   #:*grasps* #:touch-trajectory #:reach-over #:*reach-over-height* #:update-object-position #:move-object-by
   #:touch #:touch-both-sides #:touch-yaw
   ;; push-adjust
   #:push-adjust #:push-result #:push-result-p #:push-result-success
   #:push-result-pushes #:push-result-attempts #:push-result-classes
   #:push-result-path #:push-result-correction #:push-result-sim-time
   #:push-result-traces #:*push-methods* #:contact-lever
   ;; experiments
   #:*trial-debug* #:*airplane-push-step* #:*seat-tolerance* #:call-with-trial-world #:with-trial-world #:rig-push-trajectory
   #:push-adjust-trial #:classifier-trial #:touch-trial #:run-trials
   #:summarise-push-trials #:confusion-matrix #:matrix-accuracy
   #:run-classifier-trials #:classifier-summary #:print-classifier-table #:classifier-figures #:classifier-json
   #:*classifier-scenarios* #:*touch-scenarios* #:*touch-methods*
   #:*table-4-3-scenarios* #:touch-summary #:run-touch-experiment
   #:thesis-rig #:airplane-step-rig #:random-planar-offset #:*thesis-rig* #:*thesis-rig-physics-rate*
   #:call-with-trial-robot
   #:plot-offsets-by-pushes #:plot-adjustment-path #:plot-confusion-matrix
   #:plot-force-traces #:plot-touch-residuals #:run-gnuplot #:gnuplot-failed #:*gnuplot*
   ;; the assembly and the scripts
   #:assemble-airplane #:assemble-step #:assemble-main #:experiment-main #:run-script
   ;; bracketing step search (centre-of-pressure method)
   #:cop-search #:make-cop-search #:cop-search-next #:cop-search-correction))
