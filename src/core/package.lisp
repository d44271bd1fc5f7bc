;;;; The lowest layer: the condition root and small utilities.

(defpackage #:assembly.core
  (:use #:cl)
  (:export
   ;; conditions
   #:assembly-condition #:assembly-error #:plan-failure
   #:simple-plan-failure #:invalid-argument #:invalid-argument-name
   #:invalid-argument-value #:invalid-argument-expected
   #:non-finite-value #:non-finite-value-where #:non-finite-value-value
   ;; utils
   #:finite-real-p #:check-finite #:ensure-double
   #:monotonic-seconds #:monotonic-microseconds
   #:*log-stream* #:*log-level* #:log-event #:with-log-file
   #:*event-sinks* #:emit-event
   #:bad-command-line #:parse-command-line #:write-json-file #:percentile #:script-args))
