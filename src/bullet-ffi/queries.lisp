;;;; Collision queries: contact tests, closest points, convex sweeps, rays.
;;;;
;;;; Conventions for every point record: DISTANCE is signed (negative =
;;;; penetration), NORMAL is the unit normal on B pointing from B towards A,
;;;; so POINT-A = POINT-B + DISTANCE · NORMAL.
;;;;
;;;; Margins.  CONTACT-TEST and WORLD-CONTACT-TEST report Bullet's manifold
;;;; points of the margin-inflated shapes, every point Bullet finds within
;;;; THRESHOLD plus its contact-breaking gap — so "a point was reported" is
;;;; not "touching": filter on CONTACT-DISTANCE.  CLOSEST-POINTS and
;;;; CONVEX-DISTANCE run GJK (EPA when penetrating) and return the true signed
;;;; distance of two geometries: :GEOMETRY :BULLET the shapes as Bullet
;;;; collides them (hulls and meshes inflated by their margin, boxes and
;;;; cylinders with margin-rounded edges), :GEOMETRY :EXACT the nominal
;;;; surfaces (hull vertices as given, sharp boxes and cylinders of the
;;;; nominal size, spheres and capsules as they are).

(in-package #:assembly.bullet)

(defstruct (contact-point (:constructor %make-contact-point
                              (distance normal point-a point-b body-b))
                          (:conc-name contact-)
                          (:copier nil))
  "One point of a contact or closest-point query.  DISTANCE signed (metres);
NORMAL on B towards A; POINT-A and POINT-B in the world; BODY-B the other
body (for WORLD-CONTACT-TEST) or NIL."
  (distance 0d0 :type double-float :read-only t)
  (normal nil :read-only t)
  (point-a nil :read-only t)
  (point-b nil :read-only t)
  (body-b nil :read-only t))

(setf (documentation 'contact-point-p 'function) "True when OBJECT is a CONTACT-POINT."
      (documentation 'contact-distance 'function)
      "Signed distance of a CONTACT-POINT (negative = penetration)."
      (documentation 'contact-normal 'function)
      "Unit normal on B pointing from B towards A, a 3D-VECTOR."
      (documentation 'contact-point-a 'function) "The point on A (world), a 3D-VECTOR."
      (documentation 'contact-point-b 'function) "The point on B (world), a 3D-VECTOR."
      (documentation 'contact-body-b 'function) "The other BODY, or NIL.")

(defun %read-point (buf i body-b)
  (let ((o (* i assembly.%bullet:+point-doubles+)))
    (%make-contact-point (cffi:mem-aref buf :double o) (%buffer->vector buf (+ o 1))
                         (%buffer->vector buf (+ o 4)) (%buffer->vector buf (+ o 7)) body-b)))

(defun %threshold (threshold operation)
  (let ((d (%d threshold 'threshold operation)))
    (when (minusp d)
      (error 'invalid-argument :name 'threshold :value threshold :expected "a real >= 0"))
    d))

(defun %same-world (world bodies operation)
  (%ptr world operation)
  (dolist (b bodies)
    (unless (eq (body-world b) world)
      (error 'invalid-argument :name 'body :value b :expected "a body of this world"))
    (%ptr b operation)))

(defun %collect-points (capacity run resolve)
  "Call RUN with a point buffer of CAPACITY points, an id buffer, CAPACITY and
a count cell; rerun with a larger buffer while Bullet found more points than
fit.  Returns the list of CONTACT-POINTs, BODY-B from RESOLVE applied to ids."
  (loop
    (cffi:with-foreign-objects ((buf :double (* capacity assembly.%bullet:+point-doubles+))
                                (ids :int capacity) (count :int))
      (funcall run buf ids capacity count)
      (let ((needed (cffi:mem-ref count :int)))
        (when (<= needed capacity)
          (return (loop for i below needed
                        collect (%read-point buf i (funcall resolve (cffi:mem-aref ids :int i))))))
        (setf capacity (max needed (* 2 capacity)))))))

(defun contact-test (world a b &key (threshold 0d0))
  "Every manifold point Bullet finds between bodies A and B of WORLD (a
discrete contactPairTest, margins included, regardless of collision
filters), within THRESHOLD metres: a fresh list of CONTACT-POINTs oriented
A → B.  Empty when the bodies are apart."
  (%same-world world (list a b) 'contact-test)
  (let ((th (%threshold threshold 'contact-test)))
    (%collect-points 16
                     (lambda (buf ids cap count)
                       (declare (ignore ids))
                       (%call 'contact-test
                              (assembly.%bullet:contact-pair
                               (%ptr world 'contact-test) (%ptr a 'contact-test)
                               (%ptr b 'contact-test) th buf cap count)))
                     (constantly nil))))

(defun world-contact-test (world a &key (threshold 0d0))
  "Every manifold point between body A and any other body of WORLD it may
collide with (collision filters and SET-PAIR-COLLISION apply), within
THRESHOLD: a fresh list of CONTACT-POINTs whose CONTACT-BODY-B is the other
body."
  (%same-world world (list a) 'world-contact-test)
  (let ((th (%threshold threshold 'world-contact-test)))
    (%collect-points 32
                     (lambda (buf ids cap count)
                       (%call 'world-contact-test
                              (assembly.%bullet:contact-world
                               (%ptr world 'world-contact-test)
                               (%ptr a 'world-contact-test) th buf ids cap count)))
                     (lambda (id) (find-body world id)))))

(defun %geometry-code (geometry)
  (case geometry
    (:bullet assembly.%bullet:+geometry-bullet+)
    (:exact assembly.%bullet:+geometry-exact+)
    (t (error 'invalid-argument :name 'geometry :value geometry
                                :expected ":bullet or :exact"))))

(defun closest-points (world a b &key (max-distance most-positive-double-float)
                                   (geometry :bullet))
  "The closest points of bodies A and B of WORLD by GJK/EPA: a CONTACT-POINT
with the true signed distance between the two GEOMETRY (:bullet or :exact,
see the file header), or NIL when that distance exceeds MAX-DISTANCE.
Compounds are searched child by child, triangle meshes triangle by triangle
(not two meshes)."
  (%same-world world (list a b) 'closest-points)
  (let ((md (if (eql max-distance most-positive-double-float)
                max-distance
                (%d max-distance 'max-distance 'closest-points)))
        (g (%geometry-code geometry)))
    (%with-doubles (buf 10)
      (%with-out ((found :int))
        (%call 'closest-points
               (assembly.%bullet:closest-points (%ptr world 'closest-points)
                                                (%ptr a 'closest-points) (%ptr b 'closest-points)
                                                md g buf found))
        (when (= 1 (cffi:mem-ref found :int))
          (%read-point buf 0 nil))))))

(defun convex-distance (shape-a pose-a shape-b pose-b &key (geometry :bullet))
  "GJK/EPA between SHAPE-A at POSE-A and SHAPE-B at POSE-B, no body or world
involved (the shapes may belong to any worlds; compounds are searched child
by child, a triangle mesh triangle by triangle, not two meshes).  Returns (values signed-distance point-on-a point-on-b normal),
the normal on B pointing towards A.  GEOMETRY :bullet (margins as Bullet has
them) or :exact (see the file header)."
  (%check-pose pose-a 'pose-a)
  (%check-pose pose-b 'pose-b)
  (let ((g (%geometry-code geometry)))
    (%with-doubles (pa 7)
      (%with-doubles (pb 7)
        (%with-doubles (out 10)
          (%pose->buffer pose-a pa)
          (%pose->buffer pose-b pb)
          (%call 'convex-distance
                 (assembly.%bullet:convex-distance (%ptr shape-a 'convex-distance) pa
                                                   (%ptr shape-b 'convex-distance) pb g out))
          (values (cffi:mem-aref out :double 0) (%buffer->vector out 4)
                  (%buffer->vector out 7) (%buffer->vector out 1)))))))

(defun %hit-values (out id hit world)
  (if (= 1 (cffi:mem-ref hit :int))
      (values t (cffi:mem-aref out :double 0) (%buffer->vector out 1) (%buffer->vector out 4)
              (find-body world (cffi:mem-ref id :int)))
      (values nil nil nil nil nil)))

(defun convex-sweep (world shape from to &key skip target)
  "Sweep the convex SHAPE (of any world) from pose FROM to pose TO through
WORLD (margins included) and report the first hit: (values hit-p fraction
point normal body), FRACTION in [0,1] along the sweep, POINT and NORMAL in
the world (normal on the hit body).  SKIP is a body to ignore (e.g. the
swept body itself); TARGET restricts the sweep to that one body."
  (%check-pose from 'from)
  (%check-pose to 'to)
  (%ptr world 'convex-sweep)
  (unless (convex-shape-p shape)
    (error 'invalid-argument :name 'shape :value shape :expected "a convex shape"))
  (%with-doubles (f 7)
    (%with-doubles (tt 7)
      (%with-doubles (out 7)
        (%with-out ((id :int) (hit :int))
          (%pose->buffer from f)
          (%pose->buffer to tt)
          (%call 'convex-sweep
                 (assembly.%bullet:convex-sweep
                  (%ptr world 'convex-sweep) (%ptr shape 'convex-sweep) f tt
                  (if skip (%ptr skip 'convex-sweep) (cffi:null-pointer))
                  (if target (%ptr target 'convex-sweep) (cffi:null-pointer))
                  out id hit))
          (%hit-values out id hit world))))))

(defun ray-test (world from to)
  "Cast a ray from the point FROM to the point TO (3D-VECTORs or three reals)
through WORLD: (values hit-p fraction point normal body) of the closest hit."
  (%ptr world 'ray-test)
  (%with-doubles (f 3)
    (%with-doubles (tt 3)
      (%with-doubles (out 7)
        (%with-out ((id :int) (hit :int))
          (multiple-value-bind (x y z) (%vector3 from 'from 'ray-test)
            (setf (cffi:mem-aref f :double 0) x (cffi:mem-aref f :double 1) y
                  (cffi:mem-aref f :double 2) z))
          (multiple-value-bind (x y z) (%vector3 to 'to 'ray-test)
            (setf (cffi:mem-aref tt :double 0) x (cffi:mem-aref tt :double 1) y
                  (cffi:mem-aref tt :double 2) z))
          (%call 'ray-test (assembly.%bullet:ray-test (%ptr world 'ray-test) f tt out id hit))
          (%hit-values out id hit world))))))
