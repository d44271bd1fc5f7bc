;;;; A robot that only records the motions it receives: for tests of plans
;;;; and designators that need no physics.

(in-package #:assembly.platform)

(defclass logging-robot (robot)
  ((motions :initform '() :accessor %logged-motions)
   (pose :initarg :pose :initform (make-identity-pose) :accessor %logging-pose)
   (held :initform nil :accessor %logging-held)
   (lock :initform (bt:make-lock "logging robot") :reader %logging-lock)
   (zero :initform (make-software-zero) :reader %logging-zero))
  (:default-initargs :name :logging-robot)
  (:documentation "A robot without a body: PM-EXECUTE records each motion
designator and, for motions with poses, jumps to the last pose.  Its wrench
sensor is whatever a test writes into *WRENCH-STATE-FLUENT*."))

(defun logged-motions (robot)
  "The motion designators ROBOT executed, oldest first."
  (bt:with-lock-held ((%logging-lock robot)) (reverse (%logged-motions robot))))

(defmethod assembly.designators:pm-execute ((robot logging-robot) motion)
  (let ((poses (ignore-errors (assembly.designators:desig-prop-value motion :poses)))
        (type (assembly.designators:desig-prop-value motion :type)))
    (bt:with-lock-held ((%logging-lock robot))
      (push motion (%logged-motions robot))
      (when (and (consp poses) (typep (car (last poses)) 'pose))
        (setf (%logging-pose robot) (car (last poses))))
      (case type
        (:grasping (setf (%logging-held robot)
                         (assembly.designators:desig-prop-value motion :object)))
        (:releasing (setf (%logging-held robot) nil))))
    motion))

(defmethod measured-gripper-pose ((robot logging-robot))
  (bt:with-lock-held ((%logging-lock robot)) (%logging-pose robot)))

(defmethod commanded-gripper-pose ((robot logging-robot))
  (measured-gripper-pose robot))

(defmethod sensor-frame-pose ((robot logging-robot))
  (measured-gripper-pose robot))

(defmethod held-object ((robot logging-robot))
  (bt:with-lock-held ((%logging-lock robot)) (%logging-held robot)))

(defmethod zero-wrench-sensor ((robot logging-robot))
  (reset-software-zero (%logging-zero robot) (value *wrench-state-fluent*))
  :software)
