;;;; The wrench topic into *WRENCH-STATE-FLUENT* (thesis §3.1.1: a ROS
;;;; subscriber updates the fluent with each message).  Each geometry_msgs/
;;;; WrenchStamped is checked (finite, not older than a limit), kept as the
;;;; raw reading (for software zeroing), compensated by the software offset
;;;; and written to the fluent.  Drops are counted, never silent.

(in-package #:assembly.ros)

(defconstant +gap-window+ 1024
  "How many recent inter-arrival gaps a wrench subscriber keeps for its
jitter estimate (WRENCH-MAX-RECENT-GAP).")

(defclass wrench-subscriber ()
  ((topic :initarg :topic :reader wrench-subscriber-topic)
   (fluent :initarg :fluent :reader wrench-subscriber-fluent)
   (max-age :initarg :max-age :reader wrench-subscriber-max-age)
   (zero :initform (make-software-zero) :reader wrench-software-zero)
   (subscriber :initform nil :accessor %wrench-sub)
   (received :initform 0 :accessor wrench-received)
   (stale :initform 0 :accessor wrench-dropped-stale)
   (non-finite :initform 0 :accessor wrench-dropped-non-finite)
   (raw :initform nil :accessor wrench-raw)
   (last-arrival :initform nil :accessor wrench-last-arrival)
   (latencies :initform nil :accessor %latencies)
   (latency-count :initform 0 :accessor %latency-count)
   (seqs :initform nil :accessor %seqs)
   (written :initform nil :accessor %written)
   (gaps :initform (make-array +gap-window+ :element-type 'double-float
                                            :initial-element 0d0)
         :reader %gaps)
   (gap-count :initform 0 :accessor %gap-count)
   (closed :initform 0 :accessor wrench-connections-closed)
   (closed-at :initform nil :accessor wrench-last-closed)
   (listeners :initform '() :accessor %listeners)
   (lock :initform (bt:make-lock "wrench subscriber") :reader %ws-lock)
   (hooks :initform '() :accessor %hooks))
  (:documentation "A subscription of a WrenchStamped topic writing to a
fluent.  Readers: WRENCH-RECEIVED (accepted readings), WRENCH-DROPPED-STALE,
WRENCH-DROPPED-NON-FINITE, WRENCH-RAW (last raw reading),
WRENCH-LAST-ARRIVAL (MONOTONIC-SECONDS of the last accepted reading),
WRENCH-MAX-RECENT-GAP (the longest of the last inter-arrival gaps),
WRENCH-CONNECTIONS-CLOSED (publisher connections that ended),
WRENCH-LAST-CLOSED (MONOTONIC-SECONDS when the last one ended, or NIL)."))

(defun wrench-max-recent-gap (sub)
  "The longest gap (s) between consecutive accepted readings of SUB over
its last +GAP-WINDOW+ readings, or NIL before two readings arrived.  The
ROS robot sizes its silence slack from it (%SILENCE-LIMIT)."
  (let ((n (min (%gap-count sub) +gap-window+)))
    (and (plusp n) (reduce #'max (%gaps sub) :end n))))

(defun %note-arrival (sub now)
  (let ((last (wrench-last-arrival sub)))
    (when last
      (setf (aref (%gaps sub) (mod (%gap-count sub) +gap-window+)) (- now last))
      (incf (%gap-count sub))))
  (setf (wrench-last-arrival sub) now))

(defun %add-wrench-listener (sub fn)
  "Call FN (no arguments, short, from roslisp's reader thread) whenever a
publisher connection of SUB ends.  Returns FN for %REMOVE-WRENCH-LISTENER."
  (bt:with-lock-held ((%ws-lock sub)) (push fn (%listeners sub)))
  fn)

(defun %remove-wrench-listener (sub fn)
  (bt:with-lock-held ((%ws-lock sub))
    (setf (%listeners sub) (remove fn (%listeners sub)))))

(defun %on-wrench-connection-closed (sub)
  (setf (wrench-last-closed sub) (monotonic-seconds))
  (incf (wrench-connections-closed sub))
  (dolist (fn (bt:with-lock-held ((%ws-lock sub)) (%listeners sub)))
    (ignore-errors (funcall fn))))

(defun %on-wrench (sub msg)
  (let ((now (roslisp:ros-time))
        (w (handler-case (msg->wrench msg)
             (non-finite-value () (incf (wrench-dropped-non-finite sub)) nil))))
    (when w
      (let* ((stamp (wrench-stamp w))
             (w (if (zerop stamp)       ; an unstamped driver: stamp on arrival
                    (make-wrench :force (wrench-force w) :torque (wrench-torque w) :stamp now)
                    w)))
        (if (> (- now (wrench-stamp w)) (wrench-subscriber-max-age sub))
            (incf (wrench-dropped-stale sub))
            (progn
              (setf (wrench-raw sub) w)
              (setf (value (wrench-subscriber-fluent sub))
                    (wrench-sensor-state (wrench-software-zero sub) w))
              (%note-arrival sub (monotonic-seconds))
              (let ((n (incf (wrench-received sub))) (lat (%latencies sub)))
                (when (and lat (< (%latency-count sub) (length lat)))
                  (setf (aref (%written sub) (%latency-count sub)) (roslisp:ros-time)
                        (aref lat (%latency-count sub))
                        (* 1d6 (- (aref (%written sub) (%latency-count sub)) (wrench-stamp w)))
                        (aref (%seqs sub) (%latency-count sub))
                        (std_msgs-msg:seq (geometry_msgs-msg:header msg)))
                  (incf (%latency-count sub)))
                n)))))))

(defun start-wrench-subscriber (&key (config *active-config*)
                                  (topic (config-value config :wrench-topic))
                                  (fluent *wrench-state-fluent*)
                                  (max-age (config-value config :max-wrench-age))
                                  record-latencies)
  "Subscribe to TOPIC (geometry_msgs/WrenchStamped) and write each accepted
reading to FLUENT, compensated by the subscriber's software zero.  Readings
with NaN/infinite components or older than MAX-AGE seconds (header stamp vs.
ROS time) are dropped and counted.  When RECORD-LATENCIES is an integer N,
the first N receive latencies (µs, stamp → fluent written) and header seqs
are kept for WRENCH-LATENCIES.  Needs a running node; returns a
WRENCH-SUBSCRIBER (stop with STOP-WRENCH-SUBSCRIBER)."
  (let ((sub (make-instance 'wrench-subscriber :topic topic :fluent fluent
                                               :max-age (check-finite max-age 'max-age))))
    (when record-latencies
      (setf (%latencies sub) (make-array record-latencies :element-type 'double-float
                                                          :initial-element 0d0)
            (%seqs sub) (make-array record-latencies :initial-element 0)
            (%written sub) (make-array record-latencies :element-type 'double-float
                                                        :initial-element 0d0)))
    ;; its callback is short and never blocks: run it in the reader thread,
    ;; and hear at once when a publisher goes away
    (let ((name (roslisp::fully-qualified-name topic)))
      (setf (gethash name *direct-dispatch-topics*) t)
      (push (%closed-hook sub) (gethash name *connection-closed-hooks*)))
    (setf (%wrench-sub sub)
          (%subscribe topic "geometry_msgs/WrenchStamped"
                             (lambda (m) (%on-wrench sub m))))
    sub))

(defun %closed-hook (sub)
  (or (getf (%hooks sub) :closed)
      (setf (getf (%hooks sub) :closed) (lambda () (%on-wrench-connection-closed sub)))))

(defun stop-wrench-subscriber (sub)
  "Unsubscribe SUB.  Its counters stay readable."
  (let ((name (ignore-errors (roslisp::fully-qualified-name (wrench-subscriber-topic sub)))))
    (when name
      (setf (gethash name *connection-closed-hooks*)
            (remove (%closed-hook sub) (gethash name *connection-closed-hooks*)))))
  (when (%wrench-sub sub)
    (%unsubscribe (%wrench-sub sub))
    (setf (%wrench-sub sub) nil))
  sub)

(defun wrench-latencies (sub)
  "The recorded latencies of SUB (µs, a fresh vector) and, as a second
value, the header seqs of those readings, and as a third the ROS times
(s) at which each was written to the fluent."
  (let ((n (%latency-count sub)))
    (values (subseq (or (%latencies sub) #()) 0 n)
            (subseq (or (%seqs sub) #()) 0 n)
            (subseq (or (%written sub) #()) 0 n))))

(defun wrench-publisher-connected-p (sub)
  "True while at least one publisher connection of SUB's topic is open.
When a publisher process dies its TCP connection closes at once and
roslisp's reader thread closes the socket, so this turns false within
milliseconds — long before a silence timeout would."
  (let ((s (gethash (roslisp::fully-qualified-name (wrench-subscriber-topic sub))
                    roslisp::*subscriptions*)))
    (and s (some #'%connection-open-p (roslisp::publisher-connections s)) t)))

(defun wrench-input-pending-p (sub)
  "True when a publisher connection of SUB has bytes the kernel received but
roslisp's reader has not read yet (poll(2), no waiting).  Then the sensor is
not silent: this process is merely behind."
  (let ((s (gethash (roslisp::fully-qualified-name (wrench-subscriber-topic sub))
                    roslisp::*subscriptions*)))
    (and s
         (some (lambda (conn)
                 (let ((socket (%connection-parts conn)))
                   (and (typep socket 'sb-bsd-sockets:socket)
                        (sb-bsd-sockets:socket-open-p socket)
                        (ignore-errors
                         (sb-unix:unix-simple-poll (sb-bsd-sockets:socket-file-descriptor socket)
                                                   :input 0)))))
               (roslisp::publisher-connections s))
         t)))
