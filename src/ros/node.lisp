;;;; The roslisp node of this process: start with a master check, a monitor
;;;; that watches the master, and reconnection after a master restart.
;;;;
;;;; roslisp keeps one node per Lisp image in globals, so there is one
;;;; connection per process.  A restarted master knows nothing of us; the
;;;; monitor notices (the master's pid changed, or it came back after being
;;;; unreachable) and registers every publication, subscription and service
;;;; again, after which publishers reconnect to us peer-to-peer.

(in-package #:assembly.ros)

(defvar *master-connected-fluent* (make-fluent :name :ros-master-connected :value nil)
  "A fluent that is T while the master of this process's node answers, NIL
otherwise (also before START-ROS).  Plans and the ROS robot gate on it.")

(defvar *monitor* nil "The master monitor thread, or NIL.")
(defvar *monitor-stop* nil)
(defvar *reconnects* 0)
(defvar *known-master-pid* nil "The master pid the node last registered with.")
(defvar *node-lock* (bt:make-recursive-lock "assembly ros node"))
(defvar *active-config* nil "The ROS-CONFIG START-ROS was given.")

(defun reconnect-count ()
  "How many times the node re-registered with a restarted master."
  *reconnects*)

(defun ros-running-p ()
  "True while this process's roslisp node runs."
  (eq roslisp::*node-status* :running))

(defun ensure-ros-home ()
  "Create $ROS_HOME (default ~/.ros) when missing: roslisp spins forever at
load and start when it does not exist.  Returns the directory."
  (let ((home (or (sb-ext:posix-getenv "ROS_HOME")
                  (namestring (merge-pathnames ".ros/" (user-homedir-pathname))))))
    (ensure-directories-exist (if (char= #\/ (char home (1- (length home))))
                                  home (concatenate 'string home "/")))))

(defun %master-pid (uri)
  (handler-case (roslisp::ros-rpc-call uri "getPid")
    (error () nil)
    (roslisp::ros-rpc-error () nil)))

(defun %add-publishers (topic sub publishers)
  "Connect SUB (a roslisp subscription of TOPIC) to those of PUBLISHERS (URIs
from the master) it is not connected to.  Unlike roslisp's own update this
never drops a connection: after a master restart the master's list is
incomplete until every publisher has registered again, while the
peer-to-peer connections are still alive."
  (when (listp publishers)
    (dolist (pub publishers)
      (unless (member pub (roslisp::publisher-connections sub) :test #'equal :key #'roslisp::uri)
        (handler-case
            (multiple-value-bind (conn str) (roslisp::subscribe-publisher pub topic)
              (push (roslisp::make-publisher-connection :publisher-socket conn
                                                        :publisher-stream str :uri pub)
                    (roslisp::publisher-connections sub)))
          (error () nil))))))

(defun %reregister ()
  "Register every publication, subscription and service of the node again
with the (new) master.  Signals whatever the RPC signals."
  (let ((uri roslisp::*master-uri*)
        (api roslisp::*xml-rpc-caller-api*))
    (sb-thread:with-recursive-lock (roslisp::*ros-lock*)
      (maphash (lambda (topic pub)
                 (roslisp::ros-rpc-call uri "registerPublisher" topic
                                        (roslisp::pub-topic-type pub) api))
               roslisp::*publications*)
      (maphash (lambda (topic sub)
                 (%add-publishers topic sub (roslisp::ros-rpc-call uri "registerSubscriber" topic
                                                                   (roslisp::sub-topic-type sub) api)))
               roslisp::*subscriptions*)
      (maphash (lambda (name s)
                 (declare (ignore s))
                 (roslisp::ros-rpc-call uri "registerService" name
                                        roslisp::*service-uri* api))
               roslisp::*services*))))

(defun label-roslisp-threads ()
  "Name roslisp's unnamed connection threads \"roslisp connection\" so
thread listings (and the tests' leak checks) can tell them from ours.  They
belong to roslisp and end with their connection or the node."
  (dolist (th (ignore-errors (copy-list roslisp::*deserialization-threads*)))
    (when (and (bt:thread-alive-p th) (null (bt:thread-name th)))
      (ignore-errors (setf (sb-thread:thread-name th) "roslisp connection")))))

(defun %publish (publication message)
  "ROSLISP:PUBLISH with interrupts deferred: an interrupt (a task's
evaporation, a goal's preemption) in the middle of writing would leave half
a message on the connection and garble every later one."
  (sb-sys:without-interrupts (roslisp:publish publication message)))

(define-condition subscription-failed (ros-error)
  ((topic :initarg :topic :reader subscription-failed-topic))
  (:report (lambda (c s)
             (format s "Could not subscribe to ~A (roslisp gave up; see its log)."
                     (subscription-failed-topic c))))
  (:documentation "roslisp did not set up a subscription (it only warns)."))

(defun %subscribe (topic type callback)
  "ROSLISP:SUBSCRIBE that signals SUBSCRIPTION-FAILED instead of returning
garbage when roslisp gives up."
  (let ((s (handler-bind ((warning #'muffle-warning))
             (roslisp:subscribe topic type callback))))
    (unless (typep s 'roslisp::subscriber)
      (error 'subscription-failed :topic topic))
    s))

(defun %connection-parts (conn)
  "The socket and the stream of the roslisp PUBLISHER-CONNECTION CONN (roslisp
stores them in each other's slots; accept either order)."
  (let ((a (roslisp::publisher-socket conn)) (b (roslisp::publisher-stream conn)))
    (if (typep a 'sb-bsd-sockets:socket) (values a b) (values b a))))

(defun %connection-open-p (conn)
  "True while the publisher connection CONN's socket is open (roslisp's
reader thread closes it when the publisher goes away)."
  (multiple-value-bind (socket stream) (%connection-parts conn)
    (and (typep socket 'sb-bsd-sockets:socket)
         (sb-bsd-sockets:socket-open-p socket)
         (or (not (streamp stream)) (open-stream-p stream)))))

(defun %close-connection (conn)
  (multiple-value-bind (socket stream) (%connection-parts conn)
    (when (streamp stream) (ignore-errors (close stream :abort t)))
    (when (typep socket 'sb-bsd-sockets:socket)
      (ignore-errors (sb-bsd-sockets:socket-close socket)))))

(defun %unsubscribe (subscriber)
  "ROSLISP:UNSUBSCRIBE SUBSCRIBER, and when that was the topic's last
callback, also end the topic's callback thread (roslisp leaves it waiting
on its queue forever).  Blocks until that thread is gone."
  (when (typep subscriber 'roslisp::subscriber)
    (let* ((topic (roslisp::subscriber-topic subscriber))
           (sub (gethash topic roslisp::*subscriptions*)))
      (ignore-errors (roslisp:unsubscribe subscriber))
      (when (and sub (null (gethash topic roslisp::*subscriptions*)))
        ;; The connections to publishers stay open (closing a socket under
        ;; roslisp's reader thread can hang it); each reader thread ends with
        ;; its publisher.  Their messages go to the orphaned queue.
        (let ((th (roslisp::topic-thread sub)))
          (when (and th (bt:thread-alive-p th))
            (ignore-errors (sb-thread:terminate-thread th))
            (ignore-errors (bt:join-thread th)))))))
  nil)

(defun reconnect-now ()
  "Register the node with its master again, now, in this thread (what the
monitor does after a master restart).  Returns true when the master
answered; sets *MASTER-CONNECTED-FLUENT* accordingly."
  (let ((ok (and (ros-running-p)
                 (%master-pid roslisp::*master-uri*)
                 (handler-case (progn (%reregister) t)
                   (error () nil)
                   (roslisp::ros-rpc-error () nil)))))
    (setf (value *master-connected-fluent*) (and ok t))
    (when ok (setf *known-master-pid* (%master-pid roslisp::*master-uri*)))
    ok))

(defun %monitor-loop (period)
  (setf *known-master-pid* (%master-pid roslisp::*master-uri*))
  (let ((lost nil))
    (loop until *monitor-stop*
          do (label-roslisp-threads)
             (let ((pid (%master-pid roslisp::*master-uri*)))
               (cond ((null pid)
                      (unless lost
                        (setf lost t)
                        (emit-event :ros-master-lost :uri (princ-to-string roslisp::*master-uri*)))
                      (setf (value *master-connected-fluent*) nil))
                     ((or lost (not (eql pid *known-master-pid*)))
                      (when (handler-case (progn (%reregister) t)
                              (error () nil)
                              (roslisp::ros-rpc-error () nil))
                        (incf *reconnects*)
                        (setf lost nil *known-master-pid* pid)
                        (emit-event :ros-master-reconnected :pid pid)
                        (setf (value *master-connected-fluent*) t)))
                     (t (unless (value *master-connected-fluent*)
                          (setf (value *master-connected-fluent*) t)))))
             ;; A periodic poll of another process: nothing to synchronise on.
             (sleep period))))

(defun start-ros (&key (config (make-ros-config)) cmd-line-args (from-parameters t))
  "Start this process's roslisp node as CONFIG says (:MASTER-URI, :NODE-NAME,
:VERBOSE, :MONITOR-PERIOD) and a thread that watches the master and
reconnects after a restart.  Returns CONFIG, merged with the node's private
parameters when FROM-PARAMETERS.  Signals MASTER-UNREACHABLE (naming the URI)
when no master answers.  Blocks about a second.  Call from one thread; stop
with STOP-ROS."
  (bt:with-recursive-lock-held (*node-lock*)
    (let ((uri (config-master-uri config)))
      (let ((pid (handler-case (roslisp::ros-rpc-call uri "getPid")
                   (error (e) (error 'master-unreachable :uri uri :reason (princ-to-string e)))
                   (roslisp::ros-rpc-error (e)
                     (error 'master-unreachable :uri uri :reason (princ-to-string e))))))
        (declare (ignore pid)))
      (when (ros-running-p)
        (error 'ros-error-already-running :uri uri))
      (ensure-ros-home)
      (setf roslisp::*debug-stream* (if (config-value config :verbose) t (make-broadcast-stream)))
      (roslisp:start-ros-node (config-value config :node-name) :master-uri uri
                                                               :cmd-line-args cmd-line-args)
      (let ((config (if from-parameters (config-from-parameters config) config)))
        (setf *active-config* config
              *monitor-stop* nil
              (value *master-connected-fluent*) t)
        (let ((period (ensure-double (config-value config :monitor-period))))
          (setf *monitor* (bt:make-thread (lambda () (%monitor-loop period))
                                          :name "assembly ros master monitor")))
        config))))

(define-condition ros-error-already-running (ros-error)
  ((uri :initarg :uri :reader ros-error-already-running-uri))
  (:report (lambda (c s)
             (format s "A ROS node already runs in this process (master ~A); STOP-ROS first."
                     (ros-error-already-running-uri c))))
  (:documentation "START-ROS was called while the node runs."))

(defun stop-ros ()
  "Stop the monitor and this process's node (unregisters from the master
when it answers).  Blocks up to a few seconds (roslisp waits for its event
loop).  Idempotent."
  (bt:with-recursive-lock-held (*node-lock*)
    (setf *monitor-stop* t)
    (when *monitor*
      (bt:join-thread *monitor*)
      (setf *monitor* nil))
    (when (ros-running-p)
      ;; A dead master makes every unregister call fail: roslisp warns, we go on.
      (handler-bind ((warning #'muffle-warning))
        (handler-case (roslisp:shutdown-ros-node)
          (error () nil))))
    (setf (value *master-connected-fluent*) nil)
    nil))
