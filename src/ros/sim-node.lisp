;;;; Any platform robot as a ROS node — in practice the simulated robot —
;;;; speaking the same interface a real robot's drivers do: the wrench topic,
;;;; TF of the tool and sensor frames, the zeroing service and the motion
;;;; protocol.  A plan in another process drives it through the master
;;;; exactly as it would drive hardware.  scripts/sim-node is the command.
;;;;
;;;; The force-torque driver can run as a separate process (RUN-FT-DRIVER):
;;;; the robot node then publishes raw wrenches on an internal topic and the
;;;; driver relays them, compensated, and serves zeroing — as on the
;;;; thesis' robot, where ft_cleaner was its own node.  Killing that process
;;;; is how the tests lose the wrench publisher mid-push.

(in-package #:assembly.ros)

(defun goal->motion (goal)
  "The motion designator of the MOTION-GOAL GOAL (the inverse of MOTION->GOAL)."
  (let ((m (motion-goal-motion goal)))
    (assembly.designators:make-designator
     :motion
     (append (list (list :type m))
             (when (member m '(:reaching :pushing :retracting))
               (list (list :poses (motion-goal-poses goal))
                     (list :collision-mode (motion-goal-collision-mode goal))
                     (list :constraints (motion-goal-constraints goal))))
             (when (motion-goal-object goal) (list (list :object (motion-goal-object goal))))
             (when (motion-goal-target goal) (list (list :target (motion-goal-target goal))))
             (when (motion-goal-pose goal) (list (list :pose (motion-goal-pose goal))))))))

(defun %safe-pose (thunk)
  (handler-case (funcall thunk) (serious-condition () nil)))

(defun %make-goal-handler (robot)
  (lambda (goal)
    (let ((value (assembly.designators:pm-execute robot (goal->motion goal))))
      (list :status :succeeded
            :pose (%safe-pose (lambda () (measured-gripper-pose robot)))
            :detected-pose (and (eq (motion-goal-motion goal) :detecting)
                                (typep value 'pose) value)
            :held (%safe-pose (lambda () (held-object robot)))))))

(defun %settle-heap ()
  "One full collection now, at the start of a node's timed work: the code
and data loaded at start-up sit in the youngest generation, and the first
collection that copies them pauses the process for tens of milliseconds
(36 ms measured in the bench publisher) — in the middle of a push, or of a
sensor stream, if left to chance.  Later nursery collections are short."
  (sb-ext:gc :full t))

(defun %spawn (name fn)
  (bt:make-thread fn :name name))

(defun %wrench-relay (fluent publisher frame-id stop)
  "Publish every pulse of FLUENT (a WRENCH) on PUBLISHER, stamped now."
  (let ((seq 0) (pulses (assembly.fluents:pulsed fluent :handle-missed-pulses :once)))
    (loop until (funcall stop)
          do (when (assembly.fluents:wait-for pulses :timeout 0.5)
               (let ((w (value fluent)))
                 (when (typep w 'wrench)
                   (ignore-errors
                    (%publish publisher
                                     (wrench->msg w :frame-id frame-id :seq (incf seq)
                                                    :stamp (ros-time-now))))))))))

(defun %serve-zeroing (name mode zero-fn)
  "Register NAME as a std_srvs/Trigger service.  MODE :NORMAL calls ZERO-FN;
:HANG never answers (a driver that hangs); :ABSENT registers nothing."
  (ecase mode
    (:absent nil)
    ((:normal :hang)
     (roslisp:register-service-fn
      name
      (lambda (req)
        (declare (ignore req))
        (when (eq mode :hang)
          ;; Simulates a driver that never answers; ends when the node does.
          (loop (sleep 1)))
        (let ((how (funcall zero-fn)))
          (make-instance 'std_srvs-srv:Trigger-response
                         :success t :message (format nil "zeroed (~(~A~))" how))))
      'std_srvs-srv:Trigger))))

(defun run-sim-node (robot &key (config (make-ros-config :node-name "assembly_sim"))
                             (wrench-topic (config-value config :wrench-topic))
                             (zeroing :normal) (tf-rate 50) (idle-step 0.01d0)
                             (stop (lambda () nil)))
  "Run ROBOT (a platform ROBOT, e.g. a simulated robot) as a ROS node until
STOP returns true (checked a few times a second).  Publishes every reading
of ROBOT's wrench fluent on WRENCH-TOPIC, the tool and sensor frames on /tf
at TF-RATE Hz (parent: CONFIG's map frame), serves CONFIG's zeroing service
(ZEROING :NORMAL, :HANG or :ABSENT) and executes motion-protocol goals one
at a time.  Between goals the robot idles in IDLE-STEP chunks (ROBOT-SLEEP),
so a simulated sensor keeps publishing.  Blocks; starts and stops the node."
  (let* ((config (start-ros :config config :from-parameters t))
         (done nil)
         (stop-p (lambda () (or done (funcall stop))))
         (threads '())
         (server nil))
    (unwind-protect
         (let ((wpub (roslisp:advertise wrench-topic "geometry_msgs/WrenchStamped"))
               (tfb (make-tf-broadcaster))
               (map (config-value config :map-frame)))
           (%serve-zeroing (config-value config :zeroing-service) zeroing
                           (lambda () (zero-wrench-sensor robot)))
           (setf server (start-motion-server (%make-goal-handler robot) :config config))
           (%settle-heap)
           (push (%spawn "sim node wrench relay (ros)"
                         (lambda () (%wrench-relay (assembly.platform:robot-wrench-fluent robot)
                                                   wpub (config-value config :sensor-frame)
                                                   stop-p)))
                 threads)
           (push (%spawn "sim node idle (ros)"
                         (lambda () (loop until (funcall stop-p)
                                          do (if (bt:with-recursive-lock-held ((%ms-lock server))
                                                   (let ((cur (%current server)))
                                                     (and cur (bt:thread-alive-p (cdr cur)))))
                                                 (sleep idle-step)
                                                 (assembly.platform:robot-sleep robot idle-step)))))
                 threads)
           (loop until (funcall stop-p)
                 do (let ((tool (%safe-pose (lambda () (measured-gripper-pose robot))))
                          (sensor (%safe-pose (lambda () (sensor-frame-pose robot)))))
                      (ignore-errors
                       (broadcast-transforms
                        tfb (append (and tool (list (list map (config-value config :tool-frame)
                                                          (pose->transform tool))))
                                    (and sensor (list (list map (config-value config :sensor-frame)
                                                            (pose->transform sensor))))))))
                    ;; TF is published at a rate; nothing to synchronise on.
                    (sleep (/ 1d0 tf-rate))))
      (setf done t)
      (when server (stop-motion-server server))
      (dolist (th threads) (ignore-errors (bt:join-thread th)))
      (stop-ros))))

(defun run-ft-driver (&key (config (make-ros-config :node-name "assembly_ft_driver"))
                        (in-topic "/sim/ft_raw")
                        (out-topic (config-value config :wrench-topic))
                        (stop (lambda () nil)))
  "Relay the raw wrench on IN-TOPIC to OUT-TOPIC minus an offset, and serve
CONFIG's zeroing service (std_srvs/Trigger), which makes the last raw
reading the offset — a stand-in for a force-torque driver with its cleaner
node.  Runs until STOP returns true; starts and stops the node."
  (let ((config (start-ros :config config :from-parameters t))
        (offset nil) (last nil) (lock (bt:make-lock "ft driver")))
    (unwind-protect
         (let ((pub (roslisp:advertise out-topic "geometry_msgs/WrenchStamped")))
           (%subscribe
            in-topic "geometry_msgs/WrenchStamped"
            (lambda (m)
              (let ((w (handler-case (msg->wrench m) (assembly-error () nil))))
                (when w
                  (let ((out (bt:with-lock-held (lock)
                               (setf last w)
                               (if offset (assembly.platform:wrench- w offset) w))))
                    (%publish pub (wrench->msg out :frame-id (std_msgs-msg:frame_id
                                                                     (geometry_msgs-msg:header m))
                                                          :seq (std_msgs-msg:seq
                                                                (geometry_msgs-msg:header m)))))))))
           (%serve-zeroing (config-value config :zeroing-service) :normal
                           (lambda () (bt:with-lock-held (lock) (setf offset last)) :offset))
           (%settle-heap)
           (loop until (funcall stop) do (sleep 0.2)))
      (stop-ros))))

;;; The command line of scripts/sim-node.

(defparameter +sim-node-options+
  '((:master-uri :string nil) (:node-name :string nil)
    (:wrench-topic :string nil) (:zeroing-service :string nil)
    (:zeroing ("normal" "hang" "absent") :normal)
    (:robot ("sim" "logging") :sim)
    (:sensor ("ideal" "realistic") :ideal) (:sensor-rate :real 100d0)
    (:real-time-factor :real 1d0)
    (:scene :string nil)
    (:fake-wrench-hz :real 0d0)
    (:ft-driver :flag nil) (:in-topic :string "/sim/ft_raw")
    (:bench-publisher :flag nil) (:rate :real 1000d0) (:count :integer 10000)
    (:stats-file :string nil)
    (:tf-rate :real 50d0))
  "Options of scripts/sim-node (see its header).")

(defun %config-from-options (opts default-name)
  (apply #'make-ros-config
         :node-name (or (getf opts :node-name) default-name)
         (append (and (getf opts :master-uri) (list :master-uri (getf opts :master-uri)))
                 (and (getf opts :wrench-topic) (list :wrench-topic (getf opts :wrench-topic)))
                 (and (getf opts :zeroing-service)
                      (list :zeroing-service (getf opts :zeroing-service))))))

(defun %fake-wrench-thread (robot hz stop)
  "Pulse ROBOT's wrench fluent with a zero wrench at HZ (a robot without a
sensor model, e.g. the logging robot)."
  (%spawn "fake wrench (ros)"
          (lambda ()
            (let ((fluent (assembly.platform:robot-wrench-fluent robot))
                  (period (/ 1d0 hz)) (next (monotonic-seconds)))
              (loop until (funcall stop)
                    do (setf (value fluent) (make-wrench :stamp (monotonic-seconds)))
                       (incf next period)
                       (let ((wait (- next (monotonic-seconds))))
                         (when (plusp wait) (sleep wait))))))))

(defun %make-node-robot (opts)
  (ecase (getf opts :robot)
    (:logging (make-instance 'assembly.platform:logging-robot))
    (:sim (let ((scene (getf opts :scene)))
            (funcall (if scene
                       (lambda (&rest args) (apply #'make-scene-robot scene args))
                       (lambda (&rest args)
                         (apply #'uiop:symbol-call :assembly.sim :make-sim-robot
                                :belief nil :real-time-factor 1d0 args)))
                   :sensor (getf opts :sensor)
                   :real-time-factor (getf opts :real-time-factor)
                   :sensor-options (list :rate-hz (getf opts :sensor-rate)))))))

(defun sim-node-main (args)
  "Entry point of scripts/sim-node: parse ARGS (strings), run the node until
SIGTERM/SIGINT, exit."
  ;; Fewer nursery collections: GC pauses are the jitter of the topics.
  (setf (sb-ext:bytes-consed-between-gcs) (* 256 1024 1024))
  (let* ((opts (parse-command-line args +sim-node-options+))
         (stop nil)
         (stop-fn (lambda () stop)))
    (flet ((on-signal (signal info context)
             (declare (ignore signal info context))
             (setf stop t)))
      (sb-sys:enable-interrupt sb-unix:sigterm #'on-signal)
      (sb-sys:enable-interrupt sb-unix:sigint #'on-signal))
    (cond
      ((getf opts :bench-publisher)
       (run-bench-publisher :config (%config-from-options opts "assembly_bench_publisher")
                            :rate (getf opts :rate) :count (getf opts :count)
                            :stats-file (getf opts :stats-file)))
      ((getf opts :ft-driver)
        (run-ft-driver :config (%config-from-options opts "assembly_ft_driver")
                       :in-topic (getf opts :in-topic) :stop stop-fn))
      (t
        (let* ((robot (%make-node-robot opts))
               (config (%config-from-options opts "assembly_sim"))
               (fake (and (plusp (getf opts :fake-wrench-hz))
                          (%fake-wrench-thread robot (getf opts :fake-wrench-hz) stop-fn))))
          (unwind-protect
               (run-sim-node robot :config config
                                   :wrench-topic (config-value config :wrench-topic)
                                   :zeroing (getf opts :zeroing)
                                   :tf-rate (getf opts :tf-rate) :stop stop-fn)
            (setf stop t)
            (when fake (bt:join-thread fake))))))
    (sb-ext:exit :code 0 :abort t)))

(defun %gc-counter ()
  "Count this image's garbage collections from now on: returns a function of
no arguments giving (values collections gc-run-time-ms) since the call."
  (let* ((count 0) (hook (lambda () (incf count)))
         (run0 sb-ext:*gc-run-time*))
    (push hook sb-ext:*after-gc-hooks*)
    (lambda ()
      (values count (/ (* 1000d0 (- sb-ext:*gc-run-time* run0))
                       internal-time-units-per-second)))))

(defun run-bench-publisher (&key (config (make-ros-config :node-name "assembly_bench_publisher"))
                              (topic (config-value config :wrench-topic))
                              (rate 1000d0) (count 10000) (connect-timeout 30)
                              stats-file)
  "Publish COUNT WrenchStamped on TOPIC at RATE Hz (header seq 1…COUNT,
stamped just before each publish), once a subscriber is connected; then
stop.  Paced against the monotonic clock, so a late tick is followed by a
quick one.  When STATS-FILE is given, write there (as a Lisp plist) the
publisher's own timing: how late each tick started (µs, :LATE-P50 …) and
how long each ROSLISP:PUBLISH took (µs, :PUBLISH-P50 …), its GC count and
time, and (:SENT) the ROS time each publish call returned, by seq — the
part of a latency tail that is the sender's.  Used by
bench/ros.lisp; returns the number published."
  (setf (sb-ext:bytes-consed-between-gcs) (* 256 1024 1024)) ; fewer GC pauses
  (start-ros :config config :from-parameters nil)
  (unwind-protect
       (let ((pub (roslisp:advertise topic "geometry_msgs/WrenchStamped"))
             (deadline (+ (monotonic-seconds) connect-timeout))
             (period (/ 1d0 rate))
             (late (make-array count :element-type 'double-float :initial-element 0d0))
             (took (make-array count :element-type 'double-float :initial-element 0d0))
             (sent (make-array count :element-type 'double-float :initial-element 0d0)))
         (loop until (or (plusp (roslisp:num-subscribers pub)) (> (monotonic-seconds) deadline))
               do (sleep 0.01))
         (sleep 0.5)                    ; let the subscriber settle
         (%settle-heap)
         (let ((next (monotonic-seconds)) (force (make-3d-vector 0.5 -0.25 1))
               (torque (make-3d-vector 0.01 0.02 0.03))
               (gcs (%gc-counter)))
           (loop for i from 1 to count
                 do (let ((t0 (monotonic-seconds)))
                      (%publish pub (wrench->msg (make-wrench :force force :torque torque)
                                                 :seq i :stamp (ros-time-now)))
                      (setf (aref sent (1- i)) (ros-time-now)
                            (aref late (1- i)) (* 1d6 (- t0 next))
                            (aref took (1- i)) (* 1d6 (- (monotonic-seconds) t0))))
                    (incf next period)
                    (let ((wait (- next (monotonic-seconds))))
                      (when (plusp wait) (sleep wait))))
           (when stats-file
             (multiple-value-bind (n ms) (funcall gcs)
               (with-open-file (out stats-file :direction :output :if-exists :supersede)
                 (with-standard-io-syntax
                   (prin1 (list :late-p50 (percentile late 50) :late-p99 (percentile late 99)
                                :late-max (reduce #'max late)
                                :publish-p50 (percentile took 50) :publish-p99 (percentile took 99)
                                :publish-max (reduce #'max took)
                                :gc-count n :gc-ms ms
                                :sent (coerce sent 'list))
                          out)))))
           (sleep 0.5)
           count))
    (stop-ros)))
