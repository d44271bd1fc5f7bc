;;;; Tests of touch (object pose adjustment, thesis §3.3) beyond the thesis:
;;;; the yaw correction on the simulated robot, the thesis' Table 4.3
;;;; scenarios, hull-shaped parts, and the scene with real meshes.

(defpackage #:assembly.tests.plans-touch
  (:use #:cl #:assembly.core #:assembly.transforms #:assembly.plans)
  (:import-from #:assembly.tests #:approx= #:with-timeout-and-leak-check))

(in-package #:assembly.tests.plans-touch)

(fiveam:def-suite plans-touch :in assembly.tests:all
  :description "touch-yaw, the Table 4.3 touch scenarios, scene shapes and meshes.")
(fiveam:in-suite plans-touch)

(defun %deg (rad) (* rad (/ 180 pi)))

(fiveam:test touch-yaw.measures-a-few-degrees
  "On the simulated robot, the bottom-wing truly turned by 3° (and 22 mm
off) is first touched once per axis, then TOUCH-YAW's two touches on its
long face measure the turn within 0.3° and turn the belief by it."
  (with-timeout-and-leak-check (60)
    (let* ((yaw (* 3 (/ pi 180)))
           (rig (assembly.plans::%touch-rig :bottom-wing-bare '(0.018d0 . -0.0126d0) :yaw yaw)))
      (with-trial-world (robot belief rig :sensor :ideal :seed 4)
        (touch :bottom-wing :+x :touches 1 :height 0.023d0)
        (touch :bottom-wing :-y :touches 1 :height 0.023d0)
        (let* ((before (pose-yaw (assembly.belief:object-pose :bottom-wing)))
               (theta (touch-yaw :bottom-wing :+x :spread 0.06d0 :height 0.023d0))
               (after (pose-yaw (assembly.belief:object-pose :bottom-wing)))
               (truth (pose-yaw (assembly.sim:true-object-pose
                                 (assembly.sim:sim-robot-sim robot) :bottom-wing))))
          (fiveam:is (approx= 0d0 before 1d-9))
          (fiveam:is (< (abs (- (%deg theta) 3d0)) 0.3d0))
          (fiveam:is (approx= theta (- after before) 1d-6))
          (fiveam:is (< (abs (%deg (- after truth))) 0.3d0)))))))

(fiveam:test touch-yaw.method-removes-yaw-and-translation
  "With the realistic sensor and a 2–4° yaw error, exact-both-sides+yaw
leaves the bottom-wing within 0.5 mm and 0.5° of the truth, while
exact-both-sides alone keeps the whole yaw error."
  (with-timeout-and-leak-check (90)
    (let ((with (touch-trial :scenario :bottom-wing-bare :method :exact-both-sides+yaw
                             :sensor :realistic :seed 11 :yaw-deg 4d0 :shapes :hulls))
          (without (touch-trial :scenario :bottom-wing-bare :method :exact-both-sides
                                :sensor :realistic :seed 11 :yaw-deg 4d0 :shapes :hulls)))
      (fiveam:is (null (getf with :missed)))
      (fiveam:is (<= 2d0 (abs (getf with :before-yaw-deg)) 4d0))
      (fiveam:is (< (abs (getf with :error-yaw-deg)) 0.5d0))
      (fiveam:is (< (abs (getf with :error-x-mm)) 0.5d0))
      (fiveam:is (< (abs (getf with :error-y-mm)) 0.5d0))
      (fiveam:is (approx= (getf without :before-yaw-deg) (getf without :error-yaw-deg) 1d-6)))))

(fiveam:test touch.holder-with-chassis-held
  "Thesis test (2): the chassis in the gripper touches the horizontal holder
from the front and the left (exact, both sides, ideal sensor): the
holder's believed x-y ends within 0.5 mm of the truth from 25 mm off."
  (with-timeout-and-leak-check (60)
    (let ((r (touch-trial :scenario :holder-with-chassis :method :exact-both-sides :sensor :ideal
                          :seed 2 :offset '(-0.02d0 . 0.015d0) :shapes :primitives)))
      (fiveam:is (null (getf r :missed)))
      (fiveam:is (approx= 20d0 (getf r :before-x-mm) 1d-6))
      (fiveam:is (< (abs (getf r :error-x-mm)) 0.5d0))
      (fiveam:is (< (abs (getf r :error-y-mm)) 0.5d0)))))

(fiveam:test touch.pseudo-raycast-biased-on-hulls
  "On hull-shaped parts (margins outside, as the thesis' meshes) the thesis'
pseudo ray cast leaves a millimetre-scale bias that the exact estimate does
not (ideal sensor, bare fingertips on the bottom-wing from the front; the true
part has nominal surfaces)."
  (with-timeout-and-leak-check (60)
    (flet ((run (method)
             (abs (getf (touch-trial :scenario :bottom-wing-bare :method method :sensor :ideal
                                     :seed 7 :offset '(0.021d0 . 0.012d0) :shapes :hulls)
                        :error-x-mm))))
      (let ((thesis (run :thesis)) (exact (run :exact)))
        (fiveam:is (> thesis 0.5d0))
        (fiveam:is (< exact 0.4d0))
        (fiveam:is (> thesis (+ exact 0.3d0)))))))

(fiveam:test scene.shapes-hulls-and-meshes
  "*SCENE-SHAPES* :HULLS turns every box and cylinder into a hull; :MESHES
gives the chassis and the bolt their STL meshes (convex hulls), bottom
centre at the part frame, and a belief holding the whole scene builds."
  (let ((hulls (let ((*scene-shapes* :hulls)) (load-scene))))
    (labels ((leaves (shape)
               (if (eq (first shape) :compound)
                   (loop for c in (rest shape) append (leaves (second c)))
                   (list (first shape)))))
      (fiveam:is (every (lambda (o) (every (lambda (k) (member k '(:hull :mesh)))
                                           (leaves (getf o :shape))))
                        (scene-objects hulls)))))
  (let ((scene (let ((*scene-shapes* :meshes)) (load-scene))))
    (fiveam:is (eq :mesh (first (second (second (getf (scene-object scene :chassis) :shape))))))
    (fiveam:is (eq :mesh (first (second (second (getf (scene-object scene :bolt) :shape))))))
    (assembly.belief:with-belief-state (b)
      (let ((assembly.belief:*belief* b))
        (dolist (o (scene-objects scene))
          (assembly.belief:add-object (getf o :name) (getf o :type) (getf o :shape) (getf o :pose)))
        (multiple-value-bind (lo hi) (assembly.belief:object-aabb :chassis)
          ;; 072-b is 120 x 182 x 59 mm; the chassis is turned 90° on its holder
          (fiveam:is (approx= 0.182d0 (- (x hi) (x lo)) 0.004d0))
          (fiveam:is (approx= 0.120d0 (- (y hi) (y lo)) 0.004d0))
          (fiveam:is (approx= 0.02d0 (z lo) 0.002d0)))))))

(fiveam:test airplane.underbody-over-both-pins
  "Fig. 4.2 step 3: with the chassis on its holder and the bottom-wing and
the rear-wing seated on it, the seated underbody's two sockets stand over
the bottom-wing's pin and the rear-wing's pin (centres within 0.1 mm), and
the rear-wing's hole over the chassis' rear pin."
  (let* ((scene (load-scene))
         (holder (getf (scene-object scene :horizontal-holder) :pose))
         (chassis (step-goal-pose (scene-step scene :chassis-on-holder) holder))
         (wing (step-goal-pose (scene-step scene :bottom-wing-on-chassis) chassis))
         (rear (step-goal-pose (scene-step scene :rear-wing-on-chassis) chassis))
         (under (step-goal-pose (scene-step scene :underbody-on-bottom-wing) wing)))
    (labels ((children (name kind)
               ;; compound children of KIND, as world points for the part at POSE
               (remove kind (rest (getf (scene-object scene name) :shape))
                       :key (lambda (c) (first (second c))) :test-not #'eq))
             (at (pose child) (origin (transform-pose (pose->transform pose) (first child))))
             (xy= (a b) (and (< (abs (- (x a) (x b))) 1d-4) (< (abs (- (y a) (y b))) 1d-4)))
             (socket-centre (walls pose)
               ;; a socket is four walls: its centre is their mean
               (let ((ps (mapcar (lambda (w) (at pose w)) walls)))
                 (make-3d-vector (/ (reduce #'+ ps :key #'x) 4) (/ (reduce #'+ ps :key #'y) 4) 0))))
      (let* ((wing-pin (at wing (first (children :bottom-wing :cylinder))))
             (rear-pin (at rear (first (children :rear-wing :cylinder))))
             (chassis-pins (mapcar (lambda (c) (at chassis c)) (children :chassis :cylinder)))
             ;; the underbody's first eight boxes are its two sockets' walls
             (walls (children :underbody :box))
             (front (socket-centre (subseq walls 0 4) under))
             (back (socket-centre (subseq walls 4 8) under)))
        (fiveam:is (xy= front wing-pin))
        (fiveam:is (xy= back rear-pin))
        (fiveam:is (> (abs (- (x front) (x back))) 0.05d0))
        ;; the rear-wing sits on a chassis pin of its own, beside the wing's
        (fiveam:is (= 2 (length chassis-pins)))
        (fiveam:is (some (lambda (p) (< (abs (- (x p) (+ (x (origin rear)) 0.0045d0))) 1d-4))
                         chassis-pins))))))
