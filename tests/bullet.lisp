;;;; Tests of assembly.bullet: the shim, handles, dynamics, constraints with
;;;; joint feedback, queries against analytic truth, lifecycle and memory,
;;;; mesh loading (hand-written files in tests/data/meshes/ and the YCB 072
;;;; airplane meshes in data/ycb/, CC BY 4.0, fetched by scripts/setup).

(defpackage #:assembly.tests.bullet
  (:use #:cl #:assembly.bullet)
  (:import-from #:assembly.transforms
                #:make-3d-vector #:make-pose #:make-identity-rotation #:rpy->quaternion
                #:axis-angle->quaternion #:origin #:orientation #:x #:y #:z
                #:v- #:v+ #:v* #:v-norm #:v-dist #:angle-between-quaternions)
  (:import-from #:fiveam #:def-suite #:in-suite #:test #:is #:is-true #:is-false #:signals)
  (:import-from #:assembly.core #:invalid-argument)
  (:import-from #:assembly.tests #:approx=))

(in-package #:assembly.tests.bullet)

(def-suite bullet :in assembly.tests:all :description "The Bullet layer.")
(in-suite bullet)

;;; Helpers

(defun v (x y z) (make-3d-vector x y z))
(defun p (x y z &optional (q (make-identity-rotation))) (make-pose (v x y z) q))
(defun nan () (sb-kernel:make-double-float -524288 0))
(defun v~ (a b &optional (tol 1d-9)) (<= (v-dist a b) tol))

(defun repo-file (relative)
  (merge-pathnames relative (asdf:system-source-directory "assembly/bullet")))

(defun counts (w) (multiple-value-list (world-object-counts w)))

;;; Shapes

(test shapes.primitive-dimensions-and-margins
  (with-world (w)
    (let ((box (make-box-shape w 0.2d0 0.4d0 1d0))
          (big (make-box-shape w 1d0 1d0 1d0))
          (sphere (make-sphere-shape w 0.05d0))
          (cyl (make-cylinder-shape w 0.1d0 0.6d0))
          (cap (make-capsule-shape w 0.05d0 0.3d0)))
      (is (every #'approx= '(0.2d0 0.4d0 1d0) (shape-dimensions box)))
      (is (eq :box (shape-kind box)))
      ;; Bullet's safe margin: min(0.04, a tenth of the smallest half extent)
      (is (approx= 0.01d0 (shape-margin box) 1d-12))
      (is (approx= 0.04d0 (shape-margin big) 1d-12))
      (is (approx= 0.05d0 (first (shape-dimensions sphere))))
      (is (approx= 0.05d0 (shape-margin sphere)) "a sphere's margin is its radius")
      (setf (shape-margin sphere) 0.001d0)
      (is (approx= 0.05d0 (shape-margin sphere)) "and cannot be changed")
      (is (every #'approx= '(0.1d0 0.6d0) (shape-dimensions cyl)))
      (is (every #'approx= '(0.05d0 0.3d0) (shape-dimensions cap)))
      (setf (shape-margin box) 0.002d0)
      (is (approx= 0.002d0 (shape-margin box)))
      (is (every #'approx= '(0.2d0 0.4d0 1d0) (shape-dimensions box))
          "a box keeps its nominal size when its margin changes")
      ;; a margin larger than a half extent is refused and changes nothing
      (signals bullet-error (setf (shape-margin box) 0.15d0))
      (is (approx= 0.002d0 (shape-margin box)))
      (signals invalid-argument (make-box-shape w 0 1 1))
      (signals invalid-argument (make-sphere-shape w -1)))))

(test shapes.hull-is-optimised
  (with-world (w)
    (let* ((corners (loop for i below 8
                          collect (list (if (logbitp 0 i) 0.1d0 -0.1d0)
                                        (if (logbitp 1 i) 0.1d0 -0.1d0)
                                        (if (logbitp 2 i) 0.1d0 -0.1d0))))
           (inside (loop for k below 50
                         collect (list (* 0.001d0 (- k 25)) (* 0.0015d0 (- 25 k)) 0.0d0)))
           (hull (make-convex-hull-shape w (append inside corners)))
           (raw (make-convex-hull-shape w (append inside corners) :optimize nil :margin 0.01d0)))
      (is (= 8 (shape-hull-point-count hull)) "only the corners survive optimisation")
      (is (= 58 (shape-hull-point-count raw)))
      (is (approx= 0.04d0 (shape-margin hull)))
      (is (approx= 0.01d0 (shape-margin raw)))
      (is (every (lambda (q) (every (lambda (c) (approx= 0.1d0 (abs c) 1d-12)) (list (x q) (y q) (z q))))
                 (shape-hull-points hull)))
      (setf (shape-margin hull) 0d0)
      (multiple-value-bind (lo hi) (shape-local-aabb hull)
        (is (v~ lo (v -0.1d0 -0.1d0 -0.1d0) 1d-9) "AABB refreshed after a margin change")
        (is (v~ hi (v 0.1d0 0.1d0 0.1d0) 1d-9))))))

(test shapes.compound-children
  (with-world (w)
    (let* ((a (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (b (make-sphere-shape w 0.05d0))
           (c (make-compound-shape w (list (list (p 0.3d0 0 0) a) (list (p -0.3d0 0 0) b)))))
      (is (eq :compound (shape-kind c)))
      (is (= 2 (length (compound-children c))))
      (is (eq a (second (first (compound-children c)))))
      (multiple-value-bind (lo hi) (shape-local-aabb c)
        (is (approx= -0.35d0 (x lo) 1d-3))
        (is (approx= 0.35d0 (x hi) 1d-3)))
      (signals bullet-error (destroy-shape a) "a child in use cannot be destroyed")
      (is-true (alive-p a))
      (signals bullet-error (add-compound-child c c (p 0 0 0)) "no cycles")
      (destroy-shape c)
      (destroy-shape a)
      (is-false (alive-p a)))))

;;; Bodies

(test bodies.pose-round-trip
  (with-world (w)
    (let* ((s (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (b (make-body w s :kind :kinematic))
           (buf (make-array 7 :element-type 'double-float))
           (state (sb-ext:seed-random-state 42)))
      (dotimes (i 200)
        (let* ((q (rpy->quaternion (- (random 6.2d0 state) 3.1d0) (- (random 3d0 state) 1.5d0)
                                   (- (random 6.2d0 state) 3.1d0)))
               (pose (p (- (random 2d0 state) 1) (random 1d0 state) (- (random 3d0 state)) q)))
          (setf (body-pose b) pose)
          (let ((back (body-pose b)))
            (is (v~ (origin back) (origin pose) 1d-12))
            (is (< (angle-between-quaternions (orientation back) (orientation pose)) 1d-7)))))
      (set-body-pose-values b 1 2 3 0 0 0 2)
      (body-pose-into b buf)
      (is (every #'approx= '(1d0 2d0 3d0 0d0 0d0 0d0 1d0) (coerce buf 'list)))
      (is (every #'approx= '(1d0 2d0 3d0 0d0 0d0 0d0 1d0)
                 (multiple-value-list (body-pose-values b)))))))

(test bodies.aabb-and-properties
  (with-world (w)
    (let* ((s (make-box-shape w 0.2d0 0.4d0 0.6d0))
           (b (make-body w s :pose (p 1 2 3) :friction 0.7d0 :restitution 0.1d0))
           (d (make-body w s :kind :dynamic :mass 2 :pose (p 0 0 5) :collides nil)))
      (multiple-value-bind (lo hi) (body-aabb b)
        (is (v~ lo (v 0.9d0 1.8d0 2.7d0) 1d-9) "box AABB is the nominal box")
        (is (v~ hi (v 1.1d0 2.2d0 3.3d0) 1d-9)))
      (is (approx= 0.7d0 (body-friction b)))
      (is (approx= 0.1d0 (body-restitution b)))
      (is (approx= 0d0 (body-mass b)))
      (is (approx= 2d0 (body-mass d)))
      (is (eq d (find-body w (body-id d))))
      (is (equal '(0 0) (multiple-value-list (body-collision-filter d))))
      (signals invalid-argument (make-body w s :kind :dynamic))
      (signals invalid-argument (make-body w s :kind :flying)))))

;;; Dynamics

(test dynamics.box-falls-and-rests-on-ground
  (with-world (w)
    (let* ((ground (make-body w (make-box-shape w 2 2 0.2d0) :pose (p 0 0 -0.1d0)))
           (box (make-body w (make-box-shape w 0.1d0 0.1d0 0.1d0) :kind :dynamic :mass 0.5d0
                             :pose (p 0 0 0.5d0))))
      (declare (ignore ground))
      (step-world w 0.2d0 :substeps 200)
      (is (< (z (origin (body-pose box))) 0.4d0) "it falls")
      (step-world w 1.3d0 :substeps 1300)
      (let ((pose (body-pose box)))
        (is (approx= 0.05d0 (z (origin pose)) 1d-3) "rests on the ground top (z = 0)")
        (is (< (v-norm (body-linear-velocity box)) 1d-3))
        (is (> (z (assembly.transforms:rotate (orientation pose) (v 0 0 1))) 0.9999d0)
            "flat on its face")))))

(defun resting-penetration (stiffness)
  "How deep a 1 kg box sinks into the ground at rest with contact STIFFNESS."
  (with-world (w)
    (let ((ground (make-body w (make-box-shape w 2 2 0.2d0) :pose (p 0 0 -0.1d0)))
          (box (make-body w (make-box-shape w 0.1d0 0.1d0 0.1d0) :kind :dynamic :mass 1
                            :pose (p 0 0 0.0501d0))))
      (declare (ignore ground))
      (when stiffness (set-body-contact-stiffness box stiffness 200))
      (step-world w 1d0 :substeps 1000)
      (- 0.05d0 (z (origin (body-pose box)))))))

(test dynamics.soft-contacts
  (let ((rigid (resting-penetration nil))
        (soft (resting-penetration 1d4))
        (back (with-world (w)
                (let ((b (make-body w (make-sphere-shape w 0.1d0) :kind :dynamic :mass 1)))
                  (set-body-contact-stiffness b 1d4)
                  (set-body-contact-stiffness b nil)
                  (alive-p b)))))
    ;; four corner points share the weight: depth ≈ m·g / (4 k)
    (is (approx= (/ 9.81d0 4d4) soft 1d-6) "soft contact sinks ~,4F mm" (* 1d3 soft))
    (is (< (abs rigid) 1d-6) "rigid contact: ~,4F mm" (* 1d3 rigid))
    (is-true back)))

(test dynamics.kinematic-velocity-from-motion
  (with-world (w)
    (let ((k (make-body w (make-box-shape w 0.1d0 0.1d0 0.1d0) :kind :kinematic)))
      (dotimes (i 5)
        (setf (body-pose k) (p (* 0.001d0 (1+ i)) 0 0))
        (step-world w 0.001d0))
      (is (v~ (body-linear-velocity k) (v 1 0 0) 1d-6) "1 mm per 1 ms step is 1 m/s"))))

(test dynamics.gravity-and-step-validation
  (with-world (w :gravity '(0 0 -1))
    (is (v~ (world-gravity w) (v 0 0 -1)))
    (setf (world-gravity w) (v 0 0 -9.81d0))
    (is (v~ (world-gravity w) (v 0 0 -9.81d0)))
    (let ((b (make-body w (make-sphere-shape w 0.1d0) :kind :dynamic :mass 1)))
      (step-world w 0.1d0 :substeps 100)
      ;; semi-implicit Euler: v = g t exactly, z = -g h² n(n+1)/2
      (is (approx= -0.981d0 (z (body-linear-velocity b)) 1d-9))
      (is (approx= (* -9.81d0 1d-6 (/ (* 100 101) 2)) (z (origin (body-pose b))) 1d-9)))
    (signals invalid-argument (step-world w 0))
    (signals invalid-argument (step-world w 0.01d0 :substeps 0))))

;;; Constraints

(test constraints.fixed-hanging-mass-reads-mg
  (with-world (w)
    (let* ((m 2d0)
           (b (make-body w (make-box-shape w 0.1d0 0.1d0 0.1d0) :kind :dynamic :mass m
                           :pose (p 0 0 1)))
           (c (make-fixed-constraint w b nil :frame-b (p 0 0 1)))
           (buf (make-array 12 :element-type 'double-float)))
      (step-world w 0.1d0 :substeps 100)
      (multiple-value-bind (fa ta fb) (constraint-feedback c)
        (is (approx= (* m 9.81d0) (z fa) (* 1d-3 m 9.81d0)) "holds m·g upwards: ~A" fa)
        (is (approx= 0d0 (x fa) 1d-6))
        (is (< (v-norm ta) 1d-6))
        (is (v~ fb (v* fa -1) 1d-6) "the world feels the opposite force"))
      (constraint-feedback-into c buf)
      (is (approx= (* m 9.81d0) (aref buf 2) 2d-2))
      (is (approx= 1d0 (z (origin (body-pose b))) 1d-4) "and does not sag"))))

(test constraints.spring-hanging-mass
  (with-world (w)
    (let* ((m 1d0) (k 2000d0)
           (b (make-body w (make-sphere-shape w 0.05d0) :kind :dynamic :mass m :pose (p 0 0 1)))
           (c (make-spring-constraint w b nil :frame-b (p 0 0 1)
                                              :stiffness (list k k k 0 0 0)
                                              :damping (list 40 40 40 0 0 0)
                                              :lower '(1 1 1 0 0 0) :upper '(-1 -1 -1 0 0 0))))
      (is (eq :spring (constraint-kind c)))
      (step-world w 2d0 :substeps 2000)
      (is (approx= (- 1d0 (/ (* m 9.81d0) k)) (z (origin (body-pose b))) 2d-4)
          "sags by m·g/k: z = ~F" (z (origin (body-pose b))))
      (multiple-value-bind (fa ta) (constraint-feedback c)
        (is (approx= (* m 9.81d0) (z fa) 0.05d0) "the spring carries m·g: ~A" fa)
        (is (< (v-norm ta) 1d-3)))
      (destroy-constraint c)
      (is-false (alive-p c))
      (signals destroyed-handle (constraint-feedback c))
      (step-world w 0.1d0 :substeps 100)
      (is (< (z (origin (body-pose b))) 0.96d0) "without the spring it falls"))))

(test constraints.spring-between-two-bodies
  (with-world (w :gravity '(0 0 0))
    (let* ((a (make-body w (make-sphere-shape w 0.05d0) :kind :dynamic :mass 1 :pose (p 0 0 0)))
           (b (make-body w (make-sphere-shape w 0.05d0) :kind :dynamic :mass 1 :pose (p 0.5d0 0 0)))
           (c (make-spring-constraint w a b :frame-a (p 0.25d0 0 0) :frame-b (p -0.25d0 0 0)
                                            :stiffness (list 100 100 100 10 10 10)
                                            :damping 1)))
      ;; pull B away; the spring pulls back along x on both bodies
      (setf (body-linear-velocity b) (v 0.5d0 0 0))
      (step-world w 0.02d0 :substeps 20)
      (multiple-value-bind (fa ta fb) (constraint-feedback c)
        (declare (ignore ta))
        (is (> (x fa) 0) "A is pulled towards B: ~A" fa)
        (is (v~ fb (v* fa -1) 1d-6) "equal and opposite"))
      (destroy-body a)
      (is-false (alive-p c) "destroying a body destroys its constraints")
      (is (equal '(2 1 0) (counts w))))))

;;; Queries

(test queries.contact-test-box-box
  (with-world (w)
    (let* ((s (make-box-shape w 0.2d0 0.2d0 0.2d0))
           (a (make-body w s :pose (p 0 0 0)))
           (b (make-body w s :pose (p 0.19d0 0 0)))
           (pts (contact-test w a b)))
      (is (plusp (length pts)))
      (dolist (cp pts)
        (is (approx= -0.01d0 (contact-distance cp) 1d-6) "penetration 1 cm: ~A" cp)
        (is (v~ (contact-normal cp) (v -1 0 0) 1d-6) "normal on B towards A")
        (is (v~ (contact-point-a cp)
                (v+ (contact-point-b cp) (v* (contact-normal cp) (contact-distance cp))) 1d-9))
        (is (approx= 0.09d0 (x (contact-point-b cp)) 1d-6) "B's face"))
      (setf (body-pose b) (p 0.5d0 0 0))
      (is (null (contact-test w a b)))
      ;; a positive threshold reports the gap of separated shapes
      (setf (body-pose b) (p 0.21d0 0 0))
      (let ((near (contact-test w a b :threshold 0.05d0)))
        (is (plusp (length near)))
        (is (every (lambda (cp) (approx= 0.01d0 (contact-distance cp) 1d-6)) near))))))

(test queries.world-contact-test-and-pair-filter
  (with-world (w)
    (let* ((s (make-box-shape w 0.2d0 0.2d0 0.2d0))
           (a (make-body w s :kind :dynamic :mass 1 :pose (p 0 0 0) :user-data :probe))
           (b (make-body w s :pose (p 0.19d0 0 0) :user-data :right))
           (c (make-body w s :pose (p -0.19d0 0 0) :user-data :left))
           (others (remove-duplicates (mapcar #'contact-body-b (world-contact-test w a)))))
      (is (null (set-exclusive-or others (list b c))))
      (set-pair-collision a c nil)
      (is (equal (list b) (remove-duplicates (mapcar #'contact-body-b (world-contact-test w a)))))
      (is (plusp (length (contact-test w a c))) "an explicit pair test still measures")
      (set-pair-collision a c t)
      (is (= 2 (length (remove-duplicates (mapcar #'contact-body-b (world-contact-test w a)))))))))

(defun exact-and-bullet (w a b)
  (values (contact-distance (closest-points w a b :geometry :exact))
          (contact-distance (closest-points w a b :geometry :bullet))))

(test queries.closest-points-analytic
  (with-world (w)
    (let* ((s1 (make-sphere-shape w 0.1d0)) (s2 (make-sphere-shape w 0.05d0))
           (a (make-body w s1 :pose (p 0 0 0)))
           (b (make-body w s2 :pose (p 0.3d0 0.4d0 0))))
      ;; spheres: |c1 - c2| - r1 - r2, points on the surfaces
      (let ((cp (closest-points w a b)))
        (is (approx= 0.35d0 (contact-distance cp) 1d-9))
        (is (v~ (contact-point-a cp) (v 0.06d0 0.08d0 0) 1d-9))
        (is (v~ (contact-point-b cp) (v 0.27d0 0.36d0 0) 1d-9))
        (is (v~ (contact-normal cp) (v -0.6d0 -0.8d0 0) 1d-9)))
      ;; penetrating spheres: EPA gives the negative depth
      (setf (body-pose b) (p 0.13d0 0 0))
      (is (approx= -0.02d0 (contact-distance (closest-points w a b)) 1d-6))
      (setf (body-pose b) (p 3 0 0))
      (is (null (closest-points w a b :max-distance 1)))
      (is (approx= 2.85d0 (contact-distance (closest-points w a b :max-distance 3)) 1d-9)))))

(test queries.closest-points-margins
  (with-world (w)
    (let* ((box (make-box-shape w 0.2d0 0.2d0 0.2d0))   ; margin 0.01 inside
           (corners (loop for i below 8
                          collect (v (if (logbitp 0 i) 0.1d0 -0.1d0) (if (logbitp 1 i) 0.1d0 -0.1d0)
                                     (if (logbitp 2 i) 0.1d0 -0.1d0))))
           (hull (make-convex-hull-shape w corners))     ; margin 0.04 outside
           (target (make-body w box :pose (p 0.5d0 0 0)))
           (probe (make-body w box :pose (p 0 0 0))))
      ;; face to face: boxes are exact either way
      (multiple-value-bind (exact bullet) (exact-and-bullet w probe target)
        (is (approx= 0.3d0 exact 1d-9))
        (is (approx= 0.3d0 bullet 1d-9)))
      ;; an edge towards a face: Bullet's box has margin-rounded edges
      (setf (body-pose probe) (p 0 0 0 (axis-angle->quaternion (v 0 0 1) (/ pi 4))))
      (multiple-value-bind (exact bullet) (exact-and-bullet w probe target)
        (is (approx= (- 0.4d0 (* 0.1d0 (sqrt 2d0))) exact 1d-9) "exact: ~F" exact)
        (is (approx= (+ exact (* 0.01d0 (- (sqrt 2d0) 1))) bullet 1d-7)
            "bullet rounds the edge by margin·(√2-1): ~F" bullet))
      ;; a hull grows by its margin in Bullet's geometry
      (let ((h (make-body w hull :pose (p 0 0 0))))
        (multiple-value-bind (exact bullet) (exact-and-bullet w h target)
          (is (approx= 0.3d0 exact 1d-9))
          (is (approx= (- 0.3d0 0.04d0) bullet 1d-9)))
        (let ((tilted (p 0 0 0 (rpy->quaternion 0.3d0 -0.2d0 0.5d0))))
          (setf (body-pose h) tilted (body-pose probe) tilted)
          (multiple-value-bind (hull-exact) (exact-and-bullet w h target)
            (is (approx= hull-exact (exact-and-bullet w probe target) 1d-9)
                "hull of a box's corners = that box, exactly"))))
      ;; world-free convex distance agrees with the body query
      (multiple-value-bind (d pa pb n)
          (convex-distance hull (p 0 0 0) box (p 0.5d0 0 0) :geometry :exact)
        (is (approx= 0.3d0 d 1d-9))
        (is (approx= 0.1d0 (x pa) 1d-9))
        (is (approx= 0.4d0 (x pb) 1d-9))
        (is (v~ n (v -1 0 0) 1d-9)))
      (is (approx= 0.26d0 (convex-distance hull (p 0 0 0) box (p 0.5d0 0 0)) 1d-9))
      ;; a compound and a triangle mesh, world-free
      (let ((pair (make-compound-shape w (list (list (p 0 0 0.3d0) box) (list (p 0 0 -0.3d0) hull))))
            (floor-mesh (make-triangle-mesh-shape w '((-1 -1 0) (1 -1 0) (1 1 0) (-1 1 0))
                                                  '((0 1 2) (0 2 3)))))
        (is (approx= (- 1d0 0.3d0 0.1d0)
                     (convex-distance pair (p 0 0 1) floor-mesh (p 0 0 0) :geometry :exact) 1d-9))))))

(test queries.closest-points-compound-and-mesh
  (with-world (w)
    (let* ((cube (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (u (make-compound-shape w (list (list (p -0.3d0 0 0) cube) (list (p 0.3d0 0 0) cube))))
           (target (make-body w u))
           (ball (make-body w (make-sphere-shape w 0.02d0) :pose (p 0.3d0 0 0.2d0)))
           (floor-mesh (make-triangle-mesh-shape w '((-1 -1 0) (1 -1 0) (1 1 0) (-1 1 0))
                                                 '((0 1 2) (0 2 3))))
           (floor (make-body w floor-mesh :pose (p 0 0 -0.5d0))))
      (is (approx= (- 0.2d0 0.05d0 0.02d0) (contact-distance (closest-points w ball target)) 1d-9)
          "the nearer child counts")
      (setf (body-pose ball) (p 0 0 0))
      (is (approx= (- 0.3d0 0.05d0 0.02d0) (contact-distance (closest-points w ball target)) 1d-9)
          "the gap of a concave compound")
      (is (approx= 0.48d0 (contact-distance (closest-points w ball floor :geometry :exact)) 1d-9))
      (is (approx= (- 0.5d0 0.05d0) (contact-distance (closest-points w target floor :geometry :exact))
                   1d-9))
      (signals bullet-error (make-body w floor-mesh :kind :dynamic :mass 1)))))

(test queries.convex-sweep-and-ray
  (with-world (w)
    (let* ((box (make-body w (make-box-shape w 0.2d0 0.2d0 0.2d0)))
           (ball (make-sphere-shape w 0.1d0)))
      (multiple-value-bind (hit fraction point normal body)
          (convex-sweep w ball (p -1 0 0) (p 1 0 0))
        (is-true hit)
        (is (approx= 0.4d0 fraction 1d-3) "centre stops at x = -0.2: ~F" fraction)
        (is (approx= -0.1d0 (x point) 1d-3))
        (is (v~ normal (v -1 0 0) 1d-6))
        (is (eq box body)))
      (is-false (convex-sweep w ball (p -1 1 0) (p 1 1 0)))
      (is-false (convex-sweep w ball (p -1 0 0) (p 1 0 0) :skip box))
      (is-true (convex-sweep w ball (p -1 0 0) (p 1 0 0) :target box))
      (multiple-value-bind (hit fraction point normal body) (ray-test w (v 0 0 1) (v 0 0 -1))
        (is-true hit)
        (is (approx= 0.45d0 fraction 1d-9))
        (is (v~ point (v 0 0 0.1d0) 1d-9))
        (is (v~ normal (v 0 0 1) 1d-9))
        (is (eq box body)))
      (is-false (ray-test w (v 0 1 1) (v 0 1 -1))))))

;;; Lifecycle, bad input, memory

(test lifecycle.use-after-destroy
  (let* ((w (make-world))
         (s (make-box-shape w 0.1d0 0.1d0 0.1d0))
         (b (make-body w s))
         (b2 (make-body w s :pose (p 1 0 0))))
    (destroy-body b)
    (is-false (alive-p b))
    (signals destroyed-handle (body-pose b))
    (signals destroyed-handle (setf (body-pose b) (p 0 0 0)))
    (is (null (destroy-body b)) "destroying twice is harmless")
    (signals bullet-error (destroy-shape s) "still used by b2")
    (destroy-world w)
    (dolist (h (list w s b2))
      (is-false (alive-p h)))
    (signals destroyed-handle (body-pose b2))
    (signals destroyed-handle (shape-margin s))
    (signals destroyed-handle (step-world w 0.01d0))
    (signals destroyed-handle (make-box-shape w 1 1 1))
    (signals destroyed-handle (contact-test w b2 b2))
    (is (null (destroy-world w)))))

(test lifecycle.non-finite-input-rejected
  (with-world (w)
    (let* ((s (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (b (make-body w s :kind :dynamic :mass 1 :pose (p 0 0 1)))
           (before (counts w))
           (inf sb-ext:double-float-positive-infinity))
      (signals assembly.core:non-finite-value (make-box-shape w (nan) 1 1))
      (signals assembly.core:non-finite-value (make-sphere-shape w inf))
      (signals assembly.core:non-finite-value (make-convex-hull-shape w (list (list 0 0 (nan)))))
      (signals assembly.core:non-finite-value (make-body w s :kind :dynamic :mass (nan)))
      (signals assembly.core:non-finite-value (set-body-pose-values b 0 0 (nan) 0 0 0 1))
      (signals assembly.core:non-finite-value (setf (body-linear-velocity b) (list inf 0 0)))
      (signals assembly.core:non-finite-value (apply-force b (list 0 (nan) 0)))
      (signals assembly.core:non-finite-value (step-world w (nan)))
      (signals assembly.core:non-finite-value (setf (world-gravity w) (list 0 0 (nan))))
      (signals assembly.core:non-finite-value (setf (shape-margin s) inf))
      (signals assembly.core:non-finite-value (ray-test w (list 0 0 (nan)) (v 0 0 0)))
      (is (equal before (counts w)) "nothing was created")
      (is (v~ (origin (body-pose b)) (v 0 0 1)) "nothing moved")
      (is (v~ (world-gravity w) (v 0 0 -9.81d0))))))

(test lifecycle.failed-call-changes-nothing
  (with-world (w)
    (let* ((s (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (mesh (make-triangle-mesh-shape w '((0 0 0) (1 0 0) (0 1 0)) '((0 1 2))))
           (before (counts w)))
      (signals bullet-error (make-body w mesh :kind :dynamic :mass 1))
      (signals invalid-argument (make-triangle-mesh-shape w '((0 0 0) (1 0 0) (0 1 0)) '((0 1 3))))
      (with-world (other)
        (let ((foreign (make-sphere-shape other 1)))
          (signals bullet-error
            (make-compound-shape w (list (list (p 0 0 0) s) (list (p 0 0 0) foreign))))))
      (signals bullet-error (make-box-shape w 1 1 1 :margin 0.9d0))
      (signals bullet-error (convex-distance mesh (p 0 0 0) mesh (p 0 0 1)))
      (is (equal before (counts w)) "~A after failures, ~A before" (counts w) before)
      (let ((e (handler-case (make-body w mesh :kind :dynamic :mass 1) (bullet-error (e) e))))
        (is (eq 'make-body (bullet-error-operation e)))
        (is (= -1 (bullet-error-status e)))
        (is (search "triangle mesh" (bullet-error-message e)) "~A" e)))))

(test lifecycle.worlds-in-parallel-threads
  ;; one world per thread; the shim's last-error message is per thread
  (assembly.tests:with-timeout-and-leak-check (30)
    (flet ((worker (fail)
             (lambda ()
               (with-world (w)
                 (let ((b (make-body w (make-sphere-shape w 0.1d0) :kind :dynamic :mass 1))
                       (mesh (make-triangle-mesh-shape w '((0 0 0) (1 0 0) (0 1 0)) '((0 1 2))))
                       (messages '()))
                   (dotimes (i 300)
                     (step-world w 0.001d0)
                     (handler-case (funcall fail w mesh)
                       (bullet-error (e) (push (bullet-error-message e) messages))))
                   (list (z (origin (body-pose b))) (remove-duplicates messages :test #'string=)))))))
      (let* ((threads
               (list (bt:make-thread (worker (lambda (w mesh) (declare (ignore mesh))
                                               (make-box-shape w 0.1d0 0.1d0 0.1d0 :margin 0.09d0)))
                                     :name "bullet test world 1")
                     (bt:make-thread (worker (lambda (w mesh)
                                               (make-body w mesh :kind :dynamic :mass 1)))
                                     :name "bullet test world 2")))
             (results (mapcar #'bt:join-thread threads)))
        (loop for (z messages) in results
              for expected in '("margin exceeds" "triangle mesh")
              do (is (approx= z (* -9.81d0 1d-6 (/ (* 300 301) 2)) 1d-9) "each world fell on its own")
                 (is (= 1 (length messages)) "only its own failure: ~S" messages)
                 (is (search expected (first messages)) "~S in ~S" expected messages))))))

(defun resident-bytes ()
  (with-open-file (in "/proc/self/statm")
    (read in)
    (* 4096 (read in))))

(defun world-cycle ()
  (with-world (w)
    (let* ((box (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (hull (make-convex-hull-shape w '((0 0 0) (0.1d0 0 0) (0 0.1d0 0) (0 0 0.1d0))))
           (ground (make-body w box))
           (d (make-body w hull :kind :dynamic :mass 1 :pose (p 0 0 0.2d0))))
      (make-spring-constraint w d ground :stiffness 100)
      (step-world w 0.001d0)
      (closest-points w d ground))))

(test lifecycle.create-destroy-cycles-do-not-grow-memory
  (dotimes (i 1000) (world-cycle))
  (sb-ext:gc :full t)
  (let ((before (resident-bytes)))
    (dotimes (i 10000) (world-cycle))
    (sb-ext:gc :full t)
    (let ((growth (- (resident-bytes) before)))
      (is (< growth (* 4 1024 1024)) "resident memory grew by ~,1F MB over 10k cycles"
          (/ growth 1048576d0)))))

(defun abandon-worlds (n)
  (dotimes (i n)
    (let ((w (make-world)))
      (make-body w (make-sphere-shape w 1)))))

(test lifecycle.finalizer-queues-forgotten-worlds
  (free-orphaned-worlds)
  (abandon-worlds 20)
  (sb-ext:gc :full t)
  ;; run the finalizers here, in the test thread (they only queue pointers)
  (sb-kernel:run-pending-finalizers)
  (is (plusp (free-orphaned-worlds)) "forgotten worlds are freed from a Lisp thread"))

;;; Meshes

(test meshes.hand-written-files
  (let ((cube (read-mesh (repo-file "tests/data/meshes/cube-ascii.stl")))
        (half (read-mesh (repo-file "tests/data/meshes/cube-ascii.stl") :scale 0.5d0))
        (obj (read-mesh (repo-file "tests/data/meshes/cube-quads.obj")))
        (tetra (read-mesh (repo-file "tests/data/meshes/tetra-negative.obj")))
        (bin (read-mesh (repo-file "tests/data/meshes/tetra-binary-solid-header.stl"))))
    (is (= 8 (mesh-vertex-count cube)) "welded: 36 facet corners, 8 vertices")
    (is (= 12 (mesh-triangle-count cube)))
    (is (v~ (nth-value 1 (mesh-bounds half)) (v 0.5d0 0.5d0 0.5d0)))
    (is (= 8 (mesh-vertex-count obj)))
    (is (= 12 (mesh-triangle-count obj)) "quads fanned into triangles")
    (is (= 4 (mesh-vertex-count tetra)))
    (is (= 4 (mesh-triangle-count tetra)))
    (is (= 4 (mesh-triangle-count bin)) "binary despite a header starting with solid")
    (is (v~ (nth-value 1 (mesh-bounds bin)) (v 2 2 2)))
    (with-world (w)
      (let* ((hull (make-mesh-shape w cube :as :hull :margin 0))
             (body (make-body w hull))
             (ball (make-body w (make-sphere-shape w 0.1d0) :pose (p 0.5d0 0.5d0 1.5d0))))
        (is (= 8 (shape-hull-point-count hull)))
        (is (approx= 0.4d0 (contact-distance (closest-points w ball body :geometry :exact)) 1d-9))))))

(test meshes.malformed-files
  (let ((cases (with-open-file (in (repo-file "tests/data/bullet-malformed-meshes.sexp"))
                 (read in))))
    (is (<= 10 (length cases)))
    (loop for (name reason) in cases
          for path = (repo-file (concatenate 'string "tests/data/meshes/" name))
          do (let ((c (handler-case (progn (read-mesh path) nil)
                        (mesh-error (e) e))))
               (is (typep c 'mesh-error) "~A should be refused" name)
               (when c
                 (is (search name (namestring (mesh-error-file c))) "the error names ~A" name)
                 (is (search reason (mesh-error-reason c))
                     "~A: reason ~S lacks ~S" name (mesh-error-reason c) reason))))))

(defparameter *ycb* '("a" "b" "c" "d" "e"))

(defun ycb-path (letter)
  (repo-file (format nil "data/ycb/072-~A_toy_airplane.stl" letter)))

(test meshes.ycb-airplane-hulls
  (dolist (letter *ycb*)
    (let ((path (ycb-path letter)))
      (is-true (probe-file path) "~A missing: run scripts/setup" path)
      (when (probe-file path)
        (let ((mesh (read-mesh path)))
          (is (<= 16000 (mesh-triangle-count mesh) 16384))
          (is (< 4000 (mesh-vertex-count mesh) 16384) "vertices are welded")
          (multiple-value-bind (lo hi) (mesh-bounds mesh)
            (let ((extent (v- hi lo)))
              (is (< 0.02d0 (max (x extent) (y extent) (z extent)) 0.5d0)
                  "072-~A is a few centimetres to decimetres: metres" letter))
            (with-world (w)
              (let ((hull (make-mesh-shape w mesh :as :hull :margin 0)))
                (is (< 20 (shape-hull-point-count hull) 2000) "optimised hull")
                (multiple-value-bind (hlo hhi) (shape-local-aabb hull)
                  ;; btConvexHullComputer merges points within a few µm of a
                  ;; face (3 µm on 072-d)
                  (is (v~ hlo lo 1d-5) "the hull spans the mesh: ~A vs ~A" hlo lo)
                  (is (v~ hhi hi 1d-5) "the hull spans the mesh: ~A vs ~A" hhi hi)))
              (let ((tri (make-mesh-shape w mesh :as :trimesh)))
                (is (eq :trimesh (shape-kind tri)))))))))))

(test meshes.ycb-hacd-decomposition
  (dolist (letter *ycb*)
    (let ((path (ycb-path letter))
          (cell (if (member letter '("a" "b") :test #'string=) 0.01d0 0.004d0)))
      (when (probe-file path)
        (let ((mesh (read-mesh path)))
          (with-world (w)
            (multiple-value-bind (compound n)
                (make-mesh-shape w mesh :as :hacd :simplify cell :concavity 0.005d0 :margin 0)
              (is (<= 2 n 400) "072-~A: ~D pieces" letter n)
              (is (= n (length (compound-children compound))))
              (is (every (lambda (c) (eq :hull (shape-kind (second c)))) (compound-children compound)))
              (multiple-value-bind (lo hi) (mesh-bounds mesh)
                (multiple-value-bind (clo chi) (shape-local-aabb compound)
                  (is (v~ clo lo (* 2 cell)) "pieces cover the mesh: ~A vs ~A" clo lo)
                  (is (v~ chi hi (* 2 cell)))))
              ;; sampled mesh vertices lie on or near the union of the pieces
              (let* ((target (make-body w compound))
                     (probe (make-body w (make-sphere-shape w 1d-4)))
                     (vs (mesh-vertices mesh))
                     (worst 0d0))
                (loop for i from 0 below (mesh-vertex-count mesh) by 211
                      do (set-body-pose-values probe (aref vs (* 3 i)) (aref vs (+ 1 (* 3 i)))
                                               (aref vs (+ 2 (* 3 i))) 0 0 0 1)
                         (setf worst (max worst (contact-distance
                                                 (closest-points w probe target :geometry :exact)))))
                (is (< worst (* 2 cell)) "072-~A: worst vertex ~,2F mm from the pieces"
                    letter (* 1000 worst))))))))))
