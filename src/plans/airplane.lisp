;;;; The Battat airplane scene: data/airplane.sexp read into object specs
;;;; (name, type, shape in the belief's shape language, pose, holder) and the
;;;; assembly steps of thesis Fig. 4.2; the shapes optionally as hulls or the
;;;; parts' STL meshes (*SCENE-SHAPES*).  Nothing here moves a robot.

(in-package #:assembly.plans)

(define-condition bad-scene (assembly-error)
  ((path :initarg :path :reader bad-scene-path)
   (reason :initarg :reason :reader bad-scene-reason))
  (:report (lambda (c s) (format s "Bad scene file ~A: ~A" (bad-scene-path c)
                                 (bad-scene-reason c))))
  (:documentation "A scene file that cannot be read or refers to unknown
objects, shapes or features."))

(defparameter *airplane-scene-path*
  (asdf:system-relative-pathname "assembly/plans" "data/airplane.sexp")
  "Where the airplane scene data lives (data/airplane.sexp in the checkout).")

(defstruct (scene (:constructor %make-scene))
  "A scene read from data: OBJECTS, a list of object specs (plists with
:NAME :TYPE :SHAPE :POSE :HOLDER :MESH :GRASP, the board first, then
holders, then parts), and STEPS, the assembly steps (plists as in the data,
with :GOAL and :GRASP as poses)."
  (objects '() :type list)
  (steps '() :type list)
  (path nil))

(defun %pose-from-data (spec &optional path)
  (handler-case
      (destructuring-bind (&key xyz rpy) spec
        (destructuring-bind (px py pz) xyz
          (destructuring-bind (r p yw) (or rpy '(0 0 0))
            (make-pose (make-3d-vector px py pz) (rpy->quaternion r p yw)))))
    (error () (error 'bad-scene :path path
                                :reason (format nil "bad pose ~S (want (:xyz (x y z) :rpy (r p y)))" spec)))))

(defun %xyz-pose (x y z) (make-pose (make-3d-vector x y z) (make-identity-rotation)))

(defun %feature->children (feature path)
  "The compound children ((POSE SHAPE) …) of one part feature."
  (handler-case
      (destructuring-bind (kind (fx fy fz) &rest args) feature
        (ecase kind
          (:block (destructuring-bind ((sx sy sz)) args
                    (list (list (%xyz-pose fx fy (+ fz (/ sz 2))) (list :box sx sy sz)))))
          (:pin (destructuring-bind (r h) args
                  (list (list (%xyz-pose fx fy (+ fz (/ h 2))) (list :cylinder r h)))))
          (:socket
           (destructuring-bind (cavity wall height) args
             (let* ((c/2 (/ cavity 2)) (off (+ c/2 (/ wall 2))) (zc (+ fz (/ height 2)))
                    (long (+ cavity (* 2 wall))))
               (list (list (%xyz-pose (- fx off) fy zc) (list :box wall long height))
                     (list (%xyz-pose (+ fx off) fy zc) (list :box wall long height))
                     (list (%xyz-pose fx (- fy off) zc) (list :box cavity wall height))
                     (list (%xyz-pose fx (+ fy off) zc) (list :box cavity wall height))))))
          (:plate-with-hole
           (destructuring-bind ((sx sy th) hole (hx hy)) args
             (let* ((zc (+ fz (/ th 2))) (h/2 (/ hole 2))
                    (x0 (- fx (/ sx 2))) (x1 (+ fx (/ sx 2)))
                    (y0 (- fy (/ sy 2))) (y1 (+ fy (/ sy 2)))
                    (ha (+ fx hx (- h/2))) (hb (+ fx hx h/2))
                    (ya (+ fy hy (- h/2))) (yb (+ fy hy h/2)))
               ;; left and right strips over the full depth, front and back
               ;; strips between them
               (list (list (%xyz-pose (/ (+ x0 ha) 2) fy zc) (list :box (- ha x0) sy th))
                     (list (%xyz-pose (/ (+ hb x1) 2) fy zc) (list :box (- x1 hb) sy th))
                     (list (%xyz-pose (/ (+ ha hb) 2) (/ (+ y0 ya) 2) zc)
                           (list :box hole (- ya y0) th))
                     (list (%xyz-pose (/ (+ ha hb) 2) (/ (+ yb y1) 2) zc)
                           (list :box hole (- y1 yb) th))))))))
    (error (e)
      (error 'bad-scene :path path
                        :reason (format nil "bad feature ~S: ~A" feature e)))))

(defun %shape-from-data (shape path)
  "SHAPE with compound children's data poses turned into poses."
  (if (and (consp shape) (eq (first shape) :compound))
      (cons :compound (mapcar (lambda (child)
                                (list (%pose-from-data (first child) path)
                                      (%shape-from-data (second child) path)))
                              (rest shape)))
      shape))

(defparameter *scene-shapes* :primitives
  "How LOAD-SCENE shapes the scene's objects: :PRIMITIVES (compounds of
boxes and cylinders, as the data has them), :HULLS (every box and cylinder
as a convex hull of its corners or of a 16-gon prism: Bullet puts hull
margins outside the surface, as on the thesis' V-HACD meshes, so the
pseudo ray cast shows its bias, §4.2.1) or :MESHES (objects with a :MESH
STL file get that mesh's convex hull, its bounding box's bottom centre at
the object's frame; the others as :HULLS).")

(defun %box-corners (sx sy sz)
  (let ((hx (/ sx 2)) (hy (/ sy 2)) (hz (/ sz 2)))
    (loop for i below 8
          collect (list (if (logbitp 0 i) hx (- hx)) (if (logbitp 1 i) hy (- hy))
                        (if (logbitp 2 i) hz (- hz))))))

(defun %prism-points (r h &optional (n 16))
  (loop for k below n
        for a = (/ (* 2 pi k) n)
        append (list (list (* r (cos a)) (* r (sin a)) (- (/ h 2)))
                     (list (* r (cos a)) (* r (sin a)) (/ h 2)))))

(defun %hullify (shape)
  "SHAPE with every box and cylinder turned into the equivalent convex hull."
  (case (first shape)
    (:box (cons :hull (apply #'%box-corners (rest shape))))
    (:cylinder (cons :hull (%prism-points (second shape) (third shape))))
    (:compound (cons :compound (mapcar (lambda (c) (list (first c) (%hullify (second c))))
                                       (rest shape))))
    (t shape)))

(defvar *mesh-frames* (make-hash-table :test 'equal)
  "Mesh file namestring → the pose placing the mesh's bounding-box bottom
centre at the origin.")

(defun %mesh-frame (file)
  (or (gethash file *mesh-frames*)
      (setf (gethash file *mesh-frames*)
            (let ((v (assembly.bullet:mesh-vertices (assembly.bullet:read-mesh file)))
                  (lo (vector 1d9 1d9 1d9)) (hi (vector -1d9 -1d9 -1d9)))
              (loop for i below (length v) by 3
                    do (dotimes (k 3)
                         (setf (aref lo k) (min (aref lo k) (aref v (+ i k)))
                               (aref hi k) (max (aref hi k) (aref v (+ i k))))))
              (%xyz-pose (- (/ (+ (aref lo 0) (aref hi 0)) 2))
                         (- (/ (+ (aref lo 1) (aref hi 1)) 2))
                         (- (aref lo 2)))))))

(defun %mesh-shape (mesh path)
  "The shape for the :MESH file MESH (relative to the checkout): its convex
hull, bottom centre at the frame.  Signals BAD-SCENE when it is missing."
  (let ((file (namestring (asdf:system-relative-pathname "assembly/plans" mesh))))
    (unless (probe-file file)
      (error 'bad-scene :path path
                        :reason (format nil "mesh ~A not found (scripts/setup fetches it)" mesh)))
    (list :compound (list (%mesh-frame file) (list :mesh file :hull)))))

(defun %object-spec (plist path &key default-holder)
  (let* ((shape (cond ((and (eq *scene-shapes* :meshes) (getf plist :mesh))
                      (%mesh-shape (getf plist :mesh) path))
                     ((getf plist :features)
                      (cons :compound (loop for f in (getf plist :features)
                                            append (%feature->children f path))))
                     ((getf plist :shape) (%shape-from-data (getf plist :shape) path))
                     (t (error 'bad-scene :path path
                                          :reason (format nil "~S has no shape" (getf plist :name))))))
         (shape (if (member *scene-shapes* '(:hulls :meshes)) (%hullify shape) shape)))
    (list :name (getf plist :name) :type (getf plist :type) :shape shape
          :pose (%pose-from-data (getf plist :pose) path)
          :holder (getf plist :holder default-holder)
          :mesh (getf plist :mesh)
          :grasp (and (getf plist :grasp) (%pose-from-data (getf plist :grasp) path)))))

(defun load-scene (&optional (path *airplane-scene-path*))
  "Read the scene file PATH (default data/airplane.sexp) into a SCENE.
Reads with *READ-EVAL* off; shapes the objects as *SCENE-SHAPES* says
(default :PRIMITIVES).  Signals BAD-SCENE when the file is malformed,
an object lacks a shape, a holder is not on a 90° yaw step, or a step
names an object the scene does not have."
  (let ((data (handler-case
                  (with-open-file (in path)
                    (with-standard-io-syntax
                      (let ((*read-eval* nil) (*read-default-float-format* 'double-float))
                        (read in))))
                (error (e) (error 'bad-scene :path path :reason (princ-to-string e))))))
    (unless (and (consp data) (eq (first data) :scene))
      (error 'bad-scene :path path :reason "does not start with (:scene NAME …)"))
    (let* ((plist (cddr data))
           (board (%object-spec (getf plist :board) path :default-holder nil))
           (holders (mapcar (lambda (h) (%object-spec h path :default-holder (getf board :name)))
                            (getf plist :holders)))
           (parts (mapcar (lambda (p) (%object-spec p path)) (getf plist :parts)))
           (objects (append (list board) holders parts))
           (names (mapcar (lambda (o) (getf o :name)) objects)))
      (dolist (h holders)
        (let* ((yaw (pose-yaw (getf h :pose)))
               (steps (/ yaw (/ pi 2))))
          (unless (< (abs (- steps (round steps))) 1d-6)
            (error 'bad-scene :path path
                              :reason (format nil "holder ~S is not on a 90° step (yaw ~,4F)"
                                              (getf h :name) yaw)))))
      (let ((steps (mapcar (lambda (s)
                             (dolist (key '(:held :target))
                               (unless (member (getf s key) names)
                                 (error 'bad-scene :path path
                                                   :reason (format nil "step ~S: unknown ~(~A~) ~S"
                                                                   (getf s :name) key (getf s key)))))
                             (list* :goal (%pose-from-data (getf s :goal) path)
                                    (alexandria:remove-from-plist s :goal)))
                           (getf plist :steps))))
        (%make-scene :objects objects :steps steps :path path)))))

(defun scene-object (scene name)
  "The object spec (a plist) named NAME in SCENE, or NIL."
  (find name (scene-objects scene) :key (lambda (o) (getf o :name))))

(defun scene-step (scene name)
  "The step plist named NAME in SCENE, or NIL."
  (find name (scene-steps scene) :key (lambda (s) (getf s :name))))

(defun step-goal-pose (step target-pose)
  "The world pose of STEP's held part when seated, given the TARGET-POSE of
its target object."
  (transform-pose (pose->transform target-pose) (getf step :goal)))

(defun grasp-tool-pose (part-pose grasp)
  "The tool-frame pose that grasps a part at PART-POSE with the part-frame
GRASP pose (where the tool frame sits in the part's frame)."
  (transform-pose (pose->transform part-pose) grasp))
