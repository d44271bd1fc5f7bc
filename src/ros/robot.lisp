;;;; The ROS robot: a platform ROBOT (a process module) whose motions go to a
;;;; driver over the motion protocol, whose wrench comes from the wrench
;;;; topic, and whose gripper pose comes from TF.  The thesis' process
;;;; modules sent the same motions (reaching, pushing, retracting with
;;;; collision modes and joint constraints, §2.8.2) to Giskard; its FL-GATE
;;;; (§3.1.1, listing 3) guarded the pushes; here the gate also watches the sensor
;;;; while the push runs.

(in-package #:assembly.ros)

(defclass ros-robot (robot)
  ((config :initarg :config :reader ros-robot-config)
   (wrench :initarg :wrench :reader ros-robot-wrench)
   (tf :initarg :tf :reader ros-robot-tf)
   (client :initarg :client :reader %ros-client :reader ros-robot-motion-client)
   (markers :initarg :markers :reader %ros-markers :reader ros-robot-markers)
   (commanded :initform nil :accessor %commanded)
   (held :initform nil :accessor %held)
   (zeroing :initform nil :accessor last-zeroing-method))
  (:default-initargs :name :ros-robot)
  (:documentation "A robot driven over ROS 1.  Make with MAKE-ROS-ROBOT
after START-ROS; free with CLOSE-ROS-ROBOT.  LAST-ZEROING-METHOD is
:HARDWARE or :SOFTWARE after ZERO-WRENCH-SENSOR."))

(defun make-ros-robot (&key (config *active-config*) (fluent *wrench-state-fluent*))
  "Subscribe to CONFIG's wrench topic (into FLUENT) and /tf, and connect a
motion client and the marker publishers.  Needs a running node (START-ROS).
Returns a ROS-ROBOT."
  (unless (ros-running-p)
    (error 'master-unreachable :uri (config-master-uri config)
                               :reason "START-ROS was not called"))
  (make-instance 'ros-robot
                 :config config
                 :wrench (start-wrench-subscriber :config config :fluent fluent)
                 :tf (start-tf-listener
                      :buffer (make-tf-buffer :cache-time (config-value config :tf-cache-time)))
                 :client (make-motion-client :config config)
                 :markers (make-marker-publisher :config config)))

(defun close-ros-robot (robot)
  "Unsubscribe ROBOT's wrench and TF subscriptions."
  (stop-wrench-subscriber (ros-robot-wrench robot))
  (stop-tf-listener (ros-robot-tf robot))
  (close-motion-client (%ros-client robot))
  robot)

(defun %gate-time (robot)
  (let ((c (ros-robot-config robot)))
    (* (config-value c :gate-periods) (config-value c :sensor-period))))

(defconstant +jitter-min-readings+ 256
  "How many readings a wrench subscriber must have seen before SILENCE-LIMIT
trusts its jitter estimate (before that: the full :SILENCE-SLACK).")

(defun silence-limit (robot)
  "How long (s) the wrench stream of the ROS-ROBOT ROBOT may be silent
before a guarded motion fails: the gate (:GATE-PERIODS × :SENSOR-PERIOD)
plus a slack sized from the delivery jitter observed lately — twice the
excess of the longest of the last +GAP-WINDOW+ inter-arrival gaps (about
10 s at 100 Hz) over the period, at least two periods, at most
:SILENCE-SLACK (used as it is until +JITTER-MIN-READINGS+ readings came)."
  (let* ((c (ros-robot-config robot))
         (period (config-value c :sensor-period))
         (cap (config-value c :silence-slack))
         (sub (ros-robot-wrench robot))
         (gap (and (>= (%gap-count sub) +jitter-min-readings+)
                   (wrench-max-recent-gap sub))))
    (+ (%gate-time robot)
       (if gap (min cap (max (* 2 period) (* 2 (- gap period)))) cap))))

(defun %watchdog (robot guarded)
  "A watchdog for SEND-MOTION-GOAL: fail when the master is gone, and for a
GUARDED motion when the wrench publisher's connection closed (a dead
driver: the reader thread's end wakes the waiting client, see
PM-EXECUTE) or the wrench fluent was silent for longer than SILENCE-LIMIT
(a live driver with a dead sensor).  Silence while unread readings wait in
the socket is this process being late, not the sensor: it fails only once
the gate plus the full :SILENCE-SLACK is over.  Returns the seconds until
it wants to run again."
  (let* ((sub (ros-robot-wrench robot))
         (hard (+ (%gate-time robot) (config-value (ros-robot-config robot) :silence-slack)))
         (fluent (wrench-subscriber-fluent sub))
         (was-connected (and guarded (wrench-publisher-connected-p sub))))
    (lambda ()
      (unless (value *master-connected-fluent*)
        (error 'ros-connection-lost :what "the ROS master stopped answering"))
      (when guarded
        (let ((age (assembly.fluents:fluent-last-pulse-age fluent))
              (limit (silence-limit robot)))
          (when (and was-connected (not (wrench-publisher-connected-p sub)))
            (error 'wrench-stream-lost
                   :what (format nil "the publisher of ~A disconnected" (wrench-subscriber-topic sub))
                   :silence (or age 0d0) :fluent fluent :within (%gate-time robot)))
          (cond ((and age (<= age limit)) (- limit age))
                ((and age (< age hard) (wrench-input-pending-p sub)) 0.001d0)
                (t (error 'wrench-stream-lost
                          :what (format nil "nothing on ~A" (wrench-subscriber-topic sub))
                          :silence (or age limit) :fluent fluent :within limit))))))))

(defun %prop (motion key)
  (assembly.designators:desig-prop-value motion key))

(defun motion->goal (motion &key (frame "map"))
  "The MOTION-GOAL for the motion designator MOTION (docs/interfaces.md)."
  (let ((type (%prop motion :type)))
    (unless (member type +motion-types+)
      (error 'invalid-argument :name 'motion :value motion
                               :expected "a motion of the vocabulary in docs/interfaces.md"))
    (make-motion-goal :motion type :frame frame
                      :poses (let ((p (%prop motion :poses))) (if (listp p) p (list p)))
                      :constraints (let ((c (%prop motion :constraints)))
                                     (if (listp c) c (list c)))
                      :collision-mode (or (%prop motion :collision-mode)
                                          (if (eq type :pushing) :allow-all :avoid-all))
                      :object (%prop motion :object) :target (%prop motion :target)
                      :pose (%prop motion :pose))))

(defmethod assembly.designators:pm-execute ((robot ros-robot) motion)
  "Send MOTION to the driver and block until it is done.  Pushing motions
are gated on the wrench stream: FL-GATE before, and the motion is cancelled
and WRENCH-STREAM-LOST (a FLUENT-INACTIVE) signalled when the publisher's
connection closes (the reader thread's end wakes this thread) or no
reading came for SILENCE-LIMIT (the gate plus a slack sized from the
observed jitter).  Any motion fails with ROS-CONNECTION-LOST
when the master goes away.  Evaporating the calling task cancels the goal
(the driver stops where it is).  Returns the detected pose for :DETECTING,
else MOTION."
  (let* ((config (ros-robot-config robot))
         (goal (motion->goal motion :frame (config-value config :map-frame)))
         (guarded (eq (motion-goal-motion goal) :pushing))
         (fluent (wrench-subscriber-fluent (ros-robot-wrench robot))))
    (when guarded (assembly.fluents:fl-gate fluent :within (silence-limit robot)))
    (when (motion-goal-poses goal)
      (ignore-errors (publish-goal-poses (%ros-markers robot) (motion-goal-poses goal)))
      (setf (%commanded robot) (car (last (motion-goal-poses goal)))))
    (let* ((client (%ros-client robot))
           ;; a closed wrench connection wakes the waiting client at once
           (wake (and guarded
                      (%add-wrench-listener (ros-robot-wrench robot)
                                            (lambda () (wake-motion-client client)))))
           (result (unwind-protect
                        (send-motion-goal client goal
                                          :timeout (config-value config :motion-timeout)
                                          :watchdog (%watchdog robot guarded)
                                          :check-period (if guarded
                                                            (/ (%gate-time robot) 2)
                                                            0.05d0))
                     (when wake (%remove-wrench-listener (ros-robot-wrench robot) wake)))))
      (setf (%held robot) (motion-result-held result))
      (if (eq (motion-goal-motion goal) :detecting)
          (motion-result-detected-pose result)
          motion))))

(defmethod measured-gripper-pose ((robot ros-robot))
  (let ((c (ros-robot-config robot)))
    (transform->pose (lookup-transform (tf-listener-buffer (ros-robot-tf robot))
                                       (config-value c :map-frame)
                                       (config-value c :tool-frame)))))

(defmethod sensor-frame-pose ((robot ros-robot))
  (let ((c (ros-robot-config robot)))
    (transform->pose (lookup-transform (tf-listener-buffer (ros-robot-tf robot))
                                       (config-value c :map-frame)
                                       (config-value c :sensor-frame)))))

(defmethod commanded-gripper-pose ((robot ros-robot))
  (or (%commanded robot) (measured-gripper-pose robot)))

(defmethod held-object ((robot ros-robot)) (%held robot))

(defmethod assembly.platform:robot-wrench-fluent ((robot ros-robot))
  (wrench-subscriber-fluent (ros-robot-wrench robot)))

(defmethod robot-time ((robot ros-robot)) (ros-time-now))

(defmethod zero-wrench-sensor ((robot ros-robot))
  (setf (last-zeroing-method robot)
        (zero-over-ros (ros-robot-wrench robot) :config (ros-robot-config robot))))
