;;;; Touch: object pose adjustment (thesis §3.3, listings 10-12).
;;;;
;;;; The gripper (with or without a held part) moves along one world axis
;;;; towards an object until the summed force passes a threshold; the
;;;; difference between where the contact really is (measured gripper pose)
;;;; and where the belief says it should be moves the object in the belief
;;;; along that axis.  Two touches per axis, the second on a re-spaced
;;;; trajectory.  Beyond the thesis: the exact margin-free estimate, touches
;;;; from opposite sides whose mean cancels one-sided bias (compliance,
;;;; detection delay), and a yaw estimate from two touches on one face.

(in-package #:assembly.plans)

(defparameter *touch-threshold* 1d0
  "Summed |force| (N) that counts as contact for a touch (listing 12).")

(defparameter *touch-approach* 0.045d0
  "How far (m) before the believed surface a touch trajectory starts.")

(defparameter *touch-overshoot* 0.035d0
  "How far (m) beyond the believed surface a touch trajectory ends (the
thesis over-estimates the goal so that it reaches a target further away).")

(defparameter *fingertip-shape*
  (list :compound (list (make-pose (make-3d-vector 0 0 -0.02d0) (make-identity-rotation))
                        '(:box 0.024d0 0.02d0 0.04d0)))
  "The closed fingertips as a shape description in the tool frame, used as
the moving body of the contact estimate when nothing is held: the simulated
robot's two 12 x 20 x 40 mm fingers closed, reaching 40 mm back from the
tool origin.  Set it to the robot's true fingertip geometry.")

(defparameter *fingertip-half-extents* '(0.012d0 0.01d0)
  "Half the closed fingertips' width along the tool's x and y axes (m).")

(defun %fingertip-extent (direction)
  "How far the fingertips reach from the tool origin along DIRECTION (a
gripper pointing down has tool x along world x, tool y along world -y)."
  (ecase direction
    ((:+x :-x) (first *fingertip-half-extents*))
    ((:+y :-y) (second *fingertip-half-extents*))))

(defvar *grasps* (make-hash-table)
  "Held object name → its believed pose in the tool frame (a pose), recorded
when the plan grasps it.  Used to place the held object at the measured
gripper pose.")

(defun %direction-vector (direction)
  (ecase direction
    (:+x (make-3d-vector 1 0 0)) (:-x (make-3d-vector -1 0 0))
    (:+y (make-3d-vector 0 1 0)) (:-y (make-3d-vector 0 -1 0))))

(defun %axis-component (v direction)
  (ecase direction ((:+x :-x) (x v)) ((:+y :-y) (y v))))

(defun %held-pose-at (held gripper-pose)
  "Where the held object HELD is when the gripper is at GRIPPER-POSE."
  (let ((grasp (gethash held *grasps*)))
    (if grasp
        (transform-pose (pose->transform gripper-pose) grasp)
        (belief:object-pose held))))

(defun %held-tool-pose (held)
  "The tool pose at which the belief's HELD object sits where the belief has
it (its pose composed with the inverse grasp of *GRASPS*), or NIL when the
grasp is unknown."
  (let ((grasp (gethash held *grasps*)))
    (and grasp
         (transform-pose (pose->transform (belief:object-pose held))
                         (transform->pose (transform-inv (pose->transform grasp)))))))

(defun %leading-extent (direction &key (robot *robot*))
  "How far (m) the moving body reaches ahead of the tool origin along
DIRECTION: the held object's believed bounding box relative to the tool
pose that holds it (thesis listing 11's bounding-box expansion, margin
removed), or the closed fingertips when nothing is held or its grasp is
unknown."
  (let* ((held (held-object robot))
         (tool (and held (%held-tool-pose held))))
    (if (null tool)
        (%fingertip-extent direction)
        (multiple-value-bind (lo hi) (belief:object-aabb held)
          (let* ((u (%direction-vector direction))
                 (positive (plusp (+ (x u) (y u))))
                 (at (%axis-component (origin tool) direction)))
            (- (if positive
                   (- (%axis-component hi direction) at)
                   (- at (%axis-component lo direction)))
               belief:*shape-margin*))))))

(defun %touch-orientation (robot)
  "The tool orientation a touch keeps: the one holding the held object as
the belief has it, else pointing down."
  (let* ((held (held-object robot))
         (tool (and held (%held-tool-pose held))))
    (if tool
        (orientation tool)
        (axis-angle->quaternion (make-3d-vector 1 0 0) pi))))

(defun touch-trajectory (target direction &key (lateral 0d0) (height nil) (count 15)
                                               (approach *touch-approach*)
                                               (overshoot *touch-overshoot*)
                                               (robot *robot*)
                                               (orientation (%touch-orientation robot)))
  "A touch trajectory for TARGET (a belief object) along DIRECTION (:+X :-X
:+Y :-Y): COUNT tool poses from APPROACH before the believed face to
OVERSHOOT beyond it (measured at the moving body's leading face: the held
object's, or the fingertips'), at LATERAL metres sideways from the face's
centre and at HEIGHT (tool z; default: 1 cm below the target's top).  The
tool keeps ORIENTATION (default: as it holds the held object, else
pointing down)."
  (multiple-value-bind (lo hi) (belief:object-aabb target)
    (let* ((u (%direction-vector direction))
           (positive (plusp (+ (x u) (y u))))
           (face (if positive (%axis-component lo direction) (%axis-component hi direction)))
           (sign (if positive 1d0 -1d0))
           (cx (/ (+ (x lo) (x hi)) 2)) (cy (/ (+ (y lo) (y hi)) 2))
           (z (or height (- (z hi) 0.01d0)))
           (half (%leading-extent direction :robot robot)))
      (flet ((at (along)
               (let ((a (+ face (* sign (- along half)))))
                 (make-pose (ecase direction
                              ((:+x :-x) (make-3d-vector a (+ cy lateral) z))
                              ((:+y :-y) (make-3d-vector (+ cx lateral) a z)))
                            orientation))))
        (make-linear-trajectory (at (- approach)) (at overshoot) :count count)))))

(defparameter *reach-over-height* 0.15d0
  "The lowest height (m, :map) at which REACH-OVER crosses: above every
part and holder of the airplane scene.")

(defun reach-over (pose target &key (robot *robot*) (clearance 0.05d0))
  "Reach POSE by way of poses CLEARANCE metres above TARGET's believed top
(and no lower than *REACH-OVER-HEIGHT*): up from where the gripper is,
across, and down, so that going round to another side of TARGET does not
sweep through it or its neighbours."
  (multiple-value-bind (lo hi) (belief:object-aabb target)
    (declare (ignore lo))
    (let* ((here (gripper-pose robot))
           (safe (max (z (origin here)) (z (origin pose)) (+ (z hi) clearance)
                      *reach-over-height*))
           (up (make-pose (make-3d-vector (x (origin here)) (y (origin here)) safe)
                          (orientation here)))
           (over (make-pose (make-3d-vector (x (origin pose)) (y (origin pose)) safe)
                            (orientation pose))))
      (move-along (list up over pose) :type :reaching :collision-mode :avoid-all))))

(defun update-object-position (target direction &key (method :exact) (robot *robot*)
                                                     (gripper-pose (gripper-pose robot))
                                                     (apply t))
  "Move TARGET in the belief along DIRECTION's axis so that its surface
meets the contact the gripper is in now (listing 11).  METHOD :EXACT places
the held object (or the fingertips) at GRIPPER-POSE and finds with
EXACT-CONTACT-POINT how far short of or past the believed surface it is;
METHOD :PSEUDO-RAYCAST is the thesis' estimate: the held object's bounding
box face (less the shape margin) as actual contact, the 1 mm pseudo ray
cast as expected contact.  Returns the shift (metres, signed, world axis)
and applies it when APPLY.  Signals OFFSET-TOO-BIG when the belief cannot
find the contact within the estimator's window."
  (let* ((u (%direction-vector direction))
         (held (held-object robot))
         (moving (or held *fingertip-shape*))
         (pose (if held (%held-pose-at held gripper-pose) gripper-pose))
         (retract 0.03d0)
         (shift
           (ecase method
             (:exact
              (multiple-value-bind (point travel)
                  (belief:exact-contact-point moving target u :pose pose :retract retract
                                                              :range 0.06d0)
                (declare (ignore point))
                ;; TRAVEL is measured from POSE: the belief has the contact
                ;; TRAVEL metres along U from where the gripper really is in
                ;; contact, so the object moves by -TRAVEL along U
                (* (- travel) (%axis-component u direction))))
             (:pseudo-raycast
              (let* ((actual
                       (if held
                           (multiple-value-bind (lo hi) (belief:object-aabb held)
                             (let* ((believed (belief:object-pose held))
                                    (d (v- (origin pose) (origin believed)))
                                    (face (if (plusp (%axis-component u direction))
                                              (%axis-component hi direction)
                                              (%axis-component lo direction))))
                               (+ face (%axis-component d direction)
                                  (- (* (%axis-component u direction) belief:*shape-margin*)))))
                           (+ (%axis-component (origin pose) direction)
                              (* (%axis-component u direction)
                                 (%fingertip-extent direction)))))
                     (estimated (%axis-component
                                 (belief:pseudo-raycast-contact-point moving target u :pose pose)
                                 direction)))
                (- actual estimated)))))
         (before (belief:object-pose target)))
    (when apply
      (move-object-by target (ecase direction ((:+x :-x) shift) ((:+y :-y) 0d0))
                      (ecase direction ((:+x :-x) 0d0) ((:+y :-y) shift)))
      (emit-event :belief-update :object target :direction direction :method method
                  :shift shift :before (pose->list before)
                  :after (pose->list (belief:object-pose target))))
    shift))

(defun move-object-by (name dx dy &optional (dyaw 0d0))
  "Translate the belief object NAME by (DX DY) in the world and turn it by
DYAW about its own vertical axis; objects attached to it follow."
  (let* ((p (belief:object-pose name))
         (q (if (zerop dyaw)
                (orientation p)
                (q* (axis-angle->quaternion (make-3d-vector 0 0 1) dyaw) (orientation p)))))
    (let ((new (make-pose (v+ (origin p) (make-3d-vector dx dy 0)) q)))
      ;; as a transform in :map (new = motion ∘ old) so attached objects follow
      (belief:move-object name (transform* (pose->transform new)
                                           (transform-inv (pose->transform p)))))))

(defun touch (target direction &key trajectory (touches 2) (method :exact)
                                    (threshold *touch-threshold*) (robot *robot*)
                                    (lateral 0d0) height (random-state *random-state*))
  "Touch TARGET along DIRECTION (:+X :-X :+Y :-Y) TOUCHES times (thesis: 2)
and correct its believed pose after each contact with
UPDATE-OBJECT-POSITION (METHOD :EXACT or :PSEUDO-RAYCAST).  Closes the
gripper, checks the sensor with FL-GATE, reaches the trajectory's first
pose, zeroes the sensor, pushes along the trajectory against a contact
fluent (summed force above THRESHOLD), retracts, and repeats on a re-spaced
trajectory.  Returns the list of shifts applied (metres, first first).
Signals OBJECT-MISSED when a trajectory ends without contact."
  (let* ((traj (or trajectory (touch-trajectory target direction :lateral lateral
                                                                  :height height :robot robot)))
         (start (first traj))
         (shifts '()))
    (close-gripper)
    (block touching
      (with-failure-handling
          ((force-detected (e)
             (emit-event :contact :object target :direction direction
                         :wrench (let ((w (force-detected-wrench e)))
                                   (and w (list :force (%v->list (wrench-force w))
                                                :torque (%v->list (wrench-torque w))))))
             (push (update-object-position target direction :method method :robot robot
                                                            :gripper-pose (force-detected-pose e))
                   shifts)
             (retract-to start)
             (when (>= (length shifts) touches)
               (return-from touching))
             ;; the belief moved: aim the next touch at the new surface
             (setf traj (respace-trajectory
                         (touch-trajectory target direction :lateral lateral :height height
                                                            :count (length traj) :robot robot)
                         :random-state random-state :min-factor 0.7d0 :max-factor 1.3d0)
                   start (first traj))
             (retry)))
        (gate-sensor :robot robot)
        (reach-over start target :robot robot)
        (tare-sensor :robot robot)
        (move-until-contact (rest traj) (contact-fluent threshold :robot robot :measure :aggregate)
                            :robot robot
                            :on-end (lambda ()
                                      (retract-to start)
                                      (fail 'object-missed :object target :direction direction)))))
    (reverse shifts)))

(defun %opposite (direction)
  (ecase direction (:+x :-x) (:-x :+x) (:+y :-y) (:-y :+y)))

(defun touch-both-sides (target direction &rest keys &key &allow-other-keys)
  "Touch TARGET along DIRECTION and then from the opposite side, and set its
believed position on that axis to the mean of the two results: a bias that
pushes each estimate along its own approach direction (wrist compliance, a
late contact detection) cancels.  KEYS go to TOUCH.  Returns the final
correction along the axis relative to the pose before (metres)."
  (let* ((p0 (belief:object-pose target))
         (a0 (%axis-component (origin p0) direction)))
    (apply #'touch target direction keys)
    (let ((a1 (%axis-component (origin (belief:object-pose target)) direction)))
      (apply #'touch target (%opposite direction) keys)
      (let* ((a2 (%axis-component (origin (belief:object-pose target)) direction))
             (mean (/ (+ a1 a2) 2))
             (back (- mean a2)))
        (ecase direction
          ((:+x :-x) (move-object-by target back 0d0))
          ((:+y :-y) (move-object-by target 0d0 back)))
        (- mean a0)))))

(defun touch-yaw (target direction &key (spread 0.02d0) (method :exact) (robot *robot*)
                                        height (apply t) (random-state *random-state*))
  "Estimate TARGET's yaw error from two single touches along DIRECTION on the
same face, SPREAD metres either side of its centre: a face turned by θ
meets the gripper earlier on one side, by θ × lateral distance.  Turns the
belief object by the estimate about its vertical axis when APPLY (the
translation from the two touches is kept).  Returns θ (radians)."
  (let* ((p0 (belief:object-pose target))
         (s1 (progn (touch target direction :touches 1 :lateral (- spread) :height height
                                            :method method :robot robot
                                            :random-state random-state)
                    (%axis-component (v- (origin (belief:object-pose target)) (origin p0))
                                     direction)))
         (s2 (progn (touch target direction :touches 1 :lateral spread :height height
                                            :method method :robot robot
                                            :random-state random-state)
                    (%axis-component (v- (origin (belief:object-pose target)) (origin p0))
                                     direction)))
         ;; the lateral axis is y for an x touch and x for a y touch; a
         ;; positive yaw moves a +x-facing face's +y end towards -x
         (theta (ecase direction
                  ((:+x :-x) (/ (- s1 s2) (* 2 spread)))
                  ((:+y :-y) (/ (- s2 s1) (* 2 spread))))))
    (when apply
      ;; the second touch left the belief at s2 on the axis; use the mean
      (let ((back (/ (- s1 s2) 2)))
        (ecase direction
          ((:+x :-x) (move-object-by target back 0d0 theta))
          ((:+y :-y) (move-object-by target 0d0 back theta)))))
    theta))
