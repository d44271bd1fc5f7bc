;;;; Experimental rigs as object specs: the thesis' Gazebo rig (§4.1.1: a
;;;; hollow box held above a target box at a random offset, metre scale) and
;;;; single airplane steps.  A rig is a plist:
;;;;   :objects     specs for the true world (and, at believed poses, the belief)
;;;;   :held        the name of the part in the gripper, its :grasp (tool
;;;;                pose in the part frame)
;;;;   :target      the name of the target, :goal (held part frame in the
;;;;                target frame when seated)
;;;;   :clearance :contact-sign :lift :seat-tolerance :search-radius :step
;;;;   :true-offset (dx . dy) of the target from where the plan believes it

(in-package #:assembly.plans)

(defun %socket-shape (cavity wall height lid)
  "A hollow box open at the bottom: four walls round a square CAVITY and a
LID on top, frame at the open bottom's centre."
  (cons :compound
        (append (%feature->children (list :socket '(0 0 0) cavity wall height) nil)
                (%feature->children (list :block (list 0 0 height)
                                          (list (+ cavity (* 2 wall)) (+ cavity (* 2 wall)) lid))
                                    nil))))

(defun random-planar-offset (random-state min max)
  "A vector of uniform random magnitude in [MIN, MAX] at a uniform random
angle (thesis §4.1.1), as (DX . DY)."
  (let ((r (+ min (random (- max min) random-state)))
        (a (random (* 2 pi) random-state)))
    (cons (* r (cos a)) (* r (sin a)))))

(defparameter *thesis-rig*
  '(:target-size (1.0d0 1.0d0 0.5d0) :cavity 1.12d0 :wall 0.1d0 :height 0.3d0 :lid 0.05d0
    :lift 0.15d0 :step 0.1d0 :offset-min 0.3d0 :offset-max 1.2d0)
  "The thesis' Gazebo rig, metre scale: a 1 m target box, a hollow box
whose cavity leaves 6 cm per side (a 0.1 m step always lands within), target
offsets of 0.3–1.2 m at a random angle, adjustments of 0.1 m.")

(defparameter *thesis-rig-physics-rate* 1000
  "Physics steps per simulated second for the metre-scale rig (the sim's
default 1 kHz; the airplane rigs always use it).  A cheaper 500 Hz
(scripts/experiment push-adjust --physics-rate 500) halves the wall time
and leaves the thesis method's outcomes as they are (seeds 101-120: 20/20
and 27.05 mean pushes at 1 kHz, 20/20 and 27.00 at 500 Hz), but not the
CoP method's (seed 1, 100 trials, ideal: 4.6 mean pushes at 1 kHz, 6.1 at
500 Hz), so it is not the default.  Bound per trial: worker threads do not
see a caller's binding.")

(defun thesis-rig (offset)
  "The thesis rig with the target truly at OFFSET (DX . DY) from the origin,
where the plan believes it is not: the gripper holds the hollow box above
the origin (thesis: 'agnostic of this position, the actuated object is held
at X=0, Y=0')."
  (destructuring-bind (&key target-size cavity wall height lid lift step
                       &allow-other-keys) *thesis-rig*
    (destructuring-bind (sx sy sz) target-size
      (list :objects
            (list (list :name :floor :type :board :shape '(:box 4d0 4d0 0.02d0)
                        :pose (make-pose (make-3d-vector 0 0 -0.01d0) (make-identity-rotation)))
                  (list :name :target :type :box :shape (list :box sx sy sz)
                        :pose (make-pose (make-3d-vector (car offset) (cdr offset) (/ sz 2))
                                         (make-identity-rotation)))
                  (list :name :hollow-box :type :hollow-box
                        :shape (%socket-shape cavity wall height lid)
                        :pose (make-pose (make-3d-vector 0 0 (+ sz lift))
                                         (make-identity-rotation))))
            :held :hollow-box
            :grasp (make-pose (make-3d-vector 0 0 (+ height lid))
                              (axis-angle->quaternion (make-3d-vector 1 0 0) pi))
            :target :target
            ;; seated: the lid's underside on the target's top
            :goal (make-pose (make-3d-vector 0 0 (- (/ sz 2) height)) (make-identity-rotation))
            :believed-target (make-pose (make-3d-vector 0 0 (/ sz 2)) (make-identity-rotation))
            :clearance (/ (- cavity sx) 2) :contact-sign 1 :lift lift :step step
            :seat-tolerance 0.05d0 :search-radius 1.5d0 :true-offset offset
            :max-speed 0.5d0 :reach 4d0 :hop 0.12d0 :max-step 0.25d0
            :physics-rate *thesis-rig-physics-rate*
            ;; seated: the rim well round the box (thesis: "when the rim is
            ;; around the box, it succeeds")
            :seated-z 0.05d0))))

(defparameter *seat-tolerance* 0.008d0
  "How far (m) above its goal height a contact still counts as the part
seated, at airplane scale.  A compliant wrist lets the hand sag under its
weight (about 6 mm with the realistic preset, as the thesis' arm hung low,
§4.3.1), so a seated part stops the wrist above the goal; a part resting on
a pin beside its socket stops at least 10 mm higher (the parts' closed
undersides, data/airplane.sexp)."
  )

(defun airplane-step-rig (step-name offset &key (scene (load-scene)))
  "A rig for the airplane step STEP-NAME alone: its target (with what it
stands on: board and holder, earlier parts seated) truly OFFSET (DX . DY)
from its believed pose, the held part in the gripper above the believed
goal.  Offsets act on the target's whole chain."
  (let* ((step (or (scene-step scene step-name)
                   (error 'invalid-argument :name 'step :value step-name
                                            :expected "a step of the scene")))
         (target (scene-object scene (getf step :target)))
         (held (scene-object scene (getf step :held)))
         (tpose (getf target :pose))
         (true-tpose (translate-pose tpose :x (car offset) :y (cdr offset)))
         (goal (step-goal-pose step tpose)))
    (list :objects
          (list (list :name (getf target :name) :type (getf target :type)
                      :shape (getf target :shape) :pose true-tpose)
                (list :name (getf held :name) :type (getf held :type) :shape (getf held :shape)
                      :pose (translate-pose goal :z (getf step :lift))))
          :believed-target tpose
          :held (getf held :name) :grasp (getf held :grasp)
          :target (getf target :name) :goal (getf step :goal)
          :clearance (getf step :clearance) :contact-sign (getf step :contact-sign)
          :lift (getf step :lift) :step 0.002d0 :seat-tolerance *seat-tolerance*
          :search-radius 0.03d0 :true-offset offset :max-speed 0.05d0 :reach 1.3d0
          :hop 0.012d0 :seated-z 0.002d0)))
