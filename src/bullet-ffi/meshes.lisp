;;;; Mesh files: STL (binary and ASCII) and Wavefront OBJ → vertex and
;;;; triangle arrays → convex hull, HACD compound or static triangle mesh.
;;;;
;;;; Readers weld identical vertices (STL repeats them per facet) and drop
;;;; triangles that weld into degenerate ones.  Every problem with a file is
;;;; a MESH-ERROR naming the file and the reason.  YCB meshes are in metres.

(in-package #:assembly.bullet)

(define-condition mesh-error (assembly-error)
  ((file :initarg :file :reader mesh-error-file)
   (reason :initarg :reason :reader mesh-error-reason))
  (:report (lambda (c s)
             (format s "Cannot use mesh ~A: ~A" (mesh-error-file c) (mesh-error-reason c))))
  (:documentation "A mesh file is missing, empty, truncated or malformed, or
describes no usable geometry.  FILE names it, REASON says what is wrong."))

(defstruct (mesh (:constructor %make-mesh (file vertices triangles)) (:copier nil))
  "Triangle mesh data: VERTICES a flat (SIMPLE-ARRAY DOUBLE-FLOAT (3n)) of x y z,
TRIANGLES a flat (SIMPLE-ARRAY (SIGNED-BYTE 32) (3m)) of vertex indices
(counter-clockwise seen from outside, as in the file), FILE where it came from."
  (file nil :read-only t)
  (vertices nil :type (simple-array double-float (*)) :read-only t)
  (triangles nil :type (simple-array (signed-byte 32) (*)) :read-only t))

(setf (documentation 'mesh-error-file 'function) "The mesh file a MESH-ERROR is about."
      (documentation 'mesh-error-reason 'function) "What is wrong with the file (a string).")

(setf (documentation 'mesh-vertices 'function) "Flat double-float x y z coordinates of MESH."
      (documentation 'mesh-triangles 'function) "Flat vertex indices of MESH, three per triangle."
      (documentation 'mesh-file 'function) "The file MESH was read from (or NIL).")

(defun mesh-vertex-count (mesh)
  "The number of (welded) vertices of MESH."
  (floor (length (mesh-vertices mesh)) 3))

(defun mesh-triangle-count (mesh)
  "The number of triangles of MESH."
  (floor (length (mesh-triangles mesh)) 3))

(defun mesh-bounds (mesh)
  "The axis-aligned bounds of MESH's vertices: (values min max) as 3D-VECTORs."
  (let ((v (mesh-vertices mesh))
        (lo (list most-positive-double-float most-positive-double-float
                  most-positive-double-float))
        (hi (list most-negative-double-float most-negative-double-float
                  most-negative-double-float)))
    (loop for i from 0 below (length v) by 3
          do (dotimes (k 3)
               (setf (nth k lo) (min (nth k lo) (aref v (+ i k)))
                     (nth k hi) (max (nth k hi) (aref v (+ i k))))))
    (values (apply #'make-3d-vector lo) (apply #'make-3d-vector hi))))

(defun %mesh-fail (file control &rest args)
  (error 'mesh-error :file file :reason (apply #'format nil control args)))

;;; Building: welding vertices, scaling, checking.

(defstruct (%builder (:constructor %make-builder (file scale)))
  file scale
  (index (make-hash-table :test 'equal))
  (coords (make-array 0 :element-type 'double-float :adjustable t :fill-pointer t))
  (tris (make-array 0 :element-type '(signed-byte 32) :adjustable t :fill-pointer t))
  (dropped 0))

(defun %vertex (b x y z)
  "Index of the vertex X Y Z (reals, unscaled) in builder B, added if new."
  (let ((file (%builder-file b)))
    (flet ((fin (v)
             (unless (and (realp v) (assembly.core:finite-real-p v))
               (%mesh-fail file "non-finite vertex coordinate ~S" v))
             (coerce v 'double-float)))
      (let* ((s (%builder-scale b))
             (key (list (* (fin x) (first s)) (* (fin y) (second s)) (* (fin z) (third s)))))
        (or (gethash key (%builder-index b))
            (let ((i (floor (fill-pointer (%builder-coords b)) 3)))
              (dolist (c key) (vector-push-extend c (%builder-coords b)))
              (setf (gethash key (%builder-index b)) i)))))))

(defun %triangle (b i j k)
  (if (or (= i j) (= j k) (= i k))
      (incf (%builder-dropped b))
      (progn (vector-push-extend i (%builder-tris b))
             (vector-push-extend j (%builder-tris b))
             (vector-push-extend k (%builder-tris b)))))

(defun %finish (b)
  (let ((file (%builder-file b)))
    (when (zerop (fill-pointer (%builder-tris b)))
      (%mesh-fail file "no usable triangles~[~:;  (~:*~D degenerate dropped)~]"
                  (%builder-dropped b)))
    (%make-mesh file
                (coerce (%builder-coords b) '(simple-array double-float (*)))
                (coerce (%builder-tris b) '(simple-array (signed-byte 32) (*))))))

(defun %scale-list (scale)
  (cond ((realp scale)
         (let ((d (%d scale 'scale 'read-mesh)))
           (list d d d)))
        ((and (typep scale 'sequence) (= 3 (length scale)))
         (map 'list (lambda (v) (%d v 'scale 'read-mesh)) scale))
        (t (error 'invalid-argument :name 'scale :value scale
                                    :expected "a real or three reals"))))

(defun %read-bytes (path)
  (handler-case
      (with-open-file (in path :element-type '(unsigned-byte 8))
        (let ((bytes (make-array (file-length in) :element-type '(unsigned-byte 8))))
          (read-sequence bytes in)
          bytes))
    (file-error (e) (%mesh-fail path "cannot read the file (~A)" e))))

;;; STL.

(defun %u32 (bytes at)
  (logior (aref bytes at) (ash (aref bytes (+ at 1)) 8)
          (ash (aref bytes (+ at 2)) 16) (ash (aref bytes (+ at 3)) 24)))

(defun %f32 (bytes at)
  (let ((u (%u32 bytes at)))
    (sb-kernel:make-single-float (if (>= u #x80000000) (- u #x100000000) u))))

(defun %binary-stl-p (bytes)
  (and (>= (length bytes) 84)
       (= (length bytes) (+ 84 (* 50 (%u32 bytes 80))))))

(defun %ascii-start-p (bytes)
  (let ((n (min (length bytes) 512)))
    (and (> n 0)
         (let ((head (string-left-trim '(#\Space #\Tab #\Return #\Newline)
                                       (map 'string #'code-char (subseq bytes 0 n)))))
           (and (>= (length head) 5) (string-equal "solid" head :end2 5))))))

(defun %read-binary-stl (bytes b)
  (let ((n (%u32 bytes 80)))
    (sb-int:with-float-traps-masked (:invalid :overflow :inexact)
      (dotimes (f n)
        (let ((base (+ 84 (* 50 f) 12)))
          (flet ((v (k) (%vertex b (%f32 bytes (+ base (* 12 k))) (%f32 bytes (+ base (* 12 k) 4))
                                 (%f32 bytes (+ base (* 12 k) 8)))))
            (%triangle b (v 0) (v 1) (v 2))))))))

(defun %parse-real (token file line)
  (let ((x (let ((*read-eval* nil) (*read-default-float-format* 'double-float))
             (handler-case (read-from-string token) (error () nil)))))
    (unless (realp x) (%mesh-fail file "line ~D: ~S is not a number" line token))
    x))

(defun %tokens (line)
  (let ((out '()) (start nil))
    (dotimes (i (length line))
      (let ((blank (member (char line i) '(#\Space #\Tab #\Return))))
        (cond ((and blank start) (push (subseq line start i) out) (setf start nil))
              ((and (not blank) (not start)) (setf start i)))))
    (when start (push (subseq line start) out))
    (nreverse out)))

(defun %read-ascii-stl (bytes b)
  (let ((file (%builder-file b)) (loop-vertices '()) (state :outside) (line-no 0)
        (ended nil))
    (with-input-from-string (in (map 'string #'code-char bytes))
      (loop for line = (read-line in nil) while line
            do (incf line-no)
               (let* ((tok (%tokens line)) (word (and tok (string-downcase (first tok)))))
                 (cond ((null tok))
                       ((string= word "solid") (setf state :solid))
                       ((string= word "facet") (setf state :facet))
                       ((string= word "outer") (setf loop-vertices '()))
                       ((string= word "vertex")
                        (unless (= (length tok) 4)
                          (%mesh-fail file "line ~D: a vertex needs three coordinates" line-no))
                        (push (mapcar (lambda (s) (%parse-real s file line-no)) (rest tok))
                              loop-vertices))
                       ((string= word "endloop")
                        (unless (= 3 (length loop-vertices))
                          (%mesh-fail file "line ~D: a facet needs 3 vertices, found ~D"
                                      line-no (length loop-vertices)))
                        (destructuring-bind (c2 c1 c0) loop-vertices
                          (%triangle b (apply #'%vertex b c0) (apply #'%vertex b c1)
                                     (apply #'%vertex b c2)))
                        (setf loop-vertices '()))
                       ((string= word "endfacet") (setf state :solid))
                       ((string= word "endsolid") (setf ended t state :outside))
                       (t (%mesh-fail file "line ~D: unexpected ~S" line-no (first tok)))))))
    (unless ended
      (%mesh-fail file "truncated: no endsolid (~A at end of file)"
                  (if (eq state :facet) "inside a facet" "after the last facet")))))

(defun read-stl (path &key (scale 1))
  "Read the STL file PATH (binary or ASCII) into a MESH, vertices multiplied
by SCALE (a real or three reals).  Signals MESH-ERROR for a missing, empty,
truncated or malformed file."
  (let* ((bytes (%read-bytes path))
         (b (%make-builder path (%scale-list scale))))
    (cond ((zerop (length bytes)) (%mesh-fail path "empty file"))
          ((%binary-stl-p bytes) (%read-binary-stl bytes b))
          ((%ascii-start-p bytes) (%read-ascii-stl bytes b))
          ((>= (length bytes) 84)
           (%mesh-fail path "truncated binary STL: ~D bytes, the header announces ~D triangles (~D bytes)"
                       (length bytes) (%u32 bytes 80) (+ 84 (* 50 (%u32 bytes 80)))))
          (t (%mesh-fail path "too short for a binary STL (~D bytes) and not ASCII STL"
                         (length bytes))))
    (%finish b)))

;;; OBJ.

(defun %obj-index (token nvertices file line)
  (let* ((slash (position #\/ token))
         (i (handler-case (parse-integer token :end slash)
              (error () (%mesh-fail file "line ~D: bad face index ~S" line token)))))
    (let ((k (if (minusp i) (+ nvertices i) (1- i))))
      (unless (< -1 k nvertices)
        (%mesh-fail file "line ~D: face index ~D out of range (~D vertices so far)"
                    line i nvertices))
      k)))

(defun read-obj (path &key (scale 1))
  "Read the Wavefront OBJ file PATH (v and f records; polygons fanned into
triangles; texture/normal indices ignored) into a MESH scaled by SCALE.
Signals MESH-ERROR for a missing, empty or malformed file."
  (let* ((bytes (%read-bytes path))
         (b (%make-builder path (%scale-list scale)))
         (file-index (make-array 0 :adjustable t :fill-pointer t))
         (line-no 0))
    (when (zerop (length bytes)) (%mesh-fail path "empty file"))
    (with-input-from-string (in (map 'string #'code-char bytes))
      (loop for line = (read-line in nil) while line
            do (incf line-no)
               (let* ((tok (%tokens line)) (word (first tok)))
                 (cond ((or (null tok) (char= #\# (char word 0))))
                       ((string= word "v")
                        (unless (<= 4 (length tok) 5)
                          (%mesh-fail path "line ~D: a vertex needs three coordinates" line-no))
                        (vector-push-extend
                         (apply #'%vertex b (mapcar (lambda (s) (%parse-real s path line-no))
                                                    (subseq tok 1 4)))
                         file-index))
                       ((string= word "f")
                        (when (< (length tok) 4)
                          (%mesh-fail path "line ~D: a face needs at least 3 vertices" line-no))
                        (let ((ids (mapcar (lambda (s)
                                             (aref file-index
                                                   (%obj-index s (length file-index) path line-no)))
                                           (rest tok))))
                          (loop for (j k) on (rest ids) while k
                                do (%triangle b (first ids) j k))))
                       ((member word '("vn" "vt" "vp" "o" "g" "s" "usemtl" "mtllib" "l")
                                :test #'string=))
                       (t (%mesh-fail path "line ~D: unknown record ~S" line-no word))))))
    (%finish b)))

(defun read-mesh (path &key (scale 1) format)
  "Read the mesh file PATH into a MESH.  FORMAT is :stl or :obj, by default
from the file type.  SCALE multiplies the coordinates (YCB STL files are in
metres: scale 1).  Signals MESH-ERROR naming the file and the reason."
  (let ((format (or format
                    (let ((type (pathname-type (pathname path))))
                      (cond ((string-equal type "stl") :stl)
                            ((string-equal type "obj") :obj)
                            (t (%mesh-fail path "unknown mesh type ~S (use :format)" type)))))))
    (unless (probe-file path) (%mesh-fail path "no such file"))
    (ecase format
      (:stl (read-stl path :scale scale))
      (:obj (read-obj path :scale scale)))))

(defun simplify-mesh (mesh cell)
  "A coarser copy of MESH by vertex clustering: vertices are snapped to the
centres of their cubic grid cells of edge CELL (mesh units), merged per
cell, and triangles that collapse are dropped.  Keeps the shape to within
about CELL; HACD on the YCB meshes is many times faster on the result."
  (let* ((cell (%d cell 'cell 'simplify-mesh))
         (v (mesh-vertices mesh)) (tri (mesh-triangles mesh))
         (b (%make-builder (mesh-file mesh) '(1d0 1d0 1d0)))
         (sums (make-hash-table :test 'equal))
         (remap (make-array (mesh-vertex-count mesh))))
    (unless (> cell 0)
      (error 'invalid-argument :name 'cell :value cell :expected "a positive real"))
    ;; cell key per vertex; the new vertex is the mean of the cell's vertices
    (dotimes (i (mesh-vertex-count mesh))
      (let* ((x (aref v (* 3 i))) (y (aref v (+ 1 (* 3 i)))) (z (aref v (+ 2 (* 3 i))))
             (key (list (floor x cell) (floor y cell) (floor z cell)))
             (acc (or (gethash key sums) (setf (gethash key sums) (list 0 0d0 0d0 0d0)))))
        (incf (first acc)) (incf (second acc) x) (incf (third acc) y) (incf (fourth acc) z)
        (setf (aref remap i) key)))
    (dotimes (i (length remap))
      (destructuring-bind (n sx sy sz) (gethash (aref remap i) sums)
        (setf (aref remap i) (%vertex b (/ sx n) (/ sy n) (/ sz n)))))
    (loop for k from 0 below (length tri) by 3
          do (%triangle b (aref remap (aref tri k)) (aref remap (aref tri (+ k 1)))
                        (aref remap (aref tri (+ k 2)))))
    (%finish b)))

(defun make-mesh-shape (world source &rest hacd-args
                        &key (as :hull) (scale 1) margin &allow-other-keys)
  "A shape of WORLD from SOURCE, a MESH or a mesh file (read with SCALE):
AS :hull the optimised convex hull of its vertices, :hacd a compound of
convex pieces (SIMPLIFY, a cell size, first coarsens the mesh with
SIMPLIFY-MESH; further keywords go to MAKE-HACD-SHAPE), :trimesh a static
triangle mesh.  MARGIN as for the shape made.  Returns the shape (and for
:hacd the number of pieces as a second value)."
  (let* ((mesh (if (mesh-p source) source (read-mesh source :scale scale)))
         (cell (getf hacd-args :simplify))
         (rest (loop for (k v) on hacd-args by #'cddr
                     unless (member k '(:as :scale :margin :simplify)) append (list k v))))
    (when (and cell (eq as :hacd)) (setf mesh (simplify-mesh mesh cell)))
    (ecase as
      (:hull (make-convex-hull-shape world (mesh-vertices mesh) :margin margin))
      (:trimesh (make-triangle-mesh-shape world (mesh-vertices mesh) (mesh-triangles mesh)
                                          :margin margin))
      (:hacd (apply #'make-hacd-shape world (mesh-vertices mesh) (mesh-triangles mesh)
                    :margin margin rest)))))
