;;;; scripts/bench bullet [--json FILE] [--iterations N]
;;;;
;;;; Per-call cost of the Bullet layer on the paths the simulator and the
;;;; belief state use: one 1 ms step of a small spring-mounted hand, pose and
;;;; joint-feedback reads, the collision queries on primitives and on the YCB
;;;; airplane hulls, world create/destroy, mesh loading and HACD.  Microseconds
;;;; per call (best of 3 rounds) and bytes consed per call.

(quiet-load "assembly/bullet")

(defpackage #:assembly.bench.bullet
  (:use #:cl #:assembly.bullet)
  (:import-from #:assembly.transforms #:make-3d-vector #:make-pose #:make-identity-rotation
                #:rpy->quaternion))
(in-package #:assembly.bench.bullet)

(defparameter *spec* '((:json :string nil) (:iterations :integer 20000)))

(defvar *sink* nil)

(defun p (x y z &optional (q (make-identity-rotation))) (make-pose (make-3d-vector x y z) q))

(defun measure (thunk n)
  "Call THUNK N times; best-of-3 microseconds per call and bytes per call."
  (let ((best most-positive-double-float) (bytes 0d0))
    (dotimes (round 3)
      (let ((before (sb-ext:get-bytes-consed))
            (start (assembly.core:monotonic-seconds)))
        (dotimes (i n) (setf *sink* (funcall thunk)))
        (let ((us (/ (* 1d6 (- (assembly.core:monotonic-seconds) start)) n)))
          (when (< us best)
            (setf best us
                  bytes (/ (float (- (sb-ext:get-bytes-consed) before) 1d0) n))))))
    (values best bytes)))

(defun ycb (letter)
  (merge-pathnames (format nil "data/ycb/072-~A_toy_airplane.stl" letter)
                   (asdf:system-source-directory "assembly/bullet")))

(defun resident-mb ()
  (with-open-file (in "/proc/self/statm")
    (read in)
    (/ (* 4096 (read in)) 1048576d0)))

(defun cycle ()
  (with-world (w)
    (let* ((box (make-box-shape w 0.1d0 0.1d0 0.1d0))
           (ground (make-body w box))
           (d (make-body w box :kind :dynamic :mass 1 :pose (p 0 0 0.2d0))))
      (make-spring-constraint w d ground :stiffness 100)
      (step-world w 0.001d0))))

(defun main ()
  (let* ((options (assembly.core:parse-command-line
                   (or (assembly.core:script-args) (rest sb-ext:*posix-argv*)) *spec*))
         (n (getf options :iterations))
         (rows '()))
    (flet ((row (name thunk &optional (count n))
             (multiple-value-bind (us bytes) (measure thunk count)
               (push (list name us bytes) rows))))
      ;; the simulator's hot loop: a kinematic wrist, a dynamic hand on a
      ;; 6-DOF spring, a held box on the hand, a static board
      (with-world (w)
        (let* ((box (make-box-shape w 0.05d0 0.05d0 0.05d0))
               (wrist (make-body w box :kind :kinematic :pose (p 0 0 0.3d0) :collides nil))
               (hand (make-body w box :kind :dynamic :mass 0.5d0 :pose (p 0 0 0.3d0)))
               (board (make-body w (make-box-shape w 1 1 0.02d0) :pose (p 0 0 -0.01d0)))
               (spring (make-spring-constraint w hand wrist :stiffness '(5000 5000 5000 50 50 50)
                                                            :damping 20))
               (pose-buf (make-array 7 :element-type 'double-float))
               (wrench-buf (make-array 12 :element-type 'double-float))
               (z 0.3d0))
          (declare (ignore board))
          (row "step-world 1 ms (3 bodies, spring)" (lambda () (step-world w 0.001d0)))
          (row "set-body-pose-values (kinematic)"
               (lambda () (set-body-pose-values wrist 0 0 (decf z 1d-7) 0 0 0 1)))
          (row "(setf body-pose)" (let ((pose (p 0 0 0.29d0)))
                                    (lambda () (setf (body-pose wrist) pose))))
          (row "body-pose-into" (lambda () (body-pose-into hand pose-buf)))
          (row "body-pose (fresh pose)" (lambda () (body-pose hand)))
          (row "constraint-feedback-into" (lambda () (constraint-feedback-into spring wrench-buf)))
          (row "constraint-feedback (values)" (lambda () (constraint-feedback spring)))
          (row "sim tick: pose + step + pose-into + feedback-into"
               (lambda ()
                 (set-body-pose-values wrist 0 0 0.3d0 0 0 0 1)
                 (step-world w 0.001d0)
                 (body-pose-into hand pose-buf)
                 (constraint-feedback-into spring wrench-buf)))))
      ;; queries
      (with-world (w)
        (let* ((box (make-box-shape w 0.1d0 0.1d0 0.1d0))
               (a (make-body w box :pose (p 0 0 0 (rpy->quaternion 0.1d0 0.2d0 0.3d0))))
               (b (make-body w box :pose (p 0.095d0 0 0)))
               (mesh-a (read-mesh (ycb "c"))) (mesh-b (read-mesh (ycb "d")))
               (ha (make-mesh-shape w mesh-a :as :hull))
               (hb (make-mesh-shape w mesh-b :as :hull))
               (raw (make-convex-hull-shape w (mesh-vertices mesh-a) :optimize nil))
               (ba (make-body w ha :pose (p 1 0 0)))
               (bb (make-body w hb :pose (p 1.01d0 0.01d0 0)))
               (braw (make-body w raw :pose (p 3 0 0)))
               (bb2 (make-body w hb :pose (p 3.01d0 0.01d0 0))))
          (row "contact-test box-box" (lambda () (contact-test w a b)))
          (row "closest-points box-box :bullet" (lambda () (closest-points w a b)))
          (row "closest-points box-box :exact" (lambda () (closest-points w a b :geometry :exact)))
          (row "convex-distance box-box :exact"
               (let ((pa (p 0 0 0)) (pb (p 0.3d0 0 0)))
                 (lambda () (convex-distance box pa box pb :geometry :exact))))
          (row "contact-test YCB hull-hull overlapping (optimised)"
               (lambda () (contact-test w ba bb)) (floor n 10))
          (row "contact-test YCB hull-hull overlapping (raw 8k points)"
               (lambda () (contact-test w braw bb2)) (max 10 (floor n 200)))
          ;; separated by 1 mm (exact geometry) along x
          (flet ((place (moving fixed x0)
                   (setf (body-pose moving) (p (+ x0 0.2d0) 0.01d0 0))
                   (let ((d (contact-distance (closest-points w moving fixed :geometry :exact))))
                     (setf (body-pose moving) (p (- (+ x0 0.2d0) (- d 0.001d0)) 0.01d0 0)))))
            (place bb ba 1)
            (place bb2 braw 3))
          (row "closest-points YCB hull-hull 1 mm apart :exact (optimised)"
               (lambda () (closest-points w ba bb :geometry :exact)) (floor n 10))
          (row "closest-points YCB hull-hull 1 mm apart :exact (raw 8k points)"
               (lambda () (closest-points w braw bb2 :geometry :exact)) (max 10 (floor n 200)))
          (row "contact-test YCB hull-hull 1 mm apart, threshold 5 mm (optimised)"
               (lambda () (contact-test w ba bb :threshold 0.005d0)) (floor n 10))
          (row "contact-test YCB hull-hull 1 mm apart, threshold 5 mm (raw 8k points)"
               (lambda () (contact-test w braw bb2 :threshold 0.005d0)) (max 10 (floor n 200)))
          (row "world-contact-test" (lambda () (world-contact-test w a)))
          (row "ray-test" (lambda () (ray-test w (make-3d-vector 0 0 1) (make-3d-vector 0 0 -1))))
          (row "convex-sweep sphere"
               (let ((s (make-sphere-shape w 0.01d0)) (f (p -1 0 0)) (to (p 1 0 0)))
                 (lambda () (convex-sweep w s f to))))))
      ;; lifecycle and meshes
      (row "world cycle (2 bodies, spring, 1 step, destroy)" #'cycle (floor n 10))
      (row "read-mesh 072-c (binary STL, 16k triangles)" (lambda () (read-mesh (ycb "c"))) 5)
      (let ((mesh (read-mesh (ycb "c"))))
        (row "HACD 072-c (simplify 4 mm, concavity 5 mm)"
             (lambda () (with-world (w)
                          (make-mesh-shape w mesh :as :hacd :simplify 0.004d0 :concavity 0.005d0)))
             1)))
    (setf rows (nreverse rows))
    ;; memory over create/destroy cycles
    (dotimes (i 1000) (cycle))
    (sb-ext:gc :full t)
    (let ((before (resident-mb)))
      (dotimes (i 10000) (cycle))
      (sb-ext:gc :full t)
      (let ((growth (- (resident-mb) before)))
        (format t "~&~68A ~12@A ~10@A~%" "operation" "µs/call" "bytes/call")
        (loop for (name us bytes) in rows
              do (format t "~68A ~12,3F ~10,1F~%" name us bytes))
        (format t "~&resident memory growth over 10k world cycles: ~,2F MB~%" growth)
        (when (getf options :json)
          (assembly.core:write-json-file
           (getf options :json)
           (list :area "bullet" :iterations n
                 :rows (loop for (name us bytes) in rows
                             collect (list :name name :us_per_call us :bytes_per_call bytes))
                 :rss_growth_mb_10k_cycles growth)))))))

(main)
