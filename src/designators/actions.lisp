;;;; Action designators and PERFORM.  The thesis' actions (2.8.2): reaching,
;;;; pushing and retracting (defaults implied by the motion rules), going,
;;;; gripper opening/closing, grasping/releasing, world-state-detecting, and
;;;; touching, which resolves into its three motions: reach the start pose,
;;;; push along the direction through the object's believed pose, retract.

(in-package #:assembly.designators)

(defgeneric perform (designator)
  (:documentation "Perform DESIGNATOR and return what it returns.  An action
runs its grounding (FUNCTION ARG…) -- REFERENCE's first solution; a motion is
completed by the rules and executed by the matching active process module
(PM-EXECUTE).  Blocks; preemptible as the motion is.  Signals NO-SOLUTION
when the designator has no solution, NO-PROCESS-MODULE when no active
module accepts a motion, and whatever the plan or module signals."))

(defmethod perform ((d action-designator))
  (let ((grounding (reference d)))
    (apply (first grounding) (rest grounding))))

(defmethod perform ((d motion-designator))
  (let ((motion (reference d)))
    (pm-execute (find-process-module motion) motion)))

(defun perform-motions (&rest motions)
  "Perform the motion designators MOTIONS in order; return the last result."
  (let ((result nil))
    (dolist (m motions result) (setf result (perform m)))))

(defun action->motion (action)
  "The motion designator with ACTION's properties (same type)."
  (make-instance 'motion-designator :properties (desig-properties action)))

(defun detecting-motion (name)
  "The detecting motion for the object NAME."
  (make-designator :motion `((:type :detecting) (:object ,name))))

(defun touch-motions (pose direction distance step)
  "The three motion designators of a touch along DIRECTION (see
DIRECTION-VECTOR) at the object POSE: a reaching motion to the start pose
DISTANCE metres before the object's origin, a pushing motion through poses
every STEP metres up to the origin, a retracting motion back to the start.
Returned as a list (REACH PUSH RETRACT)."
  (let* ((d (direction-vector direction))
         (distance (check-finite distance 'distance 'touch-motions))
         (step (check-finite step 'step 'touch-motions))
         (orientation (tool-orientation-towards d))
         (target (origin pose))
         (start (make-pose (v- target (v* d distance)) orientation))
         (n (max 1 (ceiling distance step)))
         (trajectory (loop for i from 1 to n
                           collect (make-pose (v- target (v* d (* distance (- 1 (/ i n)))))
                                              orientation))))
    (unless (plusp step)
      (error 'invalid-argument :name 'step :value step :expected "a positive distance"))
    (list (make-designator :motion `((:type :reaching) (:poses (,start))))
          (make-designator :motion `((:type :pushing) (:poses ,trajectory)))
          (make-designator :motion `((:type :retracting) (:poses (,start)))))))

(def-fact-group action-designators (action-grounding)
  ;; Actions that are one motion of the same type.
  (<- (action-grounding ?d (perform ?motion))
      (desig-prop ?d (:type ?type))
      (member ?type (:reaching :pushing :retracting :going :opening-gripper
                     :closing-gripper :grasping :releasing :detecting))
      (lisp-fun action->motion ?d ?motion))
  ;; World-state detecting: one solution per object the description fits.
  (<- (action-grounding ?d (perform ?motion))
      (desig-prop ?d (:type :world-state-detecting))
      (desig-prop ?d (:object ?object))
      (lisp-pred designator-p ?object)
      (object-grounding ?object ?name ?_ ?_)
      (lisp-fun detecting-motion ?name ?motion))
  (<- (action-grounding ?d (perform ?motion))
      (desig-prop ?d (:type :world-state-detecting))
      (desig-prop ?d (:object ?name))
      (lisp-pred symbolp ?name)
      (lisp-fun detecting-motion ?name ?motion))
  ;; Touching: the direction given, or each axis in turn.
  (<- (touch-direction ?d ?direction) (desig-prop ?d (:direction ?direction)) !)
  (<- (touch-direction ?_ ?direction) (member ?direction (:+x :-x :+y :-y :+z :-z)))
  (<- (touch-distance ?d ?_ ?distance) (desig-prop ?d (:distance ?distance)) !)
  (<- (touch-distance ?_ ?type ?distance) (object-approach-distance ?type ?distance) !)
  (<- (touch-distance ?_ ?_ 0.1d0))
  (<- (action-grounding ?d (perform-motions ?reach ?push ?retract))
      (desig-prop ?d (:type :touching))
      (desig-prop ?d (:object ?object))
      (lisp-fun object-name ?object ?name)
      (object-type ?name ?type)
      (object-name-pose ?name ?pose)
      (touch-direction ?d ?direction)
      (touch-distance ?d ?type ?distance)
      (prop-or-default ?d :step 0.01d0 ?step)
      (lisp-fun touch-motions ?pose ?direction ?distance ?step (?reach ?push ?retract))))

(defmethod resolve-designator ((d action-designator))
  (lazy-mapcar (lambda (b) (var-value '?grounding b))
               (prolog '(action-grounding ?d ?grounding) `((?d . ,d)))))
