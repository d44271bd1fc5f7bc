;;;; Zeroing the wrench sensor through the driver's service (the thesis used
;;;; ft_cleaner/update_offset), with a timeout, and software zeroing as the
;;;; fallback: the thesis' driver crashed or hung on commands when the sensor
;;;; ran hot, and a plan must go on with a tared sensor either way.

(in-package #:assembly.ros)

(defun %call-with-deadline (timeout thunk)
  "Run THUNK in a helper thread; its value, or :TIMEOUT after TIMEOUT seconds
(the helper is then terminated), or :ERROR with the condition."
  (let* ((lock (bt:make-lock)) (cv (bt:make-condition-variable))
         (done nil) (result nil)
         (th (bt:make-thread
              (lambda ()
                (let ((r (handler-case (funcall thunk)
                           (error (e) (list :error e))
                           (roslisp::ros-rpc-error (e) (list :error e)))))
                  (bt:with-lock-held (lock) (setf result r done t)
                    (bt:condition-notify cv))))
              :name "assembly zeroing call"))
         (deadline (+ (monotonic-seconds) timeout)))
    (bt:with-lock-held (lock)
      (loop until (or done (>= (monotonic-seconds) deadline))
            do (bt:condition-wait cv lock :timeout (max 0.001 (- deadline (monotonic-seconds))))))
    (cond (done (bt:join-thread th) result)
          (t (ignore-errors (bt:destroy-thread th))
             (ignore-errors (bt:join-thread th))
             :timeout))))

(defun zero-over-ros (subscriber &key (config *active-config*)
                                   (service (config-value config :zeroing-service))
                                   (service-type (config-value config :zeroing-service-type))
                                   (timeout (config-value config :zeroing-timeout)))
  "Tare the sensor behind SUBSCRIBER (a WRENCH-SUBSCRIBER).  Calls SERVICE
(std_srvs/Trigger or std_srvs/Empty as SERVICE-TYPE says) and waits up to
TIMEOUT seconds in all; on success clears the software offset and returns
:HARDWARE.  When the service is absent, fails, answers success=false or does
not answer in time, logs a warning, makes the last raw reading the software
offset and returns :SOFTWARE (signals NO-WRENCH-YET when there is no reading
at all).  Blocks; call from the plan's thread."
  (let* ((timeout (check-finite timeout 'timeout 'zero-over-ros))
         (start (monotonic-seconds))
         (outcome
           (cond ((not (ros-running-p)) "the node is not running")
                 ((not (roslisp:wait-for-service service timeout))
                  "the service is not advertised")
                 (t (let ((r (%call-with-deadline
                              (max 0.05 (- timeout (- (monotonic-seconds) start)))
                              (lambda () (roslisp:call-service service service-type)))))
                      (cond ((eq r :timeout) (format nil "no answer within ~,2F s" timeout))
                            ((and (consp r) (eq (first r) :error))
                             (format nil "the call failed: ~A" (second r)))
                            ((and (string= service-type "std_srvs/Trigger")
                                  (not (std_srvs-srv:success r)))
                             (format nil "the driver refused: ~A" (std_srvs-srv:message r)))
                            (t :ok)))))))
    (if (eq outcome :ok)
        (progn (reset-software-zero (wrench-software-zero subscriber) nil)
               (emit-event :wrench-zeroed :method :hardware :service service)
               :hardware)
        (let ((raw (wrench-raw subscriber)))
          (unless raw
            (error 'no-wrench-yet :topic (wrench-subscriber-topic subscriber)))
          (log-event :warn "Zeroing service ~A unusable (~A); zeroing in software."
                     service outcome)
          (reset-software-zero (wrench-software-zero subscriber) raw)
          ;; Readers see the tared value at once, not at the next reading.
          (setf (value (wrench-subscriber-fluent subscriber))
                (wrench-sensor-state (wrench-software-zero subscriber) raw))
          (emit-event :wrench-zeroed :method :software :service service :reason outcome)
          :software))))

(define-condition no-wrench-yet (ros-error)
  ((topic :initarg :topic :reader no-wrench-yet-topic))
  (:report (lambda (c s)
             (format s "Cannot zero in software: no wrench has arrived on ~A yet."
                     (no-wrench-yet-topic c))))
  (:documentation "Software zeroing needs at least one raw reading."))
