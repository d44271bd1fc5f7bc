;;;; Heartbeat of sensor fluents (thesis §3.1, listing 3: fl-active / fl-gate).
;;;;
;;;; Every pulse stamps the fluent with a monotonic time, so "was it pulsed
;;;; recently?" is answered at once for a live sensor.  Only when the last
;;;; pulse is older than WITHIN does FL-ACTIVE wait — at most WITHIN seconds —
;;;; for a new one, so a sensor that was just started is not declared dead.
;;;; Unlike the thesis' version no pursue, thread or sleep is involved.

(in-package #:assembly.fluents)

(defvar *fl-default-within* 0.1d0
  "Default WITHIN (seconds) of FL-ACTIVE and FL-GATE.")

(defun %check-within (within)
  (unless (and (realp within) (assembly.core:finite-real-p within) (plusp within))
    (error 'invalid-timeout :name 'within :value within))
  within)

(defun fl-active (fluent &key (within *fl-default-within*))
  "True when FLUENT (or its base) was pulsed within the last WITHIN seconds
(a positive real), or is pulsed within the next WITHIN seconds; NIL
otherwise.  Returns at once for a live fluent, else blocks at most WITHIN
seconds.  Signals NOT-A-FLUENT or INVALID-TIMEOUT on bad input.  Any thread."
  (%check-fluent fluent)
  (%check-within within)
  (let* ((n (fluent-notifier fluent))
         (age (fluent-last-pulse-age n)))
    (if (and age (<= age within))
        t
        (let ((seen (fluent-pulses n)))
          (and (%wait-on n (lambda () (/= (fluent-pulses n) seen))
                         (%deadline within))
               t)))))

(defun fl-gate (fluent &key (within *fl-default-within*))
  "Return FLUENT when it is active (see FL-ACTIVE); otherwise signal the
plan failure FLUENT-INACTIVE naming FLUENT and WITHIN.  Use it before a
procedure that waits for a sensor event which a dead sensor would never
deliver.  Blocks at most WITHIN seconds."
  (if (fl-active fluent :within within)
      fluent
      (error 'fluent-inactive :fluent fluent :within within)))
