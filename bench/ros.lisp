;;;; scripts/bench ros [--json FILE] [--rate HZ] [--seconds S]
;;;;
;;;; Wrench topic → *WRENCH-STATE-FLUENT* latency and loss across processes
;;;; through a private ROS master: another process (scripts/sim-node
;;;; --bench-publisher) publishes geometry_msgs/WrenchStamped at RATE Hz for
;;;; SECONDS, stamped at publication; this process's wrench subscriber
;;;; writes each into the fluent and records stamp → fluent-written time.
;;;; Both processes share the machine's clock.  Targets: p99 ≤ 2000 µs,
;;;; 0 dropped.
;;;;
;;;; To tell where a tail comes from, the publisher also reports its own
;;;; timing (how late each tick started, how long each publish call took,
;;;; its GC count) through --stats-file, this process counts its own GCs
;;;; during the run, and the load average is read before and after.

(handler-bind ((warning #'muffle-warning))
  (let ((*standard-output* (make-broadcast-stream)))
    (asdf:load-system "assembly/ros")))

(in-package #:assembly.ros)

(defun %load-average ()
  "The 1-minute load average of this machine (from /proc/loadavg), or -1."
  (or (ignore-errors
       (with-open-file (in "/proc/loadavg")
         (let ((*read-default-float-format* 'double-float))
           (coerce (read-from-string (read-line in)) 'double-float))))
      -1d0))

(defun %read-stats (file)
  "The publisher's timing plist from FILE, or NIL when it wrote none."
  (ignore-errors
   (with-open-file (in file)
     (with-standard-io-syntax (let ((*read-eval* nil)) (read in))))))

(defun bench-ros (&key (rate 1000d0) (seconds 10d0) json)
  ;; Fewer, not longer, nursery collections: GC pauses are the latency tail.
  (setf (sb-ext:bytes-consed-between-gcs) (* 256 1024 1024))
  (let* ((count (round (* rate seconds)))
         (port (free-port))
         (script (namestring (asdf:system-relative-pathname "assembly" "scripts/sim-node")))
         (topic "/bench/wrench")
         (stats-file (format nil "~A/assembly-bench-ros-~D.sexp"
                             (string-right-trim "/" (or (sb-ext:posix-getenv "TMPDIR") "/tmp"))
                             port))
         (load-before (%load-average))
         (gcs nil))
    (multiple-value-bind (master uri) (start-master :port port)
      (let ((publisher nil) (sub nil))
        (unwind-protect
             (progn
               (start-ros :config (make-ros-config :master-uri uri :node-name "assembly_bench"
                                                   :max-wrench-age 1d0))
               (setf sub (start-wrench-subscriber :topic topic :max-age 1d0
                                                  :fluent (make-fluent :name :bench-wrench)
                                                  :record-latencies count))
               (setf publisher
                     (start-child-process script (list "--bench-publisher" "--master-uri" uri
                                                       "--wrench-topic" topic
                                                       "--rate" (princ-to-string rate)
                                                       "--count" (princ-to-string count)
                                                       "--stats-file" stats-file)
                                          :name "bench publisher"))
               (sb-ext:gc :full t)     ; tenure what loading left in the nursery
               (setf gcs (%gc-counter))
               ;; Wait for the whole run (another process: poll).
               (let ((deadline (+ (monotonic-seconds) seconds 60)) (last -1) (still 0))
                 (loop (let ((n (wrench-received sub)))
                         (when (>= n count) (return))
                         (when (> (monotonic-seconds) deadline) (return))
                         ;; the publisher finished and nothing more arrives
                         (if (and (= n last) (not (child-process-alive-p publisher)))
                             (when (> (incf still) 20) (return))
                             (setf still 0 last n)))
                       (sleep 0.1)))
               (multiple-value-bind (lat seqs written) (wrench-latencies sub)
                 (let* ((received (length lat))
                        (unique (length (remove-duplicates (coerce seqs 'list))))
                        (dropped (- count unique))
                        (p50 (percentile lat 50)) (p90 (percentile lat 90))
                        (p95 (percentile lat 95))
                        (p99 (percentile lat 99)) (mx (if (plusp received) (reduce #'max lat) 0))
                        (over (count-if (lambda (l) (> l 2000)) lat))
                        (pstats (%read-stats stats-file))
                        (load-after (%load-average))
                        ;; fluent written − publish call returned, per seq: the
                        ;; delivery alone, without the sender's own delays
                        (sent (coerce (getf pstats :sent) 'vector))
                        (after-send (if (= (length sent) count)
                                        (map 'vector (lambda (s w) (* 1d6 (- w (aref sent (1- s)))))
                                             seqs written)
                                        #()))
                        (as50 (percentile after-send 50)) (as99 (percentile after-send 99))
                        (asmax (if (plusp (length after-send)) (reduce #'max after-send) 0)))
                   (multiple-value-bind (sub-gcs sub-gc-ms) (funcall gcs)
                   (format t "~&ROS wrench topic -> fluent, ~D msgs at ~,0F Hz over ~,1F s (separate publisher process)~%"
                           count rate seconds)
                   (format t "~&  ~28A ~12@A~%" "figure" "value")
                   (loop for (k v) in `(("latency p50 (us)" ,p50) ("latency p90 (us)" ,p90)
                                        ("latency p95 (us)" ,p95)
                                        ("latency p99 (us)" ,p99) ("latency max (us)" ,mx)
                                        ("over 2000 us" ,over)
                                        ("received" ,received) ("dropped" ,dropped)
                                        ("dropped stale" ,(wrench-dropped-stale sub))
                                        ("after send p50 (us)" ,as50)
                                        ("after send p99 (us)" ,as99)
                                        ("after send max (us)" ,asmax)
                                        ("subscriber GCs" ,sub-gcs) ("subscriber GC ms" ,sub-gc-ms)
                                        ("publisher tick late p50 (us)" ,(getf pstats :late-p50 -1))
                                        ("publisher tick late p99 (us)" ,(getf pstats :late-p99 -1))
                                        ("publisher tick late max (us)" ,(getf pstats :late-max -1))
                                        ("publish call p50 (us)" ,(getf pstats :publish-p50 -1))
                                        ("publish call p99 (us)" ,(getf pstats :publish-p99 -1))
                                        ("publish call max (us)" ,(getf pstats :publish-max -1))
                                        ("publisher GCs" ,(getf pstats :gc-count -1))
                                        ("publisher GC ms" ,(getf pstats :gc-ms -1))
                                        ("load avg before" ,load-before)
                                        ("load avg after" ,load-after))
                         do (format t "  ~30A ~12,1F~%" k v))
                   (format t "~&  targets: p99 <= 2000 us ~:[MISSED~;met~], 0 dropped ~:[MISSED~;met~]~%"
                           (<= p99 2000) (zerop dropped))
                   (when json
                     (write-json-file json
                                      (list :wrench_to_fluent_latency_us_p50 p50
                                            :wrench_to_fluent_latency_us_p90 p90
                                            :wrench_to_fluent_latency_us_p95 p95
                                            :wrench_to_fluent_latency_us_p99 p99
                                            :over_2000_us over
                                            :wrench_to_fluent_latency_us_max mx
                                            :dropped_at_1khz (if (= rate 1000d0) dropped nil)
                                            :dropped dropped :received received :sent count
                                            :rate_hz rate :seconds seconds
                                            :after_send_latency_us_p50 as50
                                            :after_send_latency_us_p99 as99
                                            :after_send_latency_us_max asmax
                                            :subscriber_gc_count sub-gcs :subscriber_gc_ms sub-gc-ms
                                            :publisher_tick_late_us_p50 (getf pstats :late-p50)
                                            :publisher_tick_late_us_p99 (getf pstats :late-p99)
                                            :publisher_tick_late_us_max (getf pstats :late-max)
                                            :publish_call_us_p50 (getf pstats :publish-p50)
                                            :publish_call_us_p99 (getf pstats :publish-p99)
                                            :publish_call_us_max (getf pstats :publish-max)
                                            :publisher_gc_count (getf pstats :gc-count)
                                            :publisher_gc_ms (getf pstats :gc-ms)
                                            :load_average_before load-before
                                            :load_average_after load-after)))
                   (and (<= p99 2000) (zerop dropped))))))
          (when publisher (stop-child-process publisher))
          (when sub (stop-wrench-subscriber sub))
          (stop-ros)
          (ignore-errors (delete-file stats-file))
          (stop-master master)
          (remove-ros-scratch-directory))))))

(let ((opts (parse-command-line (script-args)
                                '((:json :string nil) (:rate :real 1000d0) (:seconds :real 10d0)))))
  (bench-ros :rate (getf opts :rate) :seconds (getf opts :seconds) :json (getf opts :json))
  (sb-ext:exit :code 0 :abort t))
