;;;; Conversions between ROS messages and our immutable geometry.  Values
;;;; from the wire are checked: NaN and infinities signal NON-FINITE-VALUE.

(in-package #:assembly.ros)

(defun ros-time-now ()
  "The node's current ROS time in seconds (wall time unless /use_sim_time)."
  (roslisp:ros-time))

(declaim (inline %wire))
(defun %wire (v name where)
  "V as a double when finite; else signal NON-FINITE-VALUE.  Tests NaN by
its bits first: comparing a NaN traps with SBCL's default float traps."
  (if (and (floatp v) (or (sb-ext:float-nan-p v) (sb-ext:float-infinity-p v)))
      (error 'non-finite-value :name name :value v :where where)
      (check-finite v name where)))

(defun %vec (msg where)
  (roslisp:with-fields (x y z) msg
    (make-3d-vector (%wire x 'x where) (%wire y 'y where) (%wire z 'z where))))

(defun %quat (msg where)
  (roslisp:with-fields (x y z w) msg
    (make-quaternion (%wire x 'x where) (%wire y 'y where)
                     (%wire z 'z where) (%wire w 'w where))))

(defun msg->pose (msg)
  "A POSE from a geometry_msgs/Pose MSG.  Signals NON-FINITE-VALUE."
  (make-pose (%vec (geometry_msgs-msg:position msg) "Pose.position")
             (%quat (geometry_msgs-msg:orientation msg) "Pose.orientation")))

(defun pose->msg (pose)
  "A geometry_msgs/Pose from POSE."
  (let ((o (origin pose)) (q (orientation pose)))
    (roslisp:make-message "geometry_msgs/Pose"
                          (:x :position) (x o) (:y :position) (y o) (:z :position) (z o)
                          (:x :orientation) (x q) (:y :orientation) (y q)
                          (:z :orientation) (z q) (:w :orientation) (w q))))

(defun msg->transform (msg)
  "A TRANSFORM from a geometry_msgs/Transform MSG.  Signals NON-FINITE-VALUE."
  (make-transform (%vec (geometry_msgs-msg:translation msg) "Transform.translation")
                  (%quat (geometry_msgs-msg:rotation msg) "Transform.rotation")))

(defun transform->msg (tf)
  "A geometry_msgs/Transform from the TRANSFORM TF."
  (let ((o (translation tf)) (q (rotation tf)))
    (roslisp:make-message "geometry_msgs/Transform"
                          (:x :translation) (x o) (:y :translation) (y o)
                          (:z :translation) (z o)
                          (:x :rotation) (x q) (:y :rotation) (y q)
                          (:z :rotation) (z q) (:w :rotation) (w q))))

(defun msg->wrench (msg &key (frame :sensor))
  "A WRENCH from a geometry_msgs/WrenchStamped MSG, stamped with its header
time (seconds).  Signals NON-FINITE-VALUE for NaN or infinite components."
  (let ((w (geometry_msgs-msg:wrench msg)))
    (make-wrench :force (%vec (geometry_msgs-msg:force w) "Wrench.force")
                 :torque (%vec (geometry_msgs-msg:torque w) "Wrench.torque")
                 :stamp (std_msgs-msg:stamp (geometry_msgs-msg:header msg))
                 :frame frame)))

(defun wrench->msg (wrench &key (frame-id "ft_sensor") (seq 0) stamp)
  "A geometry_msgs/WrenchStamped from WRENCH in FRAME-ID, with header SEQ and
STAMP (default: the wrench's own stamp)."
  (let ((f (wrench-force wrench)) (tq (wrench-torque wrench)))
    (roslisp:make-message "geometry_msgs/WrenchStamped"
                          (:frame_id :header) frame-id
                          (:seq :header) seq
                          (:stamp :header) (or stamp (wrench-stamp wrench))
                          (:x :force :wrench) (x f) (:y :force :wrench) (y f)
                          (:z :force :wrench) (z f)
                          (:x :torque :wrench) (x tq) (:y :torque :wrench) (y tq)
                          (:z :torque :wrench) (z tq))))
