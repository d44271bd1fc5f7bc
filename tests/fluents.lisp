;;;; Tests of assembly.fluents: values, networks, pulses, waiting, heartbeat.

(defpackage #:assembly.tests.fluents
  (:use #:cl #:assembly.core #:assembly.fluents)
  (:import-from #:fiveam #:def-suite #:in-suite #:test #:is #:is-true
                #:is-false #:signals)
  (:import-from #:assembly.tests #:with-timeout-and-leak-check #:approx=))

(in-package #:assembly.tests.fluents)

(def-suite fluents :in assembly.tests:all :description "Fluents and fluent networks.")
(in-suite fluents)

(defun spawn (fn &optional (name "test helper"))
  (sb-thread:make-thread fn :name name))

(defun join (thread &optional (seconds 10))
  (sb-thread:join-thread thread :timeout seconds :default :timed-out))

;;; Values and networks

(test fluents.value-and-setf
  (let ((f (make-fluent :name 'speed :value 3)))
    (is (= 3 (value f)))
    (is (eq 'speed (name f)))
    (is (= 7 (setf (value f) 7)))
    (is (= 7 (value f)))
    (is (= 1 (fluent-pulse-count f)))
    (pulse f)
    (is (= 2 (fluent-pulse-count f)))
    (is (= 7 (value f)) "PULSE keeps the value")))

(test fluents.network-recomputes-on-change
  (let* ((a (make-fluent :value 1))
         (b (make-fluent :value 2))
         (sum (fl+ a b 10))
         (big (fl> sum 20))
         (both (fl-and a b))
         (either (fl-or nil b))
         (no (fl-not a))
         (sq (fl-funcall (lambda (x) (* x x)) a))
         (ap (fl-apply #'list a (list b 3))))
    (is (= 13 (value sum)))
    (is-false (value big))
    (is (= 2 (value both)))
    (is (= 2 (value either)))
    (is-false (value no))
    (is (equal '(1 2 3) (value ap)))
    (setf (value a) 9)
    (is (= 21 (value sum)))
    (is-true (value big))
    (is (= 81 (value sq)))
    (let* ((p (make-fluent :value 1)) (q (make-fluent :value 2))
           (both (fl-and p q)) (either (fl-or nil q)))
      (setf (value q) nil)
      (is-false (value both))
      (is-false (value either))
      (setf (value p) nil (value q) :yes)
      (is-false (value both))
      (is (eq :yes (value either))))
    (setf (value b) 5)
    (is (equal '(9 5 3) (value ap)))
    (is-true (value (fl= 3 (fl- 5 2))))
    (is-true (value (fl-eq :x (make-fluent :value :x))))
    (is (approx= 4.5d0 (value (fl/ (fl* a 1d0) 2))))
    (is-true (value (fl< 1 a)))))

(test fluents.derived-fluent-waiters-wake
  (with-timeout-and-leak-check (10)
    (let* ((force (make-fluent :value 0.0d0))
           (contact (fl> force 5.0d0))
           (th (spawn (lambda () (wait-for contact :timeout 5)))))
      (loop for x from 0d0 to 6d0 by 0.5d0 do (setf (value force) x))
      (is (eq t (join th))))))

;;; wait-for

(test fluents.wait-for-returns-true-value
  (let ((f (make-fluent :value :ready)))
    (is (eq :ready (wait-for f)))
    (is (eq :ready (wait-for f :timeout 0)))))

(test fluents.wait-for-timeout-is-honoured
  (let ((f (make-fluent :value nil))
        (t0 (monotonic-seconds)))
    (is (null (wait-for f :timeout 0.05)))
    (let ((elapsed (- (monotonic-seconds) t0)))
      (is (>= elapsed 0.049d0))
      (is (< elapsed 0.5d0) "waited ~,3F s for a 0.05 s timeout" elapsed))
    (is (null (wait-for f :timeout 0)))
    (is (null (wait-for (fl> (make-fluent :value 0) 1) :timeout 1/100)))))

(test fluents.no-lost-wakeup
  ;; The waiter starts before, during or after the change, at random.
  (with-timeout-and-leak-check (30)
    (let ((random (sb-ext:seed-random-state 42)) (ok 0))
      (dotimes (i 2000)
        (let* ((f (make-fluent :value nil))
               (derived (fl-funcall #'identity f))
               (target (if (evenp i) f derived))
               (delay (random 3 random))
               (th (spawn (lambda () (wait-for target :timeout 5)))))
          (when (= delay 1) (sb-thread:thread-yield))
          (setf (value f) i)
          (when (eql i (join th)) (incf ok))))
      (is (= 2000 ok)))))

(test fluents.million-updates-against-waiter
  (with-timeout-and-leak-check (30)
    (let* ((n 1000000)
           (f (make-fluent :value 0))
           (done (fl>= f n))
           (waiter (spawn (lambda ()
                            (let ((p (pulsed f)) (last -1) (wakes 0) (monotonic t))
                              (loop
                                (wait-for p)
                                (incf wakes)
                                (let* ((finished (value done)) (v (value f)))
                                  (when (< v last) (setf monotonic nil))
                                  (setf last v)
                                  (when finished (return (list last wakes monotonic))))))))))
      (loop for i from 1 to n do (setf (value f) i))
      (destructuring-bind (last wakes monotonic) (join waiter 20)
        (is (= n last))
        (is (plusp wakes))
        (is-true monotonic)))))

(test fluents.derived-ping-pong-100k
  ;; Two threads play ping-pong over derived fluents of sources both of them
  ;; write; each must see the newest value every time (no stale
  ;; recomputation) and never hang.
  (with-timeout-and-leak-check (40)
    (let* ((n 100000)
           (ping (make-fluent :value 0)) (want-ping (make-fluent :value 0))
           (pong (make-fluent :value 0)) (want-pong (make-fluent :value 0))
           (ping-ready (fl>= ping want-ping))
           (pong-ready (fl>= pong want-pong))
           (ping+1 (fl+ ping 1))
           (stale 0)
           (other (spawn (lambda ()
                           (loop for i from 1 to n
                                 do (setf (value want-ping) i)
                                    (wait-for ping-ready)
                                    (unless (= (value ping+1) (1+ i)) (incf stale))
                                    (setf (value pong) i))
                           :done))))
      (loop for i from 1 to n
            do (setf (value want-pong) i)
               (setf (value ping) i)
               (wait-for pong-ready)
               (unless (= (value pong) i) (incf stale)))
      (is (eq :done (join other)))
      (is (= 0 stale))
      (is (= n (value pong))))))

(test fluents.fresh-derived-per-round
  ;; The CRAM idiom (wait-for (fl>= x i)) with a new derived fluent each round.
  (with-timeout-and-leak-check (20)
    (let* ((n 5000)
           (ping (make-fluent :value 0))
           (pong (make-fluent :value 0))
           (ping+1 (fl+ ping 1))
           (stale 0)
           (other (spawn (lambda ()
                           (loop for i from 1 to n
                                 do (wait-for (fl>= ping i))
                                    (unless (= (value ping+1) (1+ i)) (incf stale))
                                    (setf (value pong) i))
                           :done))))
      (loop for i from 1 to n
            do (setf (value ping) i)
               (wait-for (fl>= pong i)))
      (is (eq :done (join other)))
      (is (= 0 stale)))))

;;; Pulses

(test fluents.fresh-pulsed-counts-only-new-pulses
  (let ((f (make-fluent :value 1)))
    (setf (value f) 2)
    (let ((p (pulsed f)))
      (is-false (value p) "an old change is not a pulse")
      (is (null (wait-for p :timeout 0)))
      (setf (value f) 3)
      (is-true (value p))
      (is-false (value p) "reading consumed the pulse"))))

(test fluents.pulsed-handle-missed-pulses
  (let* ((f (make-fluent :value 0))
         (once (pulsed f))
         (always (pulsed f :handle-missed-pulses :always))
         (never (pulsed f :handle-missed-pulses :never)))
    (dotimes (i 3) (pulse f))
    (is-true (value once))
    (is-false (value once) ":once merges missed pulses")
    (is (equal '(t t t nil) (loop repeat 4 collect (value always))) ":always replays each")
    (is (null (wait-for never :timeout 0.01)) ":never drops pulses pending before the wait")
    (signals invalid-argument (pulsed f :handle-missed-pulses :sometimes))))

(test fluents.value-changed
  (let* ((f (make-fluent :value 1))
         (c (fl-value-changed f)))
    (is-false (value c))
    (setf (value f) 1)
    (is-false (value c) "same value: no change")
    (setf (value f) 2)
    (is-true (value c))
    (is-false (value c))
    (let ((k (fl-value-changed f :key #'evenp)))
      (setf (value f) 4)
      (is-false (value k))
      (setf (value f) 5)
      (is-true (value k)))))

(test fluents.whenever-runs-once-per-pulse
  (with-timeout-and-leak-check (10)
    (let* ((f (make-fluent :value 0))
           (ready (make-fluent :value nil))
           (seen '())
           (th (spawn (lambda ()
                        (let ((p (pulsed f :handle-missed-pulses :always)))
                          (setf (value ready) t)
                          (whenever (p)
                            (push (value f) seen)
                            (when (>= (length seen) 5) (return :stopped))))))))
      (wait-for ready)
      (dotimes (i 5) (pulse f))
      (is (eq :stopped (join th)))
      (is (= 5 (length seen))))))

(test fluents.whenever-timeout-ends-loop
  (let ((f (make-fluent :value 0)) (runs 0))
    (is (null (whenever ((pulsed f) :timeout 0.01) (incf runs))))
    (is (= 0 runs))))

(test fluents.callback-count-stays-bounded
  ;; 100k short-lived waits on a long-lived sensor fluent.
  (with-timeout-and-leak-check (40)
    (let* ((sensor (make-fluent :name 'sensor :value 0))
           (stop (make-fluent :value nil))
           (pulser (spawn (lambda ()
                            (loop until (value stop) do (pulse sensor))))))
      (unwind-protect
           (progn
             (dotimes (i 100000) (wait-for (pulsed sensor)))
             (is (= 0 (fluent-callback-count sensor))
                 "PULSED registers no callback on its source")
             ;; Derived fluents are registered weakly and freed by the GC.
             ;; A derived fluent is registered only while it is waited for.
             (let ((peak 0))
               (dotimes (i 20000)
                 (let ((seen (fluent-pulse-count sensor)))
                   (wait-for (fl> (fl-funcall (lambda (v) (declare (ignore v))
                                                (fluent-pulse-count sensor))
                                              sensor)
                                  seen)))
                 (setf peak (max peak (fluent-callback-count sensor))))
               (is (<= peak 1) "peak ~D callbacks" peak)
               (is (= 0 (fluent-callback-count sensor))))
             ;; Pinned ones (a PULSED made on them) are freed by the GC.
             (dotimes (i 1000)
               (wait-for (pulsed (fl+ sensor 0))))
             (sb-ext:gc :full t)
             (is (<= (fluent-callback-count sensor) 5)
                 "~D callbacks left after GC" (fluent-callback-count sensor)))
        (setf (value stop) t)
        (join pulser)))))

;;; Bad input

(test fluents.bad-input-is-typed
  (let ((f (make-fluent :value nil)))
    (signals not-a-fluent (wait-for 42))
    (signals not-a-fluent (pulse "x"))
    (signals not-a-fluent (pulsed :x))
    (signals not-a-fluent (value 3))
    (signals invalid-timeout (wait-for f :timeout -1))
    (signals invalid-timeout (wait-for f :timeout "soon"))
    (signals invalid-timeout (wait-for f :timeout sb-ext:double-float-positive-infinity))
    (signals fluent-not-settable (setf (value (fl-not f)) t))
    (signals fluent-not-settable (setf (value (pulsed f)) t))
    (is (typep (make-condition 'not-a-fluent :value 1) 'assembly-error))
    (is (search "is not a fluent" (princ-to-string (make-condition 'not-a-fluent :value 1))))))

(test fluents.set-inside-callback-is-refused
  (let* ((a (make-fluent :value 0))
         (b (make-fluent :value 0))
         (bad (fl-funcall (lambda (x) (when (> x 0) (setf (value b) x)) x) a))
         (pin (pulsed bad)))
    (declare (ignorable pin))
    (signals fluent-recursive-update (setf (value a) 1))
    (is (= 1 (value a)) "the source keeps its new value")
    (is (= 0 (value b)) "nothing was set from the callback")
    (is (= 0 (value bad)) "the derived fluent keeps its old value")
    (signals fluent-recursive-update
      (fl-funcall (lambda (x) (setf (value a) x)) a))
    (signals fluent-recursive-update
      (fl-funcall (lambda (x) (wait-for a :timeout 1) x) a))))

(test fluents.signalling-function-keeps-network-consistent
  (let* ((a (make-fluent :value 2))
         (inv (fl-funcall (lambda (x) (/ 12 x)) a))
         (pin (pulsed inv))            ; observed: kept up to date by A
         (lazy (fl-funcall (lambda (x) (/ 12 x)) a)) ; unobserved
         (dbl (fl* a 2))
         (pin2 (pulsed dbl)))
    (declare (ignorable pin pin2))
    (is (= 6 (value inv)))
    (let ((c (handler-case (progn (setf (value a) 0) nil)
               (fluent-function-error (c) c))))
      (is (typep c 'fluent-function-error))
      (is (typep (fluent-function-error-original c) 'division-by-zero))
      (is (search "keeps its previous value" (princ-to-string c))))
    (is (= 0 (value a)))
    (is (= 6 (value inv)) "old value kept")
    (is (= 0 (value dbl)) "other dependents updated")
    (signals fluent-function-error (value lazy))
    (setf (value a) 4)
    (is (= 3 (value inv)) "recovers on the next good value")
    (is (= 3 (value lazy)))
    (signals fluent-function-error (fl-funcall (lambda (x) (error "bad ~A" x)) a))
    (is (= 2 (fluent-callback-count a)) "only the two observed fluents are callbacks")))

;;; Heartbeat

(test fluents.heartbeat
  (with-timeout-and-leak-check (10)
    (let ((live (make-fluent :value 0))
          (dead (make-fluent :value 0)))
      (setf (value live) 1)
      (is-true (fl-active live :within 0.5))
      (is (eq live (fl-gate live :within 0.5)))
      (is-false (fl-active dead :within 0.01))
      (let ((c (handler-case (progn (fl-gate dead :within 0.01) nil)
                 (plan-failure (c) c))))
        (is (typep c 'fluent-inactive))
        (is (not (typep c 'error)) "a plan failure, not an error")
        (is (eq dead (fluent-inactive-fluent c))))
      ;; a sensor that starts during the window counts as active
      (let* ((late (make-fluent :value 0))
             (th (spawn (lambda () (fl-active late :within 5)))))
        (loop until (sb-thread:thread-alive-p th))
        (loop repeat 1000 until (null (sb-thread:thread-alive-p th))
              do (pulse late) (sb-thread:thread-yield))
        (is (eq t (join th))))
      (signals invalid-timeout (fl-active live :within 0))
      (signals not-a-fluent (fl-gate nil)))))
