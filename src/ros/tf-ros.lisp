;;;; TF over ROS: a listener filling a TF-BUFFER from /tf and /tf_static
;;;; (tf2_msgs/TFMessage), and a broadcaster publishing them.

(in-package #:assembly.ros)

(defclass tf-listener ()
  ((buffer :initarg :buffer :reader tf-listener-buffer)
   (subscribers :initform '() :accessor %tf-subscribers)
   (received :initform 0 :accessor tf-listener-received)
   (bad :initform 0 :accessor tf-listener-bad))
  (:documentation "Subscribes to /tf and /tf_static and fills BUFFER."))

(defun %store-tf-message (listener msg static)
  (let ((buffer (tf-listener-buffer listener)))
    (loop for ts across (tf2_msgs-msg:transforms msg)
          do (handler-case
                 (let ((h (geometry_msgs-msg:header ts)))
                   (tf-buffer-set buffer (std_msgs-msg:frame_id h)
                                  (geometry_msgs-msg:child_frame_id ts)
                                  (msg->transform (geometry_msgs-msg:transform ts))
                                  (std_msgs-msg:stamp h) :static static)
                   (incf (tf-listener-received listener)))
               (assembly-error () (incf (tf-listener-bad listener)))))))

(defun start-tf-listener (&key (buffer (make-tf-buffer)) (tf-topic "/tf")
                            (static-topic "/tf_static"))
  "Subscribe to TF-TOPIC and STATIC-TOPIC and return a TF-LISTENER filling
BUFFER.  Transforms with NaN or infinite values are counted and skipped.
Needs a running node (START-ROS)."
  (let ((l (make-instance 'tf-listener :buffer buffer)))
    (setf (%tf-subscribers l)
          (list (%subscribe tf-topic "tf2_msgs/TFMessage"
                                   (lambda (m) (%store-tf-message l m nil)))
                (%subscribe static-topic "tf2_msgs/TFMessage"
                                   (lambda (m) (%store-tf-message l m t)))))
    l))

(defun stop-tf-listener (listener)
  "Unsubscribe LISTENER (its buffer keeps what it received)."
  (dolist (s (%tf-subscribers listener))
    (%unsubscribe s))
  (setf (%tf-subscribers listener) '())
  listener)

(defclass tf-broadcaster ()
  ((publisher :initarg :publisher :reader %tf-pub)
   (static-publisher :initarg :static-publisher :reader %tf-static-pub))
  (:documentation "Publishes transforms on /tf and (latched) /tf_static."))

(defun make-tf-broadcaster (&key (tf-topic "/tf") (static-topic "/tf_static"))
  "Advertise TF-TOPIC and STATIC-TOPIC (latched) and return a TF-BROADCASTER.
Needs a running node."
  (make-instance 'tf-broadcaster
                 :publisher (roslisp:advertise tf-topic "tf2_msgs/TFMessage")
                 :static-publisher (roslisp:advertise static-topic "tf2_msgs/TFMessage"
                                                      :latch t)))

(defun %transform-stamped (parent child transform stamp)
  (roslisp:make-message "geometry_msgs/TransformStamped"
                        (:frame_id :header) parent (:stamp :header) stamp
                        :child_frame_id child
                        :transform (transform->msg transform)))

(defun broadcast-transforms (broadcaster entries &key (stamp (ros-time-now)) static)
  "Publish ENTRIES, a list of (PARENT CHILD TRANSFORM) with frame-name
strings, as one tf2_msgs/TFMessage stamped STAMP, on /tf_static when STATIC."
  (%publish (if static (%tf-static-pub broadcaster) (%tf-pub broadcaster))
                   (roslisp:make-message
                    "tf2_msgs/TFMessage"
                    :transforms (map 'vector (lambda (e)
                                               (destructuring-bind (p c tf) e
                                                 (%transform-stamped p c tf stamp)))
                                     entries))))
