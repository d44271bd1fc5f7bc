;;;; The backend's configuration: topic, frame and service names as data, so
;;;; a real robot is a matter of parameters (ROS private parameters of the
;;;; node override the defaults, see CONFIG-FROM-PARAMETERS).

(in-package #:assembly.ros)

(defparameter +config-defaults+
  '(:master-uri nil                 ; NIL: $ROS_MASTER_URI, else localhost:11311
    :node-name "assembly_plan"
    :wrench-topic "/ft/wrench"      ; geometry_msgs/WrenchStamped, zero-compensated
    :zeroing-service "/ft_cleaner/update_offset"
    :zeroing-service-type "std_srvs/Trigger" ; or "std_srvs/Empty"
    :zeroing-timeout 1.0d0          ; s until the software fallback
    :max-wrench-age 0.1d0           ; s; older readings are dropped
    :sensor-period 0.01d0           ; s between wrench readings (100 Hz)
    :gate-periods 2                 ; a lost publisher fails a guarded motion within this
    :silence-slack 0.1d0            ; s: most a silent sensor gets beyond the gate (see SILENCE-LIMIT)
    :map-frame "map"
    :tool-frame "tool_frame"        ; between the fingertips, z out of the gripper
    :sensor-frame "ft_sensor"
    :motion-namespace "/assembly/motion" ; goal, cancel, result topics
    :motion-timeout 120d0           ; s a motion may take before it is cancelled
    :belief-marker-topic "/assembly/belief_markers"
    :goal-marker-topic "/assembly/goal_markers"
    :tf-cache-time 10d0             ; s of TF history kept
    :monitor-period 0.1d0           ; s between master liveness checks
    :verbose nil)                   ; roslisp's own log lines on stdout
  "Every configuration key with its default.")

(defstruct (ros-config (:constructor %make-ros-config (plist)))
  "Names and limits the ROS backend uses; read with CONFIG-VALUE."
  (plist '() :type list))

(defun make-ros-config (&rest plist &key &allow-other-keys)
  "A ROS-CONFIG with the keys of PLIST overriding +CONFIG-DEFAULTS+ (see that
variable for every key and its meaning).  Signals INVALID-ARGUMENT for an
unknown key."
  (loop for (k nil) on plist by #'cddr
        unless (member k +config-defaults+)
          do (error 'invalid-argument :name 'key :value k
                                      :expected (format nil "one of ~{~S~^ ~}"
                                                        (loop for (d nil) on +config-defaults+
                                                              by #'cddr collect d))))
  (let ((all (copy-list +config-defaults+)))
    (loop for (k v) on plist by #'cddr do (setf (getf all k) v))
    (%make-ros-config all)))

(defun config-value (config key)
  "The value of KEY in CONFIG (a ROS-CONFIG, or NIL for the defaults)."
  (getf (if config (ros-config-plist config) +config-defaults+) key))

(defun config-master-uri (config)
  (or (config-value config :master-uri)
      (let ((env (sb-ext:posix-getenv "ROS_MASTER_URI")))
        (and env (plusp (length env)) env))
      "http://127.0.0.1:11311"))

(defun %param-name (key)
  (substitute #\_ #\- (string-downcase (symbol-name key))))

(defun config-from-parameters (config)
  "CONFIG with every key overridden by the node's private ROS parameter of
the same name with underscores (~wrench_topic, ~zeroing_timeout, …) when it
is set.  Needs a running node."
  (let ((plist (copy-list (ros-config-plist config))))
    (loop for (k default) on +config-defaults+ by #'cddr
          for name = (format nil "~~~A" (%param-name k))
          unless (member k '(:master-uri :node-name))
            do (when (ignore-errors (roslisp:has-param name))
                 (let ((v (roslisp:get-param name)))
                   (setf (getf plist k)
                         (if (and (realp default) (realp v)) (ensure-double v) v)))))
    (%make-ros-config plist)))
