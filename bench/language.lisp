;;;; Benchmark of fluents and the plan language (issue 2).
;;;; Usage: scripts/bench language [--json FILE] [--samples N]

(quiet-load "assembly/language")

(defpackage #:assembly.bench.language
  (:use #:cl #:assembly.core #:assembly.fluents #:assembly.language))

(in-package #:assembly.bench.language)

(defun now-us () (monotonic-microseconds))

(defun thread-count () (length (sb-thread:list-all-threads)))

(defun waiting-p (fluent)
  "True once some thread is blocked in WAIT-FOR on FLUENT (bench-only peek)."
  (plusp (assembly.fluents::fluent-waiters (assembly.fluents::fluent-notifier fluent))))

(defun await-waiter (fluent)
  (loop until (waiting-p fluent) do (sb-thread:thread-yield)))

(defun sets-per-second (n &key waiter)
  (let* ((f (make-fluent :value 0))
         (stop (make-fluent :value nil))
         (thread (when waiter
                   ;; blocked on a derived fluent of F that stays false
                   (let ((never (fl-or stop (fl< f 0))))
                     (prog1 (sb-thread:make-thread (lambda () (wait-for never))
                                                   :name "bench waiter")
                       (await-waiter never))))))
    (let ((t0 (now-us)))
      (dotimes (i n) (setf (value f) i))
      (let ((dt (- (now-us) t0)))
        (when thread
          (setf (value stop) t)
          (sb-thread:join-thread thread))
        (/ n (max 1d-6 (* dt 1d-6)))))))

(defun wake-latencies (n)
  "Microseconds from (SETF VALUE) in this thread to WAIT-FOR returning in
another thread that was already blocked, N samples."
  (let* ((f (make-fluent :value 0))
         (want (make-fluent :value 0))
         (ready (fl>= f want))
         (ack (make-fluent :value 0))
         (woke (make-array n :element-type 'fixnum))
         (thread (sb-thread:make-thread
                  (lambda ()
                    (loop for i from 1 to n
                          do (setf (value want) i)
                             (wait-for ready)
                             (setf (aref woke (1- i)) (now-us))
                             (setf (value ack) i)))
                  :name "bench wake"))
         (samples '()))
    (loop for i from 1 to n
          do (loop until (and (eql i (value want)) (waiting-p ready))
                   do (sb-thread:thread-yield))
             (let ((t0 (now-us)))
               (setf (value f) i)
               (wait-for (fl>= ack i))
               (push (- (aref woke (1- i)) t0) samples)))
    (sb-thread:join-thread thread)
    samples))

(defun pursue-cycle-us (n inline-wins)
  (let ((never (make-fluent :value nil)))
    (let ((t0 (now-us)))
      (if inline-wins
          (dotimes (i n) (pursue :done (wait-for never)))
          (dotimes (i n) (pursue (wait-for never) :done)))
      (/ (- (now-us) t0) (float n 1d0)))))

(defun busy ()
  (let ((x 0)) (declare (fixnum x)) (loop (setf x (logand (1+ x) #xffff)))))

(defun cancel-latencies (n kind)
  "Microseconds from the winner deciding to PURSUE having returned (loser
unwound, cleanup run, thread joined).  KIND :WAIT (loser blocked in a 1 s
WAIT-FOR) or :BUSY (loser computing); losers alternate between a child
thread and the calling thread."
  (let ((never (make-fluent :value nil)) (samples '()))
    (dotimes (i n)
      (let* ((started (make-fluent :value nil))
             (t0 0))
        (flet ((loser ()
                 (setf (value started) t)
                 (ecase kind
                   (:wait (wait-for never :timeout 1))
                   (:busy (busy))))
               (winner ()
                 (wait-for started)
                 (setf t0 (now-us))
                 :won))
          (if (evenp i)
              (pursue (winner) (loser))
              (pursue (loser) (winner))))
        (push (- (now-us) t0) samples)))
    samples))

(defun idle-cpu (tasks seconds)
  (let* ((release (make-fluent :value nil))
         (blocked (make-fluent :value 0))
         (forms (loop repeat tasks
                      collect `(progn (pulse ,blocked) (wait-for ,release))))
         (runner (sb-thread:make-thread
                  (lambda () (eval `(par ,@forms)))
                  :name "bench idle")))
    (wait-for (fl>= (fl-funcall (lambda (x) (declare (ignore x)) (fluent-pulse-count blocked))
                                blocked)
                    tasks))
    (loop until (= tasks (assembly.fluents::fluent-waiters release))
          do (sleep 0.001))
    (let ((cpu0 (get-internal-run-time)) (wall0 (now-us)))
      (sleep seconds)
      (let ((cpu (/ (- (get-internal-run-time) cpu0) (float internal-time-units-per-second 1d0)))
            (wall (* 1d-6 (- (now-us) wall0))))
        (setf (value release) t)
        (sb-thread:join-thread runner)
        (/ cpu wall)))))

(defun main ()
  (let* ((options (parse-command-line (script-args)
                                      '((:json :string nil) (:samples :integer 10000))))
         (n (getf options :samples))
         (threads-before (thread-count))
         (results '()))
    (flet ((record (key value) (setf results (append results (list key value)))))
      ;; warm up code paths
      (sets-per-second 10000) (wake-latencies 100) (pursue-cycle-us 100 t)
      (record :sets_per_s_no_waiter (sets-per-second 5000000))
      (record :sets_per_s_with_waiter (sets-per-second 1000000 :waiter t))
      (let ((wake (wake-latencies n)))
        (record :wake_samples (length wake))
        (record :wake_latency_us_p50 (percentile wake 50))
        (record :wake_latency_us_p99 (percentile wake 99))
        (record :wake_latency_us_max (reduce #'max wake)))
      (record :pursue_cycle_us (pursue-cycle-us 5000 t))
      (record :pursue_cycle_us_child_wins (pursue-cycle-us 5000 nil))
      (let ((wait (cancel-latencies 1000 :wait))
            (busy (cancel-latencies 1000 :busy)))
        (record :cancel_latency_us_p50_wait (percentile wait 50))
        (record :cancel_latency_us_p99_wait (percentile wait 99))
        (record :cancel_latency_us_p50_busy (percentile busy 50))
        (record :cancel_latency_us_p99_busy (percentile busy 99))
        (record :cancel_latency_us_p99 (percentile (append wait busy) 99)))
      (record :idle_cpu_per_wall_100_tasks (idle-cpu 100 2))
      (sb-ext:gc :full t)
      (record :threads_before threads-before)
      (record :threads_after (thread-count)))
    (let ((targets '((:wake_latency_us_p99 <= 100) (:pursue_cycle_us <= 150)
                     (:cancel_latency_us_p99 <= 1000) (:idle_cpu_per_wall_100_tasks <= 0.01)
                     (:sets_per_s_no_waiter >= 2000000))))
      (format t "~&~40A ~14A ~A~%" "figure" "value" "target")
      (loop for (key value) on results by #'cddr
            do (let ((target (find key targets :key #'first)))
                 (format t "~40A ~14,vF ~@[~A~]~%" (string-downcase key)
                         (if (< (abs value) 1) 6 2) value
                         (and target
                              (format nil "~A ~A ~A" (second target) (third target)
                                      (if (funcall (if (eq (second target) '<=) #'<= #'>=)
                                                   value (third target))
                                          "met" "MISSED"))))))
      (format t "~40A ~14A ~A~%" "threads_after = threads_before" ""
              (if (= (getf results :threads_before) (getf results :threads_after)) "met" "MISSED")))
    (when (getf options :json)
      (write-json-file (getf options :json) results)
      (format t "~&wrote ~A~%" (getf options :json)))))

(unless (find-package :no-main) (main))
