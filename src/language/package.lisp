;;;; The plan language: tasks, pursue/par, failure handling, retries.
;;;;
;;;; Names follow cram-language (CPL).  See docs/interfaces.md.

(defpackage #:assembly.language
  (:use #:cl #:assembly.fluents)
  (:import-from #:assembly.core
                #:assembly-error #:plan-failure #:simple-plan-failure
                #:invalid-argument #:emit-event #:*event-sinks*
                #:*log-stream* #:*log-level* #:monotonic-microseconds)
  (:export
   ;; tasks
   #:task #:task-p #:current-task #:task-name #:task-parent #:task-thread
   #:task-status #:top-level #:define-task-variable #:task-variables
   #:without-evaporation
   ;; concurrency
   #:pursue #:par #:try-all #:try-in-order #:with-timeout
   ;; failures
   #:fail #:with-failure-handling #:retry #:with-retry-counters #:do-retry
   #:retry-counter-remaining
   #:composite-failure #:composite-failure-failures
   #:timeout-failure #:timeout-failure-seconds
   #:retry-outside-handler #:cleanup-failure #:cleanup-failure-condition
   #:cleanup-failure-task))
