;;;; The motion protocol over ROS topics: a client that sends a goal and
;;;; blocks for its result (cancelling on any non-local exit), and a server
;;;; that runs one goal at a time in its own thread (a new goal preempts the
;;;; running one, as an actionlib simple server does).

(in-package #:assembly.ros)

(defun %topic (ns leaf) (format nil "~A/~A" (string-right-trim "/" ns) leaf))

(defun %string-msg (text) (roslisp:make-message "std_msgs/String" :data text))

;;; Client.

(defclass motion-client ()
  ((name :initarg :name :reader motion-client-name)
   (namespace :initarg :namespace :reader motion-client-namespace)
   (goal-pub :accessor %goal-pub) (cancel-pub :accessor %cancel-pub)
   (result-sub :accessor %result-sub)
   (next-id :initform 0 :accessor %next-id)
   (results :initform (make-hash-table) :reader %results)
   (lock :initform (bt:make-lock "motion client") :reader %mc-lock)
   (cv :initform (bt:make-condition-variable) :reader %mc-cv))
  (:documentation "Sends motion goals and collects their results."))

(defun make-motion-client (&key (config *active-config*)
                             (namespace (config-value config :motion-namespace))
                             (name roslisp:*ros-node-name*))
  "A MOTION-CLIENT on NAMESPACE, identified to drivers by NAME (default the
node name).  Needs a running node."
  (let ((c (make-instance 'motion-client :name name :namespace namespace)))
    (setf (%goal-pub c) (roslisp:advertise (%topic namespace "goal") "std_msgs/String")
          (%cancel-pub c) (roslisp:advertise (%topic namespace "cancel") "std_msgs/String")
          (%result-sub c)
          (%subscribe (%topic namespace "result") "std_msgs/String"
                             (lambda (m) (%on-result c (std_msgs-msg:data m)))))
    c))

(defun %on-result (client text)
  (let ((r (handler-case (decode-motion-result text)
             (bad-motion-message (e) (log-event :warn "~A" e) nil))))
    (when (and r (equal (motion-result-client r) (motion-client-name client)))
      (bt:with-lock-held ((%mc-lock client))
        (setf (gethash (motion-result-id r) (%results client)) r)
        (sb-thread:condition-broadcast (%mc-cv client))))))

(defun motion-client-connected-p (client)
  "True when a driver listens to CLIENT's goals and CLIENT receives its
results (both peer-to-peer connections are up)."
  (%server-connected-p client))

(defun %server-connected-p (client)
  (and (plusp (roslisp:num-subscribers (%goal-pub client)))
       (let ((sub (gethash (roslisp::fully-qualified-name
                            (%topic (motion-client-namespace client) "result"))
                           roslisp::*subscriptions*)))
         (and sub (roslisp::publisher-connections sub) t))))

(defun cancel-motion-goal (client id)
  "Ask the driver to stop goal ID of CLIENT where it is.  Does not block."
  (ignore-errors
   (%publish (%cancel-pub client)
                    (%string-msg (encode-motion-cancel (motion-client-name client) id)))))

(defun send-motion-goal (client goal &key (timeout 120) (connect-timeout 5) watchdog
                                       (check-period 0.05))
  "Send GOAL (a MOTION-GOAL; its CLIENT and ID are filled in) and block until
the driver's MOTION-RESULT arrives, which is returned.  Waits up to
CONNECT-TIMEOUT seconds for a driver on the goal topic (else signals
ROS-CONNECTION-LOST).  WATCHDOG, when given, is called in this thread at
least every CHECK-PERIOD seconds (and returns seconds until it wants to be
called again, or NIL); it may signal a condition to abort.  Any non-local
exit before the result (a watchdog failure, evaporation of this task, a
TIMEOUT) publishes a cancel for the goal.  Signals MOTION-GOAL-FAILED for
ABORTED, REJECTED and unrequested PREEMPTED results."
  (let ((deadline (+ (monotonic-seconds) connect-timeout)))
    (loop until (%server-connected-p client)
          do (when (> (monotonic-seconds) deadline)
               (error 'ros-connection-lost
                      :what (format nil "no motion driver on ~A/goal within ~D s"
                                    (motion-client-namespace client) connect-timeout)))
             ;; Connections are made by roslisp's threads; poll their state.
             (sleep 0.01)))
  (let* ((id (bt:with-lock-held ((%mc-lock client)) (incf (%next-id client))))
         (goal (let ((g (copy-motion-goal goal)))
                 (setf (motion-goal-client g) (motion-client-name client)
                       (motion-goal-id g) id)
                 g))
         (finished nil)
         (end (+ (monotonic-seconds) timeout)))
    (unwind-protect
         (progn
           (%publish (%goal-pub client) (%string-msg (encode-motion-goal goal)))
           (let ((result
                   (loop
                     (let ((r (bt:with-lock-held ((%mc-lock client))
                                (let ((r (gethash id (%results client))))
                                  (or r
                                      (let* ((want (and watchdog (funcall watchdog)))
                                             (wait (max 0.0005 (min check-period
                                                                    (or want check-period)
                                                                    (- end (monotonic-seconds))))))
                                        (bt:condition-wait (%mc-cv client) (%mc-lock client)
                                                           :timeout wait)
                                        (gethash id (%results client))))))))
                       (when r (return r))
                       (when (> (monotonic-seconds) end)
                         (error 'motion-goal-failed :status :timeout :goal-id id
                                                    :reason (format nil "no result within ~D s" timeout)))))))
             (setf finished t)
             (bt:with-lock-held ((%mc-lock client)) (remhash id (%results client)))
             (unless (eq (motion-result-status result) :succeeded)
               (error 'motion-goal-failed :status (motion-result-status result)
                                          :reason (motion-result-reason result) :goal-id id))
             result))
      (unless finished (cancel-motion-goal client id)))))

(defun wake-motion-client (client)
  "Wake every thread of CLIENT waiting in SEND-MOTION-GOAL, so it runs its
watchdog now.  Any thread may call it; does not block for long."
  (bt:with-lock-held ((%mc-lock client))
    (sb-thread:condition-broadcast (%mc-cv client))))

(defun close-motion-client (client)
  "Unsubscribe CLIENT from results.  Goals it still waits for time out."
  (%unsubscribe (%result-sub client))
  client)

;;; Server.

(defclass motion-server ()
  ((handler :initarg :handler :reader %handler)
   (namespace :initarg :namespace :reader motion-server-namespace)
   (result-pub :accessor %result-pub)
   (subs :initform '() :accessor %ms-subs)
   (current :initform nil :accessor %current)   ; (goal . thread)
   (lock :initform (bt:make-recursive-lock "motion server") :reader %ms-lock))
  (:documentation "Executes motion goals from the goal topic one at a time."))

(defun publish-motion-result (server result)
  "Publish RESULT (a MOTION-RESULT) on SERVER's result topic."
  (%publish (%result-pub server) (%string-msg (encode-motion-result result))))

(defvar *goal-running* nil
  "Bound in a goal thread: a cons whose car is T while the handler may still
be preempted, NIL once it has finished (then a preemption is ignored).")

(defun %preempt-current (server)
  "Stop the running goal's thread (it unwinds; the handler stops the robot).
The throw happens only while the handler runs, never while the result is
being published."
  (let ((cur (bt:with-recursive-lock-held ((%ms-lock server)) (%current server))))
    (when (and cur (bt:thread-alive-p (cdr cur)))
      (ignore-errors
       (bt:interrupt-thread (cdr cur)
                            (lambda ()
                              (when (and *goal-running* (car *goal-running*))
                                (throw '%motion-preempted :preempted)))))
      (ignore-errors (bt:join-thread (cdr cur))))))

(defun %run-goal (server goal)
  (let ((status :preempted) (reason "cancelled") (extra '())
        (*goal-running* (list t)))
    (unwind-protect
         (catch '%motion-preempted
           (handler-case
               (let ((plist (funcall (%handler server) goal)))
                 (setf status (getf plist :status :succeeded) reason (getf plist :reason "")
                       extra plist))
             (serious-condition (e)
               (setf status (if (typep e 'bad-motion-message) :rejected :aborted)
                     reason (princ-to-string e))))
           ;; still inside the CATCH: from here on a preemption does nothing
           (setf (car *goal-running*) nil))
      (setf (car *goal-running*) nil)
      (ignore-errors
       (publish-motion-result
        server (make-motion-result :client (motion-goal-client goal) :id (motion-goal-id goal)
                                   :status status :reason reason
                                   :pose (getf extra :pose) :detected-pose (getf extra :detected-pose)
                                   :held (getf extra :held)))))))

(defun %on-goal (server text)
  (let ((goal (handler-case (decode-motion-goal text)
                (bad-motion-message (e) (log-event :warn "rejected goal: ~A" e) nil))))
    (when goal
      (%preempt-current server)
      (bt:with-recursive-lock-held ((%ms-lock server))
        (setf (%current server)
              (cons goal (bt:make-thread (lambda () (%run-goal server goal))
                                         :name "assembly ros motion goal")))))))

(defun %on-cancel (server text)
  (multiple-value-bind (client id) (ignore-errors (decode-motion-cancel text))
    (let ((cur (bt:with-recursive-lock-held ((%ms-lock server)) (%current server))))
      (when (and cur (equal client (motion-goal-client (car cur)))
                 (eql id (motion-goal-id (car cur))))
        (%preempt-current server)))))

(defun start-motion-server (handler &key (config *active-config*)
                                      (namespace (config-value config :motion-namespace)))
  "Serve the motion protocol on NAMESPACE.  HANDLER is called with each
MOTION-GOAL in a fresh thread and returns a plist (:STATUS (default
:SUCCEEDED) :REASON :POSE :DETECTED-POSE :HELD) describing the result; a
signalled condition makes the result ABORTED.  A cancel, or a new goal,
unwinds the running HANDLER by a throw (its UNWIND-PROTECT cleanups must stop
the robot) and the result is PREEMPTED.  Needs a running node."
  (let ((s (make-instance 'motion-server :handler handler :namespace namespace)))
    (setf (%result-pub s) (roslisp:advertise (%topic namespace "result") "std_msgs/String"
                                             :latch t)
          (%ms-subs s)
          (list (%subscribe (%topic namespace "goal") "std_msgs/String"
                                   (lambda (m) (%on-goal s (std_msgs-msg:data m))))
                (%subscribe (%topic namespace "cancel") "std_msgs/String"
                                   (lambda (m) (%on-cancel s (std_msgs-msg:data m))))))
    s))

(defun stop-motion-server (server)
  "Preempt the running goal and unsubscribe SERVER."
  (%preempt-current server)
  (dolist (sub (%ms-subs server)) (%unsubscribe sub))
  (setf (%ms-subs server) '())
  server)
