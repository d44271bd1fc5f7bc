;;;; PM-EXECUTE of the simulated robot: the motion vocabulary of
;;;; docs/interfaces.md on the SIM, and the belief bookkeeping that goes
;;;; with it (on ASSEMBLY.BELIEF:*BELIEF* at the time of the motion).
;;;;
;;;; In the belief the gripper is an object (SIM-ROBOT-GRIPPER-OBJECT, type
;;;; :GRIPPER, the fingertips as its shape, pose = the measured tool pose),
;;;; added at the first grasp and moved after every motion, so an object
;;;; grasped (attached rigidly to it) follows the gripper in the belief.

(in-package #:assembly.sim)

(defparameter +motion-types+
  '(:reaching :pushing :retracting :opening-gripper :closing-gripper :grasping :releasing
    :going :detecting)
  "The motion types a SIM-ROBOT executes.")

(defparameter *open-width* 0.08d0 "Finger opening (m) of an opening-gripper motion.")

(defun %belief ()
  "The belief state motions keep in step, or NIL."
  (let ((b belief:*belief*))
    (and b (belief:belief-state-alive-p b) b)))

(defun %name-of (value)
  "An object NAME from a motion property: a keyword or an object designator."
  (if (typep value 'desig:designator)
      (or (desig:desig-prop-value value :name) value)
      value))

(defun %gripper-shape (sim)
  "The fingertips and palm as a belief shape description in the tool frame."
  (let ((d (sim-flange sim)))
    `(:compound
      ,@(loop for (pose shape) in (%hand-children sim)
              for i below 3             ; palm and fingers, not a held object
              collect (list (tf:translate-pose pose :z (- d)) shape)))))

(defun %sync-gripper (robot &key (create nil))
  "Move the belief's gripper object to the measured tool pose (creating it
when CREATE and it is missing).  Carries attached (grasped) objects along."
  (let ((belief (%belief))
        (name (sim-robot-gripper-object robot))
        (sim (sim-robot-sim robot)))
    (when belief
      (let ((pose (measured-tool-pose sim)))
        (cond ((belief:object-exists-p name :belief belief)
               (setf (belief:object-pose name :belief belief) pose))
              (create
               (belief:add-object name :gripper (%gripper-shape sim) pose :belief belief)))))))

(defun %poses (motion type)
  (multiple-value-bind (poses present) (desig:desig-prop-value motion :poses)
    (cond ((typep poses 'tf:pose) (list poses))
          ((and present (listp poses) poses) poses)
          (t (error 'unreachable-gripper-goal :motion type :goal poses
                                              :reason "no (poses (p…)) property")))))

(defparameter *guard-hold* 1d0
  "Wall seconds a guarded motion that its guard stopped waits for the plan's
watcher to preempt it (the guard turning false ends the wait too) before it
returns :GUARD.  Keeps a PURSUE of watcher and motion from being won by the
motion branch when both end on the same sensor frame.")

(defun %guard (motion)
  (let ((g (desig:desig-prop-value motion :guard)))
    (unless (or (null g) (typep g 'fl:fluent) (functionp g))
      (error 'gripper-motion-failure :motion (desig:desig-prop-value motion :type)
                                     :reason (format nil "the guard ~S is not a fluent" g)))
    g))

(defun %execute-move (robot motion type)
  (let ((sim (sim-robot-sim robot))
        (guard (%guard motion)))
    (unwind-protect
         (multiple-value-bind (pose stop)
             (sim-move-gripper sim (%poses motion type) :motion type
                                                        :watch-sensor (eq type :pushing)
                                                        :guard guard)
           (cond ((and stop (typep guard 'fl:fluent))
                  (%sync-gripper robot)
                  (fl:wait-for (fl:fl-not guard) :timeout *guard-hold*)
                  :guard)
                 (stop :guard)
                 (t pose)))
      ;; also when the motion was evaporated or failed: the belief follows
      ;; the gripper to where it stopped
      (%sync-gripper robot))))

(defun %execute-grasp (robot name)
  (let ((sim (sim-robot-sim robot))
        (belief (%belief)))
    (sim-grasp sim name)
    (when (and belief (belief:object-exists-p name :belief belief))
      (%sync-gripper robot :create t)
      (belief:attach-object name (sim-robot-gripper-object robot) :kind :rigid :belief belief))
    name))

(defun %execute-release (robot name target)
  (let* ((sim (sim-robot-sim robot))
         (held (sim-held sim))
         (belief (%belief)))
    (when (and name held (not (eq name (truth-object-name held))))
      (error 'gripper-motion-failure :motion :releasing
                                     :reason (format nil "the gripper holds ~S, not ~S"
                                                     (truth-object-name held) name)))
    (let ((released (sim-release sim)))
      (when (and released belief (belief:object-exists-p released :belief belief))
        (belief:detach-object released :belief belief)
        (when (and target (belief:object-exists-p target :belief belief))
          (belief:attach-object released target :kind :loose :belief belief)))
      released)))

(defun %execute-detect (robot name)
  (let ((pose (sim-detect (sim-robot-sim robot) name))
        (belief (%belief)))
    (when (and belief (belief:object-exists-p name :belief belief))
      (setf (belief:object-pose name :belief belief) pose))
    pose))

(defmethod desig:pm-can-execute-p ((robot sim-robot) motion)
  (and (member (desig:desig-prop-value motion :type) +motion-types+) t))

(defmethod desig:pm-execute ((robot sim-robot) motion)
  "Execute the motion designator MOTION on ROBOT's simulation (see the motion
vocabulary in docs/interfaces.md).  Blocks the calling thread in simulated
time; evaporating it stops the gripper where it is.  Returns the measured
tool pose for arm motions, the opening for gripper motions, the object name
for grasping/releasing, the base pose for going and the perceived pose for
detecting.  Failures are plan failures (MOTION-FAILURE subclasses)."
  (let ((type (desig:desig-prop-value motion :type))
        (sim (sim-robot-sim robot)))
    (flet ((prop (key) (desig:desig-prop-value motion key)))
      (case type
        ((:reaching :pushing :retracting) (%execute-move robot motion type))
        (:opening-gripper (sim-set-opening sim *open-width*) *open-width*)
        (:closing-gripper (sim-set-opening sim 0d0) 0d0)
        (:grasping (%execute-grasp robot (%name-of (prop :object))))
        (:releasing (%execute-release robot (%name-of (prop :object)) (%name-of (prop :target))))
        (:going (unwind-protect (sim-move-base sim (prop :pose))
                  (%sync-gripper robot)))
        (:detecting (%execute-detect robot (%name-of (prop :object))))
        (t (error 'gripper-motion-failure :motion type
                                          :reason (format nil "unknown motion type ~S (the sim executes ~{~(~A~)~^, ~})"
                                                          type +motion-types+)))))))
