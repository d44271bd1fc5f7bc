;;;; scripts/bench transforms [--json FILE] [--iterations N]
;;;;
;;;; Cost of the hot transform functions, called out of line (through a
;;;; function object, as a caller without type declarations would), in
;;;; nanoseconds per call and bytes allocated per call.

(quiet-load "assembly/transforms")

(defpackage #:assembly.bench.transforms
  (:use #:cl #:assembly.transforms))
(in-package #:assembly.bench.transforms)

(defparameter *spec* '((:json :string nil) (:iterations :integer 1000000)))

(defvar *sink* nil)

(defun measure (fn args n)
  "Call FN on ARGS N times; return ns per call and bytes consed per call (best of 3)."
  (let ((best-ns most-positive-double-float) (bytes 0d0))
    (dotimes (round 3)
      (let ((before (sb-ext:get-bytes-consed))
            (start (assembly.core:monotonic-seconds)))
        (dotimes (i n) (setf *sink* (apply fn args)))
        (let ((ns (/ (* 1d9 (- (assembly.core:monotonic-seconds) start)) n)))
          (when (< ns best-ns)
            (setf best-ns ns
                  bytes (/ (float (- (sb-ext:get-bytes-consed) before) 1d0) n))))))
    (values best-ns bytes)))

(defun main ()
  ;; SBCL 2.2.9 removes --end-toplevel-options (and everything before it) from
  ;; *POSIX-ARGV*, so SCRIPT-ARGS can come back empty; the options are then the
  ;; rest of *POSIX-ARGV*.
  (let* ((options (assembly.core:parse-command-line
                   (or (assembly.core:script-args) (rest sb-ext:*posix-argv*)) *spec*))
         (n (getf options :iterations))
         (v (make-3d-vector 0.1d0 -0.2d0 0.7d0))
         (u (make-3d-vector 1.5d0 0.25d0 -3d0))
         (q (rpy->quaternion 0.3d0 -0.4d0 1.2d0))
         (r (rpy->quaternion -1.1d0 0.2d0 0.5d0))
         (tf (make-transform v q))
         (tf2 (make-transform u r))
         (pose (make-pose u r))
         (m (quaternion->matrix q))
         (cases
           `(("make-3d-vector" ,#'make-3d-vector (0.1d0 0.2d0 0.3d0))
             ("make-3d-vector (integers)" ,#'make-3d-vector (1 2 3))
             ("v+" ,#'v+ (,v ,u))
             ("v-cross" ,#'v-cross (,v ,u))
             ("v-norm" ,#'v-norm (,v))
             ("q*" ,#'q* (,q ,r))
             ("rotate" ,#'rotate (,q ,v))
             ("transform-point" ,#'transform-point (,tf ,u))
             ("transform*" ,#'transform* (,tf ,tf2))
             ("transform-inv" ,#'transform-inv (,tf))
             ("transform-pose" ,#'transform-pose (,tf ,pose))
             ("make-pose" ,#'make-pose (,v ,q))
             ("rpy->quaternion" ,#'rpy->quaternion (0.3d0 -0.4d0 1.2d0))
             ("quaternion->rpy" ,#'quaternion->rpy (,q))
             ("quaternion->matrix" ,#'quaternion->matrix (,q))
             ("matrix->quaternion" ,#'matrix->quaternion (,m))
             ("slerp" ,#'slerp (,q ,r 0.3d0))
             ("angle-between-quaternions" ,#'angle-between-quaternions (,q ,r))
             ("pose-distance" ,#'pose-distance (,pose ,(make-pose v q)))))
         (results '()))
    (format t "~&transforms: ~D calls per function, best of 3, out-of-line calls~%" n)
    (format t "~30A ~10@A ~10@A~%" "function" "ns/call" "bytes/call")
    (dolist (c cases)
      (destructuring-bind (name fn args) c
        (multiple-value-bind (ns bytes) (measure fn args n)
          (format t "~30A ~10,1F ~10,1F~%" name ns bytes)
          (push (list :function name :ns_per_call ns :bytes_per_call bytes) results))))
    (when (getf options :json)
      (assembly.core:write-json-file
       (getf options :json)
       (list :area "transforms" :iterations n
             :transform_point_ns (getf (find "transform-point" results
                                              :key (lambda (r) (getf r :function))
                                              :test #'string=)
                                        :ns_per_call)
             :functions (reverse results))))))

(main)
