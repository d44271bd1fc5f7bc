;;;; Small utilities: finite-number checks, a monotonic clock, event logging.

(in-package #:assembly.core)

(declaim (inline finite-real-p))
(defun finite-real-p (x)
  "True when X is a real that is neither NaN nor an infinity.  Never traps."
  (typecase x
    (rational t)
    (float (not (or (sb-ext:float-nan-p x) (sb-ext:float-infinity-p x))))
    (t nil)))

(defun check-finite (value &optional (name 'value) where)
  "Return VALUE as a DOUBLE-FLOAT when it is a finite real; otherwise signal
NON-FINITE-VALUE (or INVALID-ARGUMENT for non-reals) naming NAME and WHERE."
  (cond ((not (realp value))
         (error 'invalid-argument :name name :value value :expected "a finite real"))
        ((not (finite-real-p value))
         (error 'non-finite-value :name name :value value :where where))
        ((and (rationalp value) (> (abs value) most-positive-double-float))
         (error 'non-finite-value :name name :value value :where where))
        (t (coerce value 'double-float))))

(declaim (inline ensure-double))
(defun ensure-double (x)
  "Coerce the real X to DOUBLE-FLOAT."
  (coerce x 'double-float))

(defun monotonic-microseconds ()
  "Microseconds on a monotonic clock (CLOCK_MONOTONIC), as an integer."
  (multiple-value-bind (sec nsec) (sb-unix::clock-gettime 1) ; CLOCK_MONOTONIC on Linux
    (+ (* sec 1000000) (floor nsec 1000))))

(defun monotonic-seconds ()
  "Seconds on a monotonic clock, as a DOUBLE-FLOAT."
  (multiple-value-bind (sec nsec) (sb-unix::clock-gettime 1) ; CLOCK_MONOTONIC on Linux
    (+ sec (* nsec 1d-9))))

;;; Event logging.  Plans emit structured events (task start/end, failures,
;;; contacts, belief updates); sinks receive them.  WITH-LOG-FILE installs a
;;; JSON-lines sink.  Emitting with no sink costs one special-variable read.

(defvar *event-sinks* '()
  "List of functions of one argument, a plist event (:event KEYWORD …), called
by EMIT-EVENT in the emitting thread.")

(defvar *log-stream* nil "When non-NIL, LOG-EVENT writes readable lines here.")
(defvar *log-level* :info "One of :debug :info :warn.")

(defvar *sink-lock* (bt:make-lock "event sinks"))

(defun emit-event (event &rest plist)
  "Hand the event EVENT (a keyword) with the properties PLIST to every sink in
*EVENT-SINKS*.  Safe from any thread; sinks are called under a lock so lines
never interleave."
  (when *event-sinks*
    (let ((e (list* :event event :time (monotonic-seconds) plist)))
      (bt:with-lock-held (*sink-lock*)
        (dolist (sink *event-sinks*) (funcall sink e)))))
  (values))

(defun log-event (level control &rest args)
  "Write a human-readable log line at LEVEL (:debug :info :warn) to
*LOG-STREAM* when it is set and LEVEL is at least *LOG-LEVEL*; also emit a
:log event."
  (let ((order '(:debug 0 :info 1 :warn 2)))
    (when (and *log-stream* (>= (getf order level 1) (getf order *log-level* 1)))
      (format *log-stream* "~&[~(~A~)] ~?~%" level control args)))
  (when *event-sinks*
    (emit-event :log :level level :message (apply #'format nil control args)))
  (values))

(defun %json-value (v s)
  (typecase v
    (null (write-string "null" s))
    ((eql t) (write-string "true" s))
    (keyword (%json-string (string-downcase (symbol-name v)) s))
    (symbol (%json-string (string-downcase (symbol-name v)) s))
    (integer (format s "~D" v))
    (real (if (finite-real-p v) (format s "~,6F" v) (write-string "null" s)))
    (string (%json-string v s))
    (cons (if (keywordp (car v))
              (%json-object v s)
              (progn (write-char #\[ s)
                     (loop for (x . rest) on v
                           do (%json-value x s) (when rest (write-char #\, s)))
                     (write-char #\] s))))
    (vector (%json-value (coerce v 'list) s))
    (t (%json-string (princ-to-string v) s))))

(defun %json-string (str s)
  (write-char #\" s)
  (loop for ch across str
        do (case ch
             (#\" (write-string "\\\"" s))
             (#\\ (write-string "\\\\" s))
             (#\Newline (write-string "\\n" s))
             (t (if (< (char-code ch) 32)
                    (format s "\\u~4,'0X" (char-code ch))
                    (write-char ch s)))))
  (write-char #\" s))

(defun %json-object (plist s)
  (write-char #\{ s)
  (loop for (k v . rest) on plist by #'cddr
        do (%json-string (string-downcase (symbol-name k)) s)
           (write-char #\: s) (%json-value v s)
           (when rest (write-char #\, s)))
  (write-char #\} s))

(defun call-with-log-file (path thunk)
  (with-open-file (out path :direction :output :if-exists :supersede
                            :if-does-not-exist :create)
    (let ((*event-sinks* (cons (lambda (e) (%json-object e out) (terpri out)
                                 (force-output out))
                               *event-sinks*)))
      (funcall thunk))))

(defmacro with-log-file ((path) &body body)
  "Run BODY with a sink that writes every emitted event to PATH as JSON lines
(one object per line, keys lower-case).  When PATH is NIL just run BODY.
Events emitted from other threads reach the file only if those threads see
the binding (tasks of the plan language inherit it)."
  (let ((p (gensym)))
    `(let ((,p ,path))
       (if ,p (call-with-log-file ,p (lambda () ,@body)) (progn ,@body)))))

;;; Command lines for scripts and benchmarks.

(define-condition bad-command-line (assembly-error)
  ((argument :initarg :argument :reader bad-command-line-argument)
   (reason :initarg :reason :reader bad-command-line-reason))
  (:report (lambda (c s)
             (format s "Bad command line at ~S: ~A"
                     (bad-command-line-argument c) (bad-command-line-reason c))))
  (:documentation "A script was given an unknown option or a bad value."))

(defun parse-command-line (args spec)
  "Parse the list of strings ARGS against SPEC, a list of (NAME KIND DEFAULT)
where NAME is a keyword (option --name), KIND is :flag, :integer, :real,
:string or a list of allowed strings (returned as keywords).  Returns a plist
NAME → value with defaults filled in and, as a second value, the positional
arguments.  Signals BAD-COMMAND-LINE on unknown options or bad values."
  (let ((result (loop for (name nil default) in spec append (list name default)))
        (positional '()))
    (loop while args
          do (let* ((arg (pop args)))
               (if (and (> (length arg) 2) (string= "--" arg :end2 2))
                   (let* ((key (intern (string-upcase (subseq arg 2)) :keyword))
                          (entry (assoc key spec)))
                     (unless entry
                       (error 'bad-command-line :argument arg :reason
                              (format nil "unknown option; known: ~{--~(~A~)~^ ~}"
                                      (mapcar #'first spec))))
                     (let ((kind (second entry)))
                       (if (eq kind :flag)
                           (setf (getf result key) t)
                           (let ((v (or (pop args)
                                        (error 'bad-command-line :argument arg
                                                               :reason "needs a value"))))
                             (setf (getf result key)
                                   (parse-option-value arg v kind))))))
                   (push arg positional))))
    (values result (nreverse positional))))

(defun parse-option-value (arg v kind)
  (flet ((bad (why) (error 'bad-command-line :argument (format nil "~A ~A" arg v)
                                             :reason why)))
    (etypecase kind
      ((eql :string) v)
      ((eql :integer) (handler-case (parse-integer v)
                        (error () (bad "not an integer"))))
      ((eql :real) (let ((x (let ((*read-eval* nil))
                              (ignore-errors (read-from-string v)))))
                     (if (realp x) (ensure-double x) (bad "not a number"))))
      (list (if (member v kind :test #'string-equal)
                (intern (string-upcase v) :keyword)
                (bad (format nil "expected one of ~{~A~^, ~}" kind)))))))

(defun write-json-file (path plist)
  "Write the plist PLIST (keys keywords, values numbers, strings, lists or
nested plists) to PATH as one JSON object."
  (with-open-file (out path :direction :output :if-exists :supersede
                            :if-does-not-exist :create)
    (%json-object plist out)
    (terpri out))
  path)

(defun percentile (values p)
  "The P-th percentile (0–100) of the real sequence VALUES, nearest rank."
  (let* ((v (sort (map 'vector #'identity values) #'<))
         (n (length v)))
    (if (zerop n) 0
        (aref v (min (1- n) (max 0 (1- (ceiling (* n (/ p 100))))))))))

(defun script-args ()
  "The command-line arguments a script was given.  SBCL drops everything up to
--end-toplevel-options from *POSIX-ARGV* (scripts/bench passes that), leaving
the program name first; this returns the rest."
  (let ((argv sb-ext:*posix-argv*))
    (if (member "--end-toplevel-options" argv :test #'string=)
        (rest (member "--end-toplevel-options" argv :test #'string=))
        (rest argv))))
