;;;; 3d vectors, quaternions, poses and transforms in double precision.
;;;;
;;;; Names follow cl-transforms (which is not packaged for Debian), but every
;;;; object here is an immutable structure of double-floats and every public
;;;; constructor rejects NaN and infinities with ASSEMBLY.CORE:NON-FINITE-VALUE.

(defpackage #:assembly.transforms
  (:use #:cl)
  (:import-from #:assembly.core
                #:assembly-error #:invalid-argument #:non-finite-value
                #:invalid-argument-value #:check-finite)
  (:documentation "Immutable double-float 3d vectors, unit quaternions, poses
and rigid transforms.  Conventions: right-handed, column vectors (a rotation
matrix M maps v to M·v), Hamilton quaternions stored as (x y z w), roll-pitch-
yaw about the fixed axes x, y, z (q = yaw_z · pitch_y · roll_x, as ROS tf).
Objects are immutable, so any thread may share and read them without locks.")
  (:export
   ;; vectors
   #:3d-vector #:3d-vector-p #:make-3d-vector #:zero-vector
   #:x #:y #:z #:w
   #:v+ #:v- #:v* #:v-neg #:v-dot #:v-cross #:v-norm #:v-normalize #:v-dist
   #:v=
   ;; quaternions
   #:quaternion #:quaternion-p #:make-quaternion #:make-identity-rotation
   #:q* #:q-inv #:q-normalize #:q-norm #:q-dot #:q=
   #:rotate #:axis-angle->quaternion #:quaternion->axis-angle
   #:rpy->quaternion #:quaternion->rpy
   #:quaternion->matrix #:matrix->quaternion
   #:slerp #:angle-between-quaternions
   #:not-a-rotation #:not-a-rotation-reason
   ;; poses and transforms
   #:pose #:pose-p #:make-pose #:make-identity-pose #:origin #:orientation
   #:transform #:transform-p #:make-transform #:make-identity-transform
   #:translation #:rotation
   #:transform* #:transform-inv #:transform-point #:transform-direction
   #:transform-pose #:pose->transform #:transform->pose
   #:translate-pose #:pose-yaw #:pose-distance
   #:pose= #:transform= #:pose->list #:list->pose))
