;;;; Collision shapes: primitives, convex hulls, compounds, triangle meshes.
;;;;
;;;; Margins (see also c/queries.cpp).  Every convex shape has a collision
;;;; margin; Bullet's default is 0.04 (m).  Boxes and cylinders keep their
;;;; nominal size, the margin is taken from the inside and rounds their edges
;;;; with radius = margin (their default margin is min(0.04, a tenth of the
;;;; smallest half dimension), Bullet's "safe margin").  For spheres and
;;;; capsules the margin is the radius and cannot be changed.  Convex hulls,
;;;; triangle meshes and their compounds grow outwards by the margin.

(in-package #:assembly.bullet)

(defclass shape (handle)
  ((world :initarg :world :reader shape-world :documentation "The owning WORLD.")
   (kind :initarg :kind :reader shape-kind
         :documentation "One of :box :sphere :cylinder :capsule :hull :compound :trimesh.")
   (children :initform '() :accessor %shape-children))
  (:documentation "A collision shape owned by its world.  Bodies and compounds
of the same world may share a shape.  Readers: SHAPE-WORLD, SHAPE-KIND."))

(defmethod print-object ((s shape) stream)
  (print-unreadable-object (s stream :type t :identity t)
    (format stream "~(~A~)~:[ destroyed~;~]" (slot-value s 'kind) (alive-p s))))

(setf (documentation 'shape-world 'function) "The world that owns SHAPE."
      (documentation 'shape-kind 'function)
      "The kind of SHAPE: :box :sphere :cylinder :capsule :hull :compound or :trimesh.")

(defun %register-shape (world ptr kind)
  (let ((s (make-instance 'shape :world world :kind kind :pointer ptr)))
    (setf (gethash s (%world-shapes world)) t)
    s))

(defmacro %make-shape ((world kind operation out) form &optional margin)
  "Run FORM (a raw constructor writing its result to the pointer cell OUT),
register the shape, and apply MARGIN when non-NIL."
  (let ((w (gensym)) (s (gensym)) (m (gensym)))
    `(let* ((,w ,world) (,m ,margin))
       (%ptr ,w ,operation)
       (when ,m (%d ,m 'margin ,operation))
       (let ((,s (%with-out ((,out :pointer))
                   (%call ,operation ,form)
                   (%register-shape ,w (cffi:mem-ref ,out :pointer) ,kind))))
         (when ,m
           (handler-bind ((error (lambda (e) (declare (ignore e)) (destroy-shape ,s))))
             (setf (shape-margin ,s) ,m)))
         ,s))))

(defun %positive (value name where)
  (let ((d (%d value name where)))
    (unless (> d 0)
      (error 'invalid-argument :name name :value value :expected "a positive real"))
    d))

(defun make-box-shape (world size-x size-y size-z &key margin)
  "A box of full edge lengths SIZE-X, SIZE-Y, SIZE-Z (metres) centred on its
origin, owned by WORLD.  MARGIN (default min(0.04, a tenth of the smallest
half extent), as Bullet chooses) lies inside the box and rounds its edges."
  (let ((hx (* 0.5d0 (%positive size-x 'size-x 'make-box-shape)))
        (hy (* 0.5d0 (%positive size-y 'size-y 'make-box-shape)))
        (hz (* 0.5d0 (%positive size-z 'size-z 'make-box-shape))))
    (%make-shape (world :box 'make-box-shape out)
                 (assembly.%bullet:shape-box (%ptr world 'make-box-shape) hx hy hz out)
                 margin)))

(defun make-sphere-shape (world radius)
  "A sphere of RADIUS owned by WORLD (its margin is its radius)."
  (let ((r (%positive radius 'radius 'make-sphere-shape)))
    (%make-shape (world :sphere 'make-sphere-shape out)
                 (assembly.%bullet:shape-sphere (%ptr world 'make-sphere-shape) r out))))

(defun make-cylinder-shape (world radius height &key margin)
  "A cylinder of RADIUS and full HEIGHT along its z axis, owned by WORLD.
MARGIN (default as for a box) lies inside and rounds the rims."
  (let ((r (%positive radius 'radius 'make-cylinder-shape))
        (h (* 0.5d0 (%positive height 'height 'make-cylinder-shape))))
    (%make-shape (world :cylinder 'make-cylinder-shape out)
                 (assembly.%bullet:shape-cylinder (%ptr world 'make-cylinder-shape) r h out)
                 margin)))

(defun make-capsule-shape (world radius length)
  "A capsule along z: a cylinder of RADIUS and LENGTH capped by two
hemispheres (total height LENGTH + 2·RADIUS), owned by WORLD."
  (let ((r (%positive radius 'radius 'make-capsule-shape))
        (h (* 0.5d0 (%positive length 'length 'make-capsule-shape))))
    (%make-shape (world :capsule 'make-capsule-shape out)
                 (assembly.%bullet:shape-capsule (%ptr world 'make-capsule-shape) r h out))))

(defun %flat-points (points name where)
  "POINTS (a flat vector of 3n reals, or a sequence of 3D-VECTORs or of
3-element sequences) as a fresh (simple-array double-float (3n)), checked."
  (cond ((and (vectorp points) (every #'realp points))
         (unless (zerop (mod (length points) 3))
           (error 'invalid-argument :name name :value (length points)
                                    :expected "a multiple of 3 coordinates"))
         (map '(simple-array double-float (*)) (lambda (v) (%d v name where)) points))
        ((typep points 'sequence)
         (let ((out (make-array (* 3 (length points)) :element-type 'double-float))
               (i 0))
           (map nil (lambda (p)
                      (multiple-value-bind (px py pz) (%vector3 p name where)
                        (setf (aref out i) px (aref out (+ i 1)) py (aref out (+ i 2)) pz)
                        (incf i 3)))
                points)
           out))
        (t (error 'invalid-argument :name name :value points :expected "a sequence of points"))))

(defun %flat-triangles (triangles nvertices where)
  (let ((flat (if (and (vectorp triangles) (every #'integerp triangles))
                  triangles
                  (let ((l '()))
                    (map nil (lambda (tri)
                               (unless (and (typep tri 'sequence) (= (length tri) 3))
                                 (error 'invalid-argument :name 'triangles :value tri
                                                          :expected "three vertex indices"))
                               (map nil (lambda (i) (push i l)) tri))
                         triangles)
                    (nreverse l)))))
    (unless (zerop (mod (length flat) 3))
      (error 'invalid-argument :name 'triangles :value (length flat)
                               :expected "a multiple of 3 indices"))
    (map '(simple-array (signed-byte 32) (*))
         (lambda (i)
           (unless (and (integerp i) (< -1 i nvertices))
             (error 'invalid-argument :name 'triangles :value i
                                      :expected (format nil "a vertex index below ~D (~A)"
                                                        nvertices where)))
           i)
         flat)))

(defmacro %with-array-pointer ((var array) &body body)
  "Bind VAR to a pointer to the data of the specialised simple ARRAY, pinned."
  (let ((a (gensym)))
    `(let ((,a ,array))
       (sb-sys:with-pinned-objects (,a)
         (let ((,var (sb-sys:vector-sap ,a))) ,@body)))))

(defun make-convex-hull-shape (world points &key (optimize t) margin)
  "The convex hull of POINTS (a sequence of 3D-VECTORs or of (x y z), or a
flat vector of coordinates) in shape coordinates, owned by WORLD.  With
OPTIMIZE (default) only the hull's vertices are kept
(btConvexHullShape::optimizeConvexHull), which makes collision far cheaper;
it may drop points within a few micrometres of the hull's faces.
MARGIN (default 0.04) grows the hull outwards."
  (let* ((flat (%flat-points points 'points 'make-convex-hull-shape))
         (n (floor (length flat) 3)))
    (when (zerop n)
      (error 'invalid-argument :name 'points :value points :expected "at least one point"))
    (%with-array-pointer (p flat)
      (%make-shape (world :hull 'make-convex-hull-shape out)
                   (assembly.%bullet:shape-convex-hull (%ptr world 'make-convex-hull-shape)
                                                       p n (if optimize 1 0) out)
                   margin))))

(defun make-compound-shape (world children &key margin)
  "A compound of CHILDREN, a list of (POSE SHAPE): each child SHAPE (of the same
WORLD) placed at POSE in the compound's coordinates.  The compound's origin
is a body's centre of mass.  MARGIN, when given, is set on every child."
  (let ((c (%make-shape (world :compound 'make-compound-shape out)
                        (assembly.%bullet:shape-compound (%ptr world 'make-compound-shape) out))))
    (handler-bind ((error (lambda (e) (declare (ignore e)) (destroy-shape c))))
      (dolist (child children)
        (destructuring-bind (pose shape) child
          (add-compound-child c shape pose))))
    (when margin (setf (shape-margin c) margin))
    c))

(defun add-compound-child (compound shape pose)
  "Add SHAPE at POSE (compound coordinates) to the compound shape COMPOUND.
Both belong to the same world; cycles are refused."
  (%check-pose pose 'pose)
  (%with-doubles (p 7)
    (%pose->buffer pose p)
    (%call 'add-compound-child
           (assembly.%bullet:compound-add-child (%ptr compound 'add-compound-child)
                                                (%ptr shape 'add-compound-child) p)))
  (setf (%shape-children compound)
        (append (%shape-children compound) (list (list pose shape))))
  compound)

(defun compound-children (shape)
  "The children of the compound SHAPE as a fresh list of (POSE CHILD-SHAPE)."
  (%ptr shape 'compound-children)
  (copy-list (%shape-children shape)))

(defun make-triangle-mesh-shape (world vertices triangles &key margin)
  "A static triangle mesh (btBvhTriangleMeshShape) owned by WORLD, from
VERTICES (as for MAKE-CONVEX-HULL-SHAPE) and TRIANGLES (a flat vector of
vertex indices or a sequence of index triples).  Only static or kinematic
bodies may use it.  The shim keeps its own copy of the data."
  (let* ((v (%flat-points vertices 'vertices 'make-triangle-mesh-shape))
         (nv (floor (length v) 3))
         (tri (%flat-triangles triangles nv 'make-triangle-mesh-shape)))
    (%with-array-pointer (pv v)
      (%with-array-pointer (pt tri)
        (%make-shape (world :trimesh 'make-triangle-mesh-shape out)
                     (assembly.%bullet:shape-triangle-mesh
                      (%ptr world 'make-triangle-mesh-shape) pv nv pt (floor (length tri) 3) out)
                     margin)))))

(defun make-hacd-shape (world vertices triangles
                        &key (concavity 0.002d0) (compacity-weight 0.1d0) (volume-weight 0d0)
                          (min-clusters 2) (max-hull-vertices 64) (connect-distance 0d0)
                          margin)
  "A compound of convex hulls approximating the (possibly concave) triangle
mesh VERTICES/TRIANGLES, by HACD (Bullet extras).  CONCAVITY is the largest
allowed concavity in mesh units (metres), MIN-CLUSTERS the fewest pieces,
MAX-HULL-VERTICES caps each piece.  Each piece is an optimised hull centred
on its centroid.  Returns the compound (its children via COMPOUND-CHILDREN)
and, as a second value, the number of pieces.  Can take seconds on meshes
with many thousand triangles."
  (let* ((v (%flat-points vertices 'vertices 'make-hacd-shape))
         (nv (floor (length v) 3))
         (tri (%flat-triangles triangles nv 'make-hacd-shape))
         (params (make-array 6 :element-type 'double-float
                               :initial-contents
                               (list (%d concavity 'concavity 'make-hacd-shape)
                                     (%d compacity-weight 'compacity-weight 'make-hacd-shape)
                                     (%d volume-weight 'volume-weight 'make-hacd-shape)
                                     (%d min-clusters 'min-clusters 'make-hacd-shape)
                                     (%d max-hull-vertices 'max-hull-vertices 'make-hacd-shape)
                                     (%d connect-distance 'connect-distance 'make-hacd-shape)))))
    (%ptr world 'make-hacd-shape)
    (%with-out ((out :pointer) (nparts :int))
      (%with-array-pointer (pv v)
        (%with-array-pointer (pt tri)
          (%with-array-pointer (pp params)
            (%call 'make-hacd-shape
                   (assembly.%bullet:shape-hacd (%ptr world 'make-hacd-shape) pv nv pt
                                                (floor (length tri) 3) pp out nparts)))))
      (let* ((c (%register-shape world (cffi:mem-ref out :pointer) :compound))
             (n (cffi:mem-ref nparts :int)))
        ;; mirror the children the shim made
        (%with-out ((child :pointer))
          (%with-doubles (pose 7)
            (dotimes (i n)
              (%call 'make-hacd-shape
                     (assembly.%bullet:compound-child (slot-value c 'pointer) i child pose))
              (let ((s (%register-shape world (cffi:mem-ref child :pointer) :hull)))
                (push (list (%buffer->pose pose) s) (%shape-children c))))))
        (setf (%shape-children c) (nreverse (%shape-children c)))
        (when margin (setf (shape-margin c) margin))
        (values c n)))))

(defun destroy-shape (shape)
  "Free SHAPE now.  Signals BULLET-ERROR while a body or compound still uses
it.  A compound's children stay alive.  Destroying a destroyed shape does
nothing."
  (let ((ptr (slot-value shape 'pointer)))
    (when ptr
      (%call 'destroy-shape (assembly.%bullet:shape-destroy ptr))
      (%invalidate shape)
      (remhash shape (%world-shapes (shape-world shape)))))
  nil)

(defun shape-margin (shape)
  "The collision margin of SHAPE (metres)."
  (%with-doubles (m 1)
    (%call 'shape-margin (assembly.%bullet:shape-get-margin (%ptr shape 'shape-margin) m))
    (cffi:mem-ref m :double)))

(defun (setf shape-margin) (margin shape)
  "Set the collision margin of SHAPE (>= 0; for a compound also every child;
ignored by spheres and capsules, whose margin is their radius; a box's or
cylinder's may not exceed its smallest half dimension)."
  (let ((m (%d margin 'margin '(setf shape-margin))))
    (when (< m 0)
      (error 'invalid-argument :name 'margin :value margin :expected "a margin >= 0"))
    (%call '(setf shape-margin)
           (assembly.%bullet:shape-set-margin (%ptr shape '(setf shape-margin)) m))
    margin))

(defun shape-dimensions (shape)
  "The nominal dimensions of a primitive SHAPE as a list: box (size-x size-y
size-z) full edge lengths; sphere (radius); cylinder (radius height);
capsule (radius length).  Signals BULLET-ERROR for other kinds."
  (%with-doubles (d 3)
    (%call 'shape-dimensions (assembly.%bullet:shape-dimensions (%ptr shape 'shape-dimensions) d))
    (let ((a (cffi:mem-aref d :double 0)) (b (cffi:mem-aref d :double 1))
          (c (cffi:mem-aref d :double 2)))
      (ecase (shape-kind shape)
        (:box (list (* 2 a) (* 2 b) (* 2 c)))
        (:sphere (list a))
        ((:cylinder :capsule) (list a (* 2 b)))))))

(defun shape-hull-point-count (shape)
  "The number of points the convex hull SHAPE keeps."
  (%with-out ((n :int))
    (%call 'shape-hull-point-count
           (assembly.%bullet:shape-hull-point-count (%ptr shape 'shape-hull-point-count) n))
    (cffi:mem-ref n :int)))

(defun shape-hull-points (shape)
  "The points of the convex hull SHAPE in shape coordinates, a fresh vector of
3D-VECTORs (without margin)."
  (let* ((n (shape-hull-point-count shape))
         (buf (make-array (* 3 n) :element-type 'double-float)))
    (%with-out ((count :int))
      (%with-array-pointer (p buf)
        (%call 'shape-hull-points
               (assembly.%bullet:shape-hull-points (%ptr shape 'shape-hull-points) p n count))))
    (let ((out (make-array n)))
      (dotimes (i n out)
        (setf (aref out i) (make-3d-vector (aref buf (* 3 i)) (aref buf (+ 1 (* 3 i)))
                                           (aref buf (+ 2 (* 3 i)))))))))

(defun shape-local-aabb (shape)
  "The axis-aligned box of SHAPE in its own coordinates, margin included:
(values min max) as 3D-VECTORs."
  (%with-doubles (b 6)
    (%call 'shape-local-aabb (assembly.%bullet:shape-local-aabb (%ptr shape 'shape-local-aabb) b))
    (values (%buffer->vector b 0) (%buffer->vector b 3))))

(defun convex-shape-p (shape)
  "True when SHAPE is convex (not a compound or triangle mesh)."
  (not (member (shape-kind shape) '(:compound :trimesh))))
