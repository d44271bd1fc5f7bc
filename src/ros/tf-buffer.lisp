;;;; A TF buffer of our own (cl-tf's Lisp library is not packaged): frames
;;;; form a tree, each edge keeps a time-ordered history of the child's
;;;; transform in its parent; lookups walk both frames up to their common
;;;; ancestor and interpolate every edge at the requested time (linear for
;;;; translation, slerp for rotation).  Pure Lisp, no ROS needed; the
;;;; listener in tf-ros.lisp feeds it from /tf and /tf_static.

(in-package #:assembly.ros)

(defstruct (%edge (:constructor %make-edge (parent static)))
  parent                                ; parent frame name
  static                                ; T: one timeless sample
  (stamps (make-array 16 :element-type 'double-float :adjustable t :fill-pointer 0))
  (transforms (make-array 16 :adjustable t :fill-pointer 0)))

(defclass tf-buffer ()
  ((edges :initform (make-hash-table :test #'equal) :reader %edges)
   (cache-time :initarg :cache-time :reader tf-buffer-cache-time)
   (lock :initform (bt:make-lock "tf buffer") :reader %tf-lock))
  (:documentation "Time-stamped transforms between named frames.  Safe to
fill from one thread and read from others."))

(defun make-tf-buffer (&key (cache-time 10d0))
  "A TF buffer keeping CACHE-TIME seconds of history per edge (relative to
the newest sample of that edge)."
  (make-instance 'tf-buffer :cache-time (check-finite cache-time 'cache-time 'make-tf-buffer)))

(defun %frame (name)
  (let ((s (if (symbolp name) (string-downcase (symbol-name name)) name)))
    (string-left-trim "/" s)))

(defun clear-tf-buffer (buffer)
  "Forget every transform in BUFFER."
  (bt:with-lock-held ((%tf-lock buffer)) (clrhash (%edges buffer))))

(defun tf-buffer-frames (buffer)
  "The frame names BUFFER knows, sorted."
  (bt:with-lock-held ((%tf-lock buffer))
    (let ((names '()))
      (maphash (lambda (child e) (pushnew child names :test #'string=)
                 (pushnew (%edge-parent e) names :test #'string=))
               (%edges buffer))
      (sort names #'string<))))

(defun tf-buffer-set (buffer parent child transform stamp &key static)
  "Record TRANSFORM (the pose of frame CHILD in frame PARENT; frame names are
strings or symbols, a leading / is ignored) at time STAMP (seconds).  STATIC
transforms hold at every time.  A sample older than the edge's newest one is
inserted in order; samples older than the cache time are dropped.  A child
re-parented to a new PARENT loses its history.  Returns TRANSFORM."
  (check-type transform transform)
  (let ((parent (%frame parent)) (child (%frame child))
        (stamp (check-finite stamp 'stamp 'tf-buffer-set)))
    (when (string= parent child)
      (error 'invalid-argument :name 'child :value child :expected "a frame other than its parent"))
    (bt:with-lock-held ((%tf-lock buffer))
      (let ((e (gethash child (%edges buffer))))
        (when (or (null e) (string/= parent (%edge-parent e))
                  (not (eq (and static t) (%edge-static e))))
          (setf e (setf (gethash child (%edges buffer)) (%make-edge parent (and static t)))))
        (let ((stamps (%edge-stamps e)) (tfs (%edge-transforms e)))
          (cond (static (setf (fill-pointer stamps) 0 (fill-pointer tfs) 0)
                        (vector-push-extend stamp stamps)
                        (vector-push-extend transform tfs))
                (t (%insert-sample stamps tfs stamp transform)
                   (%trim stamps tfs (- (aref stamps (1- (length stamps)))
                                        (tf-buffer-cache-time buffer)))))))))
  transform)

(defun %insert-sample (stamps tfs stamp transform)
  (let ((n (length stamps)))
    (if (or (zerop n) (> stamp (aref stamps (1- n))))
        (progn (vector-push-extend stamp stamps) (vector-push-extend transform tfs))
        (let ((i (position-if (lambda (s) (>= s stamp)) stamps)))
          (if (= (aref stamps i) stamp)
              (setf (aref tfs i) transform)
              (progn (vector-push-extend 0d0 stamps) (vector-push-extend nil tfs)
                     (replace stamps stamps :start1 (1+ i) :start2 i :end2 n)
                     (replace tfs tfs :start1 (1+ i) :start2 i :end2 n)
                     (setf (aref stamps i) stamp (aref tfs i) transform)))))))

(defun %trim (stamps tfs oldest)
  (let ((k (or (position-if (lambda (s) (>= s oldest)) stamps) 0)))
    (when (plusp k)
      (let ((n (length stamps)))
        (replace stamps stamps :start2 k) (replace tfs tfs :start2 k)
        (setf (fill-pointer stamps) (- n k) (fill-pointer tfs) (- n k))))))

(defun %lerp-transform (a b s)
  (make-transform (v+ (translation a) (v* (v- (translation b) (translation a)) s))
                  (slerp (rotation a) (rotation b) s)))

(defun %edge-at (e child time max-extrapolation target source)
  "The transform of edge E at TIME (NIL: newest)."
  (let* ((stamps (%edge-stamps e)) (tfs (%edge-transforms e)) (n (length stamps)))
    (flet ((fail (why) (error 'transform-unavailable :target target :source source
                                                     :reason why)))
      (cond ((%edge-static e) (aref tfs 0))
            ((null time) (aref tfs (1- n)))
            ((< time (aref stamps 0))
             (fail (format nil "time ~,6F is older than the oldest transform of ~A (~,6F)"
                           time child (aref stamps 0))))
            ((> time (aref stamps (1- n)))
             (if (<= (- time (aref stamps (1- n))) max-extrapolation)
                 (aref tfs (1- n))
                 (fail (format nil "time ~,6F is ~,1F ms past the newest transform of ~A"
                               time (* 1000 (- time (aref stamps (1- n)))) child))))
            (t (let ((i (position-if (lambda (s) (>= s time)) stamps)))
                 (if (or (zerop i) (= (aref stamps i) time))
                     (aref tfs i)
                     (let* ((t0 (aref stamps (1- i))) (t1 (aref stamps i)))
                       (%lerp-transform (aref tfs (1- i)) (aref tfs i)
                                        (/ (- time t0) (- t1 t0)))))))))))

(defun %ancestry (edges frame)
  "FRAME and its ancestors, nearest first."
  (loop with seen = '()
        for f = frame then (let ((e (gethash f edges))) (and e (%edge-parent e)))
        while f
        do (when (member f seen :test #'string=) (return (nreverse seen)))
           (push f seen)
        finally (return (nreverse seen))))

(defun lookup-transform (buffer target source &key time (max-extrapolation 0d0))
  "The transform of frame SOURCE in frame TARGET (maps SOURCE coordinates to
TARGET coordinates), at TIME in seconds (NIL: the newest sample of every
edge).  Samples are interpolated; TIME may be up to MAX-EXTRAPOLATION seconds
past an edge's newest sample (the newest is used then).  Signals
TRANSFORM-UNAVAILABLE for an unknown frame, frames without a common
ancestor, or a time outside the history.  Does not block on ROS."
  (let ((target (%frame target)) (source (%frame source)))
    (if (string= target source)
        (make-identity-transform)
        (bt:with-lock-held ((%tf-lock buffer))
          (let* ((edges (%edges buffer))
                 (up-s (%ancestry edges source))
                 (up-t (%ancestry edges target))
                 (common (find-if (lambda (f) (member f up-t :test #'string=)) up-s)))
            (unless common
              (error 'transform-unavailable
                     :target target :source source
                     :reason (if (and (null (gethash source edges))
                                      (notany (lambda (e) (string= source (%edge-parent e)))
                                              (alexandria:hash-table-values edges)))
                                 (format nil "unknown frame ~A" source)
                                 "the frames are not connected")))
            (flet ((to-common (frame)
                     ;; The transform of FRAME in COMMON.
                     (loop with acc = (make-identity-transform)
                           for f = frame then (%edge-parent e)
                           for e = (gethash f edges)
                           until (string= f common)
                           do (setf acc (transform* (%edge-at e f time (ensure-double max-extrapolation)
                                                              target source)
                                                    acc))
                           finally (return acc))))
              (transform* (transform-inv (to-common target)) (to-common source))))))))

(defun can-transform-p (buffer target source &key time (max-extrapolation 0d0))
  "True when LOOKUP-TRANSFORM with the same arguments would succeed."
  (handler-case (progn (lookup-transform buffer target source :time time
                                                               :max-extrapolation max-extrapolation)
                       t)
    (transform-unavailable () nil)))
