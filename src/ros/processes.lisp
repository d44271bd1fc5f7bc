;;;; Child processes stopped by their pid, and a private ROS master on a
;;;; free port with its own ROS_HOME / ROS_LOG_DIR (tests, benchmarks).
;;;;
;;;; Every child is remembered until it is stopped; an exit hook stops the
;;;; ones still alive when this Lisp exits, so a failing test run does not
;;;; leave masters or sim nodes behind.

(in-package #:assembly.ros)

(defvar *ros-scratch-directory* nil
  "Directory under which START-MASTER puts per-master ROS_HOME and log
directories.  NIL: a fresh directory under the system's temp directory.")

(defstruct (child-process (:constructor %make-child-process))
  "A process this Lisp started: PROCESS (an SB-EXT process), the COMMAND
list, a NAME for messages, and the LOG file its output goes to."
  process command name log)

(defvar *children* '() "Child processes not yet stopped.")
(defvar *children-lock* (bt:make-lock "ros children"))

(defun child-process-pid (child)
  "The pid of CHILD, a CHILD-PROCESS."
  (sb-ext:process-pid (child-process-process child)))

(defun child-process-alive-p (child)
  "True while CHILD's process runs (or is stopped, not yet reaped)."
  (member (sb-ext:process-status (child-process-process child)) '(:running :stopped)))

(defun free-port ()
  "A TCP port that was free on 127.0.0.1 a moment ago (the kernel's pick)."
  (let ((s (make-instance 'sb-bsd-sockets:inet-socket :type :stream :protocol :tcp)))
    (unwind-protect
         (progn (setf (sb-bsd-sockets:sockopt-reuse-address s) t)
                (sb-bsd-sockets:socket-bind s #(127 0 0 1) 0)
                (nth-value 1 (sb-bsd-sockets:socket-name s)))
      (sb-bsd-sockets:socket-close s))))

(defun %environment (extra)
  "The current environment with the NAME=VALUE strings of EXTRA overriding."
  (let ((names (mapcar (lambda (e) (subseq e 0 (1+ (position #\= e)))) extra)))
    (append extra
            (remove-if (lambda (e) (some (lambda (n) (and (>= (length e) (length n))
                                                          (string= n e :end2 (length n))))
                                         names))
                       (sb-ext:posix-environ)))))

(defun start-child-process (program args &key name environment log directory)
  "Start PROGRAM with the string list ARGS without waiting.  ENVIRONMENT is
a list of \"NAME=VALUE\" strings added to (overriding) ours; output and
errors go to the file LOG (or are discarded).  Returns a CHILD-PROCESS that
must be stopped with STOP-CHILD-PROCESS.  Signals CHILD-PROCESS-FAILED when
PROGRAM cannot be run."
  (let ((process (handler-case
                     (sb-ext:run-program program args
                                         :wait nil :search t :input nil
                                         :output (or log nil) :error (if log :output nil)
                                         :if-output-exists :append
                                         :directory directory
                                         :environment (%environment environment))
                   (error (e)
                     (error 'child-process-failed :command (cons program args)
                                                  :reason (princ-to-string e))))))
    (let ((child (%make-child-process :process process :command (cons program args)
                                      :name (or name program) :log log)))
      (bt:with-lock-held (*children-lock*) (push child *children*))
      child)))

(defun kill-child-process (child &optional (signal 9))
  "Send SIGNAL (default SIGKILL) to CHILD's pid and reap it.  Blocks until it
is gone.  For tests that simulate a crash; use STOP-CHILD-PROCESS otherwise."
  (when (child-process-alive-p child)
    (ignore-errors (sb-ext:process-kill (child-process-process child) signal)))
  (when (= signal 9)
    (sb-ext:process-wait (child-process-process child))
    (bt:with-lock-held (*children-lock*)
      (setf *children* (remove child *children*))))
  child)

(defun stop-child-process (child &key (grace 3))
  "Stop CHILD by its pid: SIGTERM, then SIGKILL after GRACE seconds.  Blocks
until the process is reaped; returns its exit code (or NIL when killed).
Idempotent."
  (let ((p (child-process-process child)))
    (when (child-process-alive-p child)
      (ignore-errors (sb-ext:process-kill p 15))
      (let ((deadline (+ (monotonic-seconds) grace)))
        ;; Polling a process status: there is no thread to synchronise with.
        (loop while (and (child-process-alive-p child) (< (monotonic-seconds) deadline))
              do (sleep 0.02)))
      (when (child-process-alive-p child)
        (ignore-errors (sb-ext:process-kill p 9))))
    (sb-ext:process-wait p)
    (bt:with-lock-held (*children-lock*)
      (setf *children* (remove child *children*)))
    (sb-ext:process-exit-code p)))

(defun live-children ()
  "The child processes started and not yet stopped, newest first (a fresh list)."
  (bt:with-lock-held (*children-lock*) (copy-list *children*)))

(defun %stop-all-children ()
  (dolist (c (bt:with-lock-held (*children-lock*) (copy-list *children*)))
    (ignore-errors (stop-child-process c :grace 1))))

;; hooks run first-in-list first: stop the children, then delete their folder
(pushnew 'remove-ros-scratch-directory sb-ext:*exit-hooks*)
(pushnew '%stop-all-children sb-ext:*exit-hooks*)

;;; A private master.

(defun master-uri-for-port (port)
  "The master URI string for PORT on this host."
  (format nil "http://127.0.0.1:~D" port))

(defun master-alive-p (uri)
  "True when a ROS master answers getPid at URI (a string).  Does not need a
running node; returns within the socket's connect time."
  (handler-case (progn (roslisp::ros-rpc-call uri "getPid") t)
    (error () nil)
    (roslisp::ros-rpc-error () nil)))

(defun wait-for-master (uri &key (timeout 15))
  "Poll URI until a master answers or TIMEOUT seconds pass.  True when it did."
  (let ((deadline (+ (monotonic-seconds) timeout)))
    (loop (when (master-alive-p uri) (return t))
          (when (> (monotonic-seconds) deadline) (return nil))
          (sleep 0.05))))

(defun %scratch (name)
  (let ((base (or *ros-scratch-directory*
                  (setf *ros-scratch-directory*
                        (pathname (format nil "~Aassembly-ros-~D-~D/"
                                          (or (sb-ext:posix-getenv "TMPDIR") "/tmp/")
                                          (sb-posix:getpid) (random 1000000
                                                                    (make-random-state t))))))))
    (ensure-directories-exist (merge-pathnames (format nil "~A/" name) base))))

(defun remove-ros-scratch-directory ()
  "Delete *ROS-SCRATCH-DIRECTORY* (the masters' ROS_HOME and log folders,
and whatever else was put there) when START-MASTER created it — a folder
named assembly-ros-… — and forget it, so the next master gets a fresh one.
Stop the processes writing there first.  Returns the deleted pathname or NIL."
  (let ((dir *ros-scratch-directory*))
    (when (and dir
               (let ((leaf (car (last (pathname-directory dir)))))
                 (and (stringp leaf) (uiop:string-prefix-p "assembly-ros-" leaf))))
      (setf *ros-scratch-directory* nil)
      (ignore-errors (uiop:delete-directory-tree dir :validate t :if-does-not-exist :ignore))
      dir)))

(defun start-master (&key (port (free-port)) (timeout 15))
  "Start a ROS master (rosmaster --core) on PORT with its own ROS_HOME and
ROS_LOG_DIR under *ROS-SCRATCH-DIRECTORY*; wait until it answers and seed
the /run_id parameter roslisp expects.  Returns a CHILD-PROCESS and the
master URI.  Signals CHILD-PROCESS-FAILED when it does not come up within
TIMEOUT seconds (the process is stopped then)."
  (let* ((dir (%scratch (format nil "master-~D" port)))
         (home (namestring dir))
         (child (start-child-process
                 "rosmaster" (list "--core" "-p" (princ-to-string port) "-w" "3")
                 :name (format nil "rosmaster:~D" port)
                 :log (merge-pathnames "master.log" dir)
                 :environment (list (format nil "ROS_HOME=~A" home)
                                    (format nil "ROS_LOG_DIR=~Alog" home))))
         (uri (master-uri-for-port port)))
    (unless (wait-for-master uri :timeout timeout)
      (stop-child-process child)
      (error 'child-process-failed :command (child-process-command child)
                                   :reason (format nil "no master at ~A after ~D s" uri timeout)))
    ;; roslisp's start-up lists parameters and chokes on an empty list.
    (roslisp::ros-rpc-call uri "setParam" "/run_id" (format nil "assembly-~D" port))
    (values child uri)))

(defun stop-master (child)
  "Stop the master CHILD (from START-MASTER) by its pid.  Blocks until reaped."
  (stop-child-process child))

(defmacro with-master ((uri-var &key (port '(free-port)) (child-var (gensym "MASTER")))
                       &body body)
  "Run BODY with a private master on PORT; URI-VAR is bound to its URI and
CHILD-VAR to its CHILD-PROCESS.  The master is stopped by pid on exit, also
on a non-local exit."
  `(multiple-value-bind (,child-var ,uri-var) (start-master :port ,port)
     (declare (ignorable ,child-var))
     (unwind-protect (progn ,@body)
       (stop-master ,child-var))))
