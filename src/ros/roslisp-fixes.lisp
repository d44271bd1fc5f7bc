;;;; Two fixes to roslisp's behaviour that a long-running plan needs.
;;;;
;;;; 1. roslisp's event loop (which serves XML-RPC from the master and from
;;;;    peers) lets any error of a handler escape; with the debugger disabled
;;;;    (scripts, CI) a peer that hangs up mid-reply — a broken pipe, common
;;;;    when a node or master is killed — ends the whole Lisp process.  We
;;;;    replace the loop by one that logs such errors and goes on.
;;;; 2. Its requestTopic handler takes the node-wide lock, which SUBSCRIBE
;;;;    and publisherUpdate hold while they call requestTopic on other
;;;;    nodes: two roslisp nodes that subscribe to each other's topics at the
;;;;    same moment wait on each other until roslisp's 1 s timeout, three
;;;;    times, and then give the subscription up.  requestTopic only reads
;;;;    whether we publish a topic, so our version answers without the lock.
;;;; 3. Unsubscribing leaves the topic's callback thread waiting forever:
;;;;    see %UNSUBSCRIBE in node.lisp.
;;;; 4. roslisp leaves Nagle's algorithm on for the sockets it publishes
;;;;    on: a small message written while the previous one is not yet
;;;;    acknowledged waits in the kernel for that acknowledgement.  A 1 kHz
;;;;    sensor topic wants every message on the wire at once, so the
;;;;    publisher side of every topic connection gets TCP_NODELAY (as
;;;;    roscpp's tcpNoDelay transport hint does on the subscriber side).
;;;; 5. roslisp hands each received message from the connection's reader
;;;;    thread through a queue to a second, per-topic callback thread: two
;;;;    thread wake-ups per message, and on a loaded machine each can wait
;;;;    a scheduler slice.  For the topics in *DIRECT-DISPATCH-TOPICS* (the
;;;;    wrench topic: its callback is a few microseconds and never blocks)
;;;;    the reader thread runs the callbacks itself, and when it ends (the
;;;;    publisher went away) it calls the topic's *CONNECTION-CLOSED-HOOKS*
;;;;    at once, so a guarded motion need not poll for a dead driver.

(in-package #:assembly.ros)

(defvar *event-loop-errors* 0
  "How many errors roslisp's XML-RPC handlers signalled (and we survived).")

(defun %event-loop ()
  (loop
    (unless (eq roslisp::*node-status* :running) (return))
    (handler-case (sb-sys:serve-all-events 1)
      (error (e)
        (incf *event-loop-errors*)
        (ignore-errors (log-event :debug "roslisp event loop: ~A" e))))))

(setf (fdefinition 'roslisp::event-loop) #'%event-loop)

(defun %request-topic (caller-id topic protocols)
  (declare (ignore caller-id))
  (cond ((not (find "TCPROS" protocols :key #'first :test #'string=))
         (list 0 (format nil "Protocol list ~A does not contain TCPROS" protocols) nil))
        ((nth-value 1 (gethash topic roslisp::*publications*))
         (list 1 (format nil "ready on ~A:~A" roslisp::*tcp-server-hostname*
                         roslisp::*tcp-server-port*)
               (list "TCPROS" roslisp::*tcp-server-hostname* roslisp::*tcp-server-port*)))
        (t (list -1 (format nil "Not a publisher of ~A" topic) nil))))

(setf (fdefinition 'roslisp::|requestTopic|) #'%request-topic)

(defvar *nodelay-failures* 0
  "How many topic connections refused TCP_NODELAY (they work with Nagle).")

(defun %set-nodelay (socket)
  "Turn Nagle's algorithm off on SOCKET (an SB-BSD-SOCKETS socket); count a
refusal instead of failing the connection."
  (when (typep socket 'sb-bsd-sockets:socket)
    (handler-case (setf (sb-bsd-sockets:sockopt-tcp-nodelay socket) t)
      (error () (incf *nodelay-failures*)))))

(defvar *original-handle-topic-connection*
  (fdefinition 'roslisp::handle-topic-connection)
  "roslisp's own HANDLE-TOPIC-CONNECTION, wrapped by %HANDLE-TOPIC-CONNECTION.")

(defun %handle-topic-connection (header connection stream)
  (%set-nodelay connection)
  (funcall *original-handle-topic-connection* header connection stream))

(setf (fdefinition 'roslisp::handle-topic-connection) #'%handle-topic-connection)

(defvar *direct-dispatch-topics* (make-hash-table :test 'equal :synchronized t)
  "Fully qualified topic names whose callbacks run in the connection's
reader thread (see %SPAWN-CONNECTION-THREAD).")

(defvar *connection-closed-hooks* (make-hash-table :test 'equal :synchronized t)
  "Fully qualified topic name → functions of no arguments called (in the
reader thread, after its socket is closed) when a publisher connection of a
direct-dispatch topic ends.  They must be short and must not signal.")

(defun %run-closed-hooks (topic)
  (dolist (fn (gethash topic *connection-closed-hooks*))
    (ignore-errors (funcall fn))))

(defvar *dispatch-errors* 0
  "How many errors callbacks of direct-dispatch topics signalled.")

(defun %dispatch (sub lock msg)
  "Call every callback of the roslisp subscription SUB on MSG under LOCK
(one callback at a time, as roslisp's callback thread would)."
  (bt:with-lock-held (lock)
    (dolist (cb (roslisp::callbacks sub))
      (handler-case (funcall cb msg)
        (error (e)
          (incf *dispatch-errors*)
          (ignore-errors (log-event :warn "callback on ~A: ~A" msg e)))))))

(defvar *dispatch-locks* (make-hash-table :test 'eq :weakness :key :synchronized t))

(defun %dispatch-lock (sub)
  (or (gethash sub *dispatch-locks*)
      (setf (gethash sub *dispatch-locks*) (bt:make-lock "assembly direct dispatch"))))

(defvar *original-spawn-connection-thread*
  (fdefinition 'roslisp::spawn-connection-thread)
  "roslisp's own SPAWN-CONNECTION-THREAD, used for every other topic.")

(defun %spawn-connection-thread (hostname port topic stream connection buffer)
  "roslisp's reader thread for a publisher connection, except that on a
direct-dispatch topic each message goes straight to the callbacks.  Like
roslisp's, the thread ends (closing the socket) at the first read error or
when the node stops, and is recorded in roslisp's thread list (the caller
holds roslisp's lock)."
  (let ((sub (gethash topic roslisp::*subscriptions*)))
    (if (not (and sub (gethash topic *direct-dispatch-topics*)))
        (funcall *original-spawn-connection-thread* hostname port topic stream connection buffer)
        (let* ((lock (%dispatch-lock sub))
               (class (roslisp::get-topic-class-name topic))
               (thread
                 (bt:make-thread
                  (lambda ()
                    (unwind-protect
                         (handler-case
                             (loop while (eq roslisp::*node-status* :running)
                                   do (dotimes (i 4) (read-byte stream)) ; the length
                                      (%dispatch sub lock (roslisp-msg-protocol:deserialize class stream)))
                           (error () nil))
                      (ignore-errors (sb-bsd-sockets:socket-close connection))
                      (%run-closed-hooks topic)))
                  :name (format nil "roslisp connection (direct) ~A from ~A:~A" topic hostname port))))
          (push thread roslisp::*deserialization-threads*)))))

(setf (fdefinition 'roslisp::spawn-connection-thread) #'%spawn-connection-thread)
