;;;; Shape descriptions as data.  The belief state keeps every object's shape
;;;; as a plain list, from which Bullet shapes are built in each world (so a
;;;; world copy rebuilds its shapes and shares nothing with the original):
;;;;
;;;;   (:box SX SY SZ)               full sizes, centred on the object frame
;;;;   (:sphere R)
;;;;   (:cylinder R H)               axis z, full height H, centred
;;;;   (:capsule R H)                axis z, H = length of the cylindrical part
;;;;   (:hull P…)                    convex hull of points (x y z) or 3d-vectors
;;;;   (:compound (POSE SHAPE)…)     children at POSEs in the object frame
;;;;   (:mesh PATH :hull|:hacd)      STL/OBJ file as one hull or HACD pieces

(in-package #:assembly.belief)

(defparameter *shape-margin* 0.0005d0
  "Collision margin (metres) given to every Bullet shape the belief state
builds (Bullet's own default, 4 cm, would swallow parts of a few
centimetres).  Bullet puts box margins inside the box and hull margins
outside the points, and reports contact points once the gap is below the
sum of the margins plus its contact-breaking threshold.  With 0.5 mm the
pseudo ray cast reports a box-on-box touch 1.3 mm early, inside the
1.0-1.7 mm the thesis measured (§3.3.1); EXACT-CONTACT-POINT ignores margins.")

(defun %shape-fail (shape reason &rest args)
  (error 'invalid-shape :shape shape :reason (apply #'format nil reason args)))

(defun %positive (shape value what)
  (unless (realp value) (%shape-fail shape "~A must be a real, got ~S" what value))
  (let ((d (%finite-real value what "a shape description")))
    (unless (> d 0d0) (%shape-fail shape "~A must be positive, got ~S" what value))
    d))

(defun %point->list (shape p)
  "P (a 3d-vector or a list of three reals) as a list of three finite doubles."
  (cond ((typep p 'tf:3d-vector) (list (tf:x p) (tf:y p) (tf:z p)))
        ((and (listp p) (= (length p) 3) (every #'realp p))
         (mapcar (lambda (c) (%finite-real c 'hull-point "a shape description")) p))
        (t (%shape-fail shape "a hull point must be (x y z) or a 3d-vector, got ~S" p))))

(defmacro ecase-shape (kind shape &body clauses)
  "Like CASE on KIND, but an unknown kind signals INVALID-SHAPE for SHAPE."
  `(case ,kind ,@clauses
     (t (%shape-fail ,shape "unknown shape kind ~S" ,kind))))

(defun check-shape-spec (shape)
  "Validate the shape description SHAPE and return it in normal form (all
numbers double-floats, hull points as lists of three doubles).  Signals
INVALID-SHAPE when it is malformed and NON-FINITE-VALUE for NaN/infinity.
Does not touch any file or Bullet: meshes are checked when they are built."
  (unless (and (consp shape) (keywordp (first shape)))
    (%shape-fail shape "expected a list starting with :box :sphere :cylinder :capsule :hull :compound or :mesh"))
  (destructuring-bind (kind &rest args) shape
    (flet ((arity (n)
             (unless (= (length args) n)
               (%shape-fail shape "~S takes ~D argument~:P, got ~D" kind n (length args)))))
      (ecase-shape kind shape
        (:box (arity 3)
         (list :box (%positive shape (first args) 'sx) (%positive shape (second args) 'sy)
               (%positive shape (third args) 'sz)))
        (:sphere (arity 1) (list :sphere (%positive shape (first args) 'radius)))
        ((:cylinder :capsule) (arity 2)
         (list kind (%positive shape (first args) 'radius)
               (%positive shape (second args) 'height)))
        (:hull
         (when (< (length args) 4)
           (%shape-fail shape "a hull needs at least 4 points, got ~D" (length args)))
         (let ((pts (mapcar (lambda (p) (%point->list shape p)) args)))
           (unless (%spans-volume-p pts)
             (%shape-fail shape "the hull points are (nearly) coplanar"))
           (cons :hull pts)))
        (:compound
         (when (null args) (%shape-fail shape "a compound needs at least one child"))
         (cons :compound
               (mapcar (lambda (child)
                         (unless (and (consp child) (= (length child) 2)
                                      (typep (first child) 'tf:pose))
                           (%shape-fail child "a compound child must be (POSE SHAPE)"))
                         (list (first child) (check-shape-spec (second child))))
                       args)))
        (:mesh
         (unless (<= 1 (length args) 2)
           (%shape-fail shape ":mesh takes PATH and optionally :HULL or :HACD"))
         (let ((path (first args)) (mode (or (second args) :hull)))
           (unless (typep path '(or string pathname))
             (%shape-fail shape "mesh path must be a string or pathname, got ~S" path))
           (unless (member mode '(:hull :hacd))
             (%shape-fail shape "mesh mode must be :HULL or :HACD, got ~S" mode))
           (list :mesh (namestring path) mode)))))))

(defun %spans-volume-p (points)
  "True when the point lists POINTS are not all (nearly) on one plane."
  (let* ((p0 (first points))
         (best 0d0))
    (flet ((sub (a b) (mapcar #'- a b))
           (cross (a b) (list (- (* (second a) (third b)) (* (third a) (second b)))
                              (- (* (third a) (first b)) (* (first a) (third b)))
                              (- (* (first a) (second b)) (* (second a) (first b)))))
           (dot (a b) (reduce #'+ (mapcar #'* a b))))
      (loop for (p1 . rest) on (rest points)
            do (loop for (p2 . rest2) on rest
                     for n = (cross (sub p1 p0) (sub p2 p0))
                     do (loop for p3 in rest2
                              do (setf best (max best (abs (dot n (sub p3 p0)))))))
            when (> best 1d-15) return t)
      (> best 1d-15))))

(defun shape-spec-p (shape)
  "True when SHAPE is a well-formed shape description (see CHECK-SHAPE-SPEC)."
  (handler-case (progn (check-shape-spec shape) t)
    (assembly-error () nil)))

(defun %finite-real (value name where)
  "VALUE as a finite double, or signal NON-FINITE-VALUE / INVALID-ARGUMENT.
Trap-free: a NaN is classified by its bits, never compared."
  (typecase value
    (double-float (if (or (sb-ext:float-nan-p value) (sb-ext:float-infinity-p value))
                      (error 'non-finite-value :name name :value value :where where)
                      value))
    (single-float (if (or (sb-ext:float-nan-p value) (sb-ext:float-infinity-p value))
                      (error 'non-finite-value :name name :value value :where where)
                      (coerce value 'double-float)))
    (real (check-finite value name where))
    (t (error 'invalid-argument :name name :value value :expected "a finite real"))))
