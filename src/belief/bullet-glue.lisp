;;;; The only place the belief layer talks to the Bullet layer: worlds,
;;;; shapes built from shape descriptions, kinematic bodies, and the two
;;;; collision queries the contact estimators need.  Every Bullet object made
;;;; here belongs to one belief state's world and dies with it.

(in-package #:assembly.belief)

;;; Worlds and bodies.

(defun %world-create () (bullet:make-world))
(defun %world-destroy (world) (bullet:destroy-world world))

(defun %body-create (world shape pose)
  (bullet:make-body world shape :kind :kinematic :pose pose))
(defun %body-destroy (body) (when body (bullet:destroy-body body)))
(defun %body-set-pose (body pose) (setf (bullet:body-pose body) pose))
(defun %body-aabb (body) (bullet:body-aabb body))

;;; Shapes from descriptions.

(defvar *mesh-cache* (make-hash-table :test 'equal)
  "(namestring mode write-date) -> list of (POSE POINTS): the convex pieces of
a mesh file, so world copies rebuild meshes without re-reading or
re-decomposing them.")
(defvar *mesh-cache-lock* (bt:make-lock "belief mesh cache"))

(defun %mesh-pieces (world path mode)
  "The convex pieces of the mesh file PATH as (POSE POINTS) lists, cached."
  (let* ((file (or (probe-file path) path))
         (key (list (namestring file) mode (ignore-errors (file-write-date file)))))
    (or (bt:with-lock-held (*mesh-cache-lock*) (gethash key *mesh-cache*))
        (let* ((mesh (bullet:read-mesh path))
               (pieces
                 (ecase mode
                   (:hull (let ((s (bullet:make-convex-hull-shape
                                    world (bullet:mesh-vertices mesh) :margin *shape-margin*)))
                            (prog1 (list (list (tf:make-identity-pose) (bullet:shape-hull-points s)))
                              (bullet:destroy-shape s))))
                   (:hacd (let ((c (bullet:make-hacd-shape world (bullet:mesh-vertices mesh)
                                                           (bullet:mesh-triangles mesh))))
                            (prog1 (mapcar (lambda (child)
                                             (list (first child)
                                                   (bullet:shape-hull-points (second child))))
                                           (bullet:compound-children c))
                              (bullet:destroy-shape c)))))))
          (bt:with-lock-held (*mesh-cache-lock*)
            (setf (gethash key *mesh-cache*) pieces))))))

(defun %shape-build (world shape)
  "A Bullet shape in WORLD for the normalised shape description SHAPE."
  (let ((m *shape-margin*))
    (ecase (first shape)
      (:box (destructuring-bind (sx sy sz) (rest shape)
              (bullet:make-box-shape world sx sy sz :margin (min m (* 0.5d0 (min sx sy sz))))))
      (:sphere (bullet:make-sphere-shape world (second shape)))
      (:cylinder (bullet:make-cylinder-shape world (second shape) (third shape)
                                             :margin (min m (second shape) (* 0.5d0 (third shape)))))
      (:capsule (bullet:make-capsule-shape world (second shape) (third shape)))
      (:hull (bullet:make-convex-hull-shape world (rest shape) :margin m))
      (:compound
       (bullet:make-compound-shape
        world (mapcar (lambda (child)
                        (list (first child) (%shape-build world (second child))))
                      (rest shape))))
      (:mesh
       (let ((pieces (%mesh-pieces world (second shape) (third shape))))
         (if (and (= 1 (length pieces)) (eq (third shape) :hull))
             (bullet:make-convex-hull-shape world (second (first pieces)) :margin m)
             (bullet:make-compound-shape
              world (mapcar (lambda (piece)
                              (list (first piece)
                                    (bullet:make-convex-hull-shape world (second piece)
                                                                   :margin m)))
                            pieces))))))))

(defun %shape-leaves (shape)
  "The convex leaves of the Bullet SHAPE as a list of (LEAF . TRANSFORM), the
transform mapping leaf coordinates to SHAPE's."
  (if (bullet:convex-shape-p shape)
      (list (cons shape (tf:make-identity-transform)))
      (loop for (pose child) in (bullet:compound-children shape)
            append (mapcar (lambda (leaf)
                             (cons (car leaf) (tf:transform* pose (cdr leaf))))
                           (%shape-leaves child)))))

(defun %shape-local-aabb (shape) (bullet:shape-local-aabb shape))

;;; Queries.  These two go to the raw shim through the bullet layer's
;;; pointer accessor: they are the estimators' inner loop, and the poses are
;;; finite by construction (transforms poses).

(defstruct (cp (:constructor make-cp (distance normal point-a point-b)))
  distance normal point-a point-b)

(defun %read-cp (buffer k)
  (flet ((r (i) (cffi:mem-aref buffer :double (+ (* 10 k) i))))
    (make-cp (r 0) (tf:make-3d-vector (r 1) (r 2) (r 3))
             (tf:make-3d-vector (r 4) (r 5) (r 6)) (tf:make-3d-vector (r 7) (r 8) (r 9)))))

(defconstant +max-contacts+ 64)

(defun %contact-points (world a b)
  "Every contact point Bullet reports between the bodies A and B (threshold 0,
margins as Bullet has them), as CP structures."
  (cffi:with-foreign-objects ((out :double (* 10 +max-contacts+)) (n :int))
    (bullet::%call 'contact-points
                   (assembly.%bullet:contact-pair (bullet::%ptr world 'contact-points)
                                                  (bullet::%ptr a 'contact-points)
                                                  (bullet::%ptr b 'contact-points)
                                                  0d0 out +max-contacts+ n))
    (loop for k below (min +max-contacts+ (cffi:mem-ref n :int)) collect (%read-cp out k))))

(defmacro %with-exact-queries ((query shape-a shape-b) &body body)
  "Run BODY with QUERY bound to a local function (QUERY PA PB OUT): the
signed distance between the nominal (margin-free) surfaces of the convex
shapes SHAPE-A and SHAPE-B at the poses written (x y z qx qy qz qw) in the
foreign double buffers PA and PB, left in the 10-double buffer OUT as
distance, normal (B towards A), point on A, point on B.  As the bullet
layer's per-call wrapper does, float traps are masked and interrupts deferred
(so an evaporation never unwinds through C++ frames), but once for all of
BODY: BODY must be short, pure arithmetic around the queries.  A failing
query leaves BODY and then signals BULLET-ERROR."
  (let ((a (gensym "A")) (b (gensym "B")) (status (gensym "STATUS")) (outer (gensym "OUTER")))
    `(let ((,a (bullet::%ptr ,shape-a 'exact-distance))
           (,b (bullet::%ptr ,shape-b 'exact-distance))
           (,status 0))
       (declare (fixnum ,status))
       (multiple-value-prog1
           (block ,outer
             (sb-sys:without-interrupts
               (sb-int:with-float-traps-masked (:overflow :invalid :divide-by-zero :inexact
                                                :underflow)
                 (flet ((,query (pa pb out)
                          (setf ,status (assembly.%bullet:convex-distance
                                         ,a pa ,b pb assembly.%bullet:+geometry-exact+ out))
                          (unless (zerop ,status) (return-from ,outer nil))
                          out))
                   (declare (inline ,query))
                   ,@body))))
         (unless (zerop ,status)
           (bullet::%signal-failure 'exact-distance ,status))))))

