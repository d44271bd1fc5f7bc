;;;; Fluents: reactive values, derived fluent networks, pulses, heartbeats.
;;;;
;;;; Names follow cram-language (CPL) so plans written against CRAM read the
;;;; same.  See docs/interfaces.md, section assembly.fluents.

(defpackage #:assembly.fluents
  (:use #:cl)
  (:import-from #:assembly.core
                #:assembly-error #:plan-failure #:invalid-argument
                #:monotonic-microseconds)
  (:export
   ;; the fluent object
   #:fluent #:fluent-p #:make-fluent #:value #:name #:pulse
   #:fluent-pulse-count #:fluent-last-pulse-age #:fluent-callback-count
   ;; waiting
   #:wait-for #:whenever
   ;; networks
   #:fl-funcall #:fl-apply #:fl< #:fl> #:fl<= #:fl>= #:fl= #:fl-eq #:fl-eql
   #:fl-and #:fl-or #:fl-not #:fl+ #:fl- #:fl* #:fl/
   #:fl-value-changed #:pulsed
   ;; heartbeat
   #:fl-active #:fl-gate #:*fl-default-within*
   ;; conditions
   #:fluent-error #:fluent-error-fluent #:not-a-fluent #:invalid-timeout
   #:fluent-not-settable #:fluent-recursive-update
   #:fluent-recursive-update-callback-of
   #:fluent-function-error #:fluent-function-error-original
   #:fluent-inactive #:fluent-inactive-fluent #:fluent-inactive-within))
