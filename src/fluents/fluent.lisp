;;;; Value fluents: a value with a lock, a wait queue and a pulse counter.
;;;;
;;;; Every change of a fluent (SETF VALUE or PULSE) is a pulse: it bumps the
;;;; pulse counter, stamps the time, wakes the threads blocked in WAIT-FOR on
;;;; it, and recomputes its derived fluents (network.lisp) in the thread that
;;;; made the change, before SETF VALUE returns.  There is no polling anywhere.
;;;;
;;;; Locking.  Each fluent that can change by itself (value fluents and
;;;; derived fluents) owns a mutex and a wait queue.  Consuming fluents
;;;; (PULSED, FL-VALUE-CHANGED) change only when their base changes, so they
;;;; share their base's mutex and queue: the base is their NOTIFIER.  A writer
;;;; holds one mutex at a time (the fluent it is committing), with interrupts
;;;; deferred, so an evaporated task can never leave a fluent half-updated or
;;;; a mutex held.  Waiters check the value under the same mutex before they
;;;; sleep, so no wake-up is lost.

(in-package #:assembly.fluents)

(defstruct (fluent (:constructor %make-fluent)
                   (:copier nil)
                   (:predicate fluent-p))
  "A value that can change and that threads can wait on.  Make plain ones
with MAKE-FLUENT; derived ones with FL-FUNCALL and friends."
  (name nil)
  (value nil)
  (lock nil)
  (queue nil)
  ;; the fluent whose lock, queue and pulses stand for this one's changes
  (notifier nil)
  (waiters 0 :type fixnum)
  (pulses 0 :type fixnum)
  ;; monotonic microseconds of the last pulse, or NIL when never pulsed
  (last-pulse nil)
  ;; weak pointers to derived fluents; replaced, never mutated, so
  ;; propagation may walk a snapshot without the lock
  (dependents '() :type list)
  (dependent-count 0 :type fixnum)
  (prune-mark 32 :type fixnum)
  ;; derived fluents are LAZY: registered with their sources (and so kept
  ;; up to date by propagation) only while OBSERVERS > 0
  (lazy nil)
  (observers 0 :type fixnum)
  (registered nil))

(setf (documentation 'fluent-p 'function)
      "True when the object X is a fluent (plain, derived or consuming).")
(setf (documentation 'fluent 'type)
      "The type of every fluent: plain (MAKE-FLUENT), derived (FL-FUNCALL and
the FL- operators) and consuming (PULSED, FL-VALUE-CHANGED).")

(defvar *in-callback* nil
  "The derived fluent whose function this thread is running, if any.")

;;; The network lock.  A change of a fluent that has dependents commits the
;;; source and recomputes the whole network below it inside one write
;;; section of this lock, bracketed by bumps of **NETWORK-VERSION** (odd
;;; while a section is open).  Readers of derived values use the version as
;;; a seqlock: they never see a derived value older than a source value they
;;; have already seen.  Changes of fluents without dependents skip all this.

(defvar *network-lock* (sb-thread:make-mutex :name "fluent network"))
(declaim (type fixnum **network-version**))
(sb-ext:defglobal **network-version** 0)

(defmacro %with-network-write (() &body body)
  "Run BODY as one network write section (caller defers interrupts)."
  `(sb-thread:with-mutex (*network-lock*)
     (unwind-protect
          (progn
            (setf **network-version** (logand most-positive-fixnum (1+ **network-version**)))
            (sb-thread:barrier (:write))
            ,@body)
       (sb-thread:barrier (:write))
       (setf **network-version** (logand most-positive-fixnum (1+ **network-version**))))))

(defun %consistent-read (f)
  "F's cached value, never older than any source value this thread saw."
  (loop
    (let ((v1 **network-version**))
      (cond ((evenp v1)
             (sb-thread:barrier (:read))
             (let ((value (fluent-value f)))
               (sb-thread:barrier (:read))
               (when (= v1 **network-version**)
                 (return value))))
            ((sb-thread:holding-mutex-p *network-lock*)
             (return (fluent-value f)))
            (t
             ;; a write section is open: wait for it to close
             (sb-thread:with-mutex (*network-lock*)))))))

(defun make-fluent (&key name value)
  "Make a plain value fluent named NAME (any object, used for printing and
events) holding VALUE.  Safe from any thread; the fluent is freed by the
garbage collector once unreferenced."
  (let ((f (%make-fluent :name name :value value
                         :lock (sb-thread:make-mutex :name "fluent")
                         :queue (sb-thread:make-waitqueue :name "fluent"))))
    (setf (fluent-notifier f) f)
    f))

(defgeneric name (object)
  (:documentation "The name of OBJECT (a fluent or a task)."))

(defmethod name ((f fluent)) (fluent-name f))

(defgeneric value (fluent)
  (:documentation "The current value of FLUENT.  Never blocks for long (a
consuming fluent takes its notifier's lock briefly).  For plain and derived
fluents reading has no effect; reading a consuming fluent (PULSED,
FL-VALUE-CHANGED) that is true consumes what made it true.  Any thread."))

(defgeneric (setf value) (new fluent)
  (:documentation "Set the value of the plain fluent FLUENT to NEW, which
counts as a pulse: waiters are woken and derived fluents are recomputed in
the calling thread before this returns NEW.  Signals FLUENT-NOT-SETTABLE for
derived fluents, FLUENT-RECURSIVE-UPDATE from inside a derived fluent's
function, and FLUENT-FUNCTION-ERROR (after every other dependent has been
updated) when a derived fluent's function signalled.  Any thread."))

(defmethod value ((f fluent)) (fluent-value f))

(defmethod value (x)
  (error 'not-a-fluent :value x))

(defmethod (setf value) (new x)
  (declare (ignore new))
  (error 'not-a-fluent :value x))

(defun %check-fluent (x &optional (argument 'fluent))
  (unless (fluent-p x) (error 'not-a-fluent :name argument :value x))
  x)

(defun fluent-pulse-count (fluent)
  "How many times FLUENT (or, for a consuming fluent, its base) has been
pulsed since it was made — for a derived fluent, while it was observed (see
FL-FUNCALL).  Any thread."
  (fluent-pulses (fluent-notifier (%check-fluent fluent))))

(defun fluent-last-pulse-age (fluent)
  "Seconds since FLUENT (or its base) was last pulsed, as a double, or NIL
when it was never pulsed."
  (let ((stamp (fluent-last-pulse (fluent-notifier (%check-fluent fluent)))))
    (and stamp (* 1d-6 (- (monotonic-microseconds) stamp)))))

;;; Committing a change.

(declaim (inline %notify-locked))
(defun %notify-locked (f)
  "Count a pulse of F and wake its waiters.  Caller holds F's lock."
  (setf (fluent-pulses f) (logand most-positive-fixnum (1+ (fluent-pulses f)))
        (fluent-last-pulse f) (monotonic-microseconds))
  (when (plusp (fluent-waiters f))
    (sb-thread:condition-broadcast (fluent-queue f))))

(declaim (ftype function %propagate))

(defun %change (f set-p new)
  "Set (when SET-P) and pulse the fluent F, then update its network."
  (when *in-callback*
    (error 'fluent-recursive-update :fluent f :callback-of *in-callback*))
  (let ((problem nil) (done nil))
    (sb-sys:without-interrupts
      ;; Fast path: no dependents.  Checked under F's lock, the lock under
      ;; which a derived fluent registers itself with F, so a registration
      ;; either precedes this check or sees the committed value.
      (sb-thread:with-mutex ((fluent-lock f))
        (unless (fluent-dependents f)
          (when set-p (setf (fluent-value f) new))
          (%notify-locked f)
          (setf done t)))
      (unless done
        (%with-network-write ()
          (sb-thread:with-mutex ((fluent-lock f))
            (when set-p (setf (fluent-value f) new))
            (%notify-locked f))
          (setf problem (%propagate f)))))
    (when problem (error problem))
    new))

(defun %settable-p (f)
  (and (eq (fluent-notifier f) f) (eq (type-of f) 'fluent)))

(defmethod (setf value) (new (f fluent))
  (unless (%settable-p f) (error 'fluent-not-settable :fluent f))
  (%change f t new))

(defun pulse (fluent)
  "Pulse FLUENT without changing its value: wake its waiters, count a pulse
for PULSED and FL-ACTIVE, and recompute its derived fluents.  FLUENT may be
a plain or a derived fluent (not a consuming one).  Returns FLUENT."
  (%check-fluent fluent)
  (unless (eq (fluent-notifier fluent) fluent)
    (error 'fluent-not-settable :fluent fluent))
  (%change fluent nil nil)
  fluent)

;;; Waiting.

(defun %deadline (timeout)
  "Validate TIMEOUT (NIL or seconds) and return a monotonic-microsecond
deadline, or NIL for none."
  (cond ((null timeout) nil)
        ((and (realp timeout) (assembly.core:finite-real-p timeout) (>= timeout 0))
         (+ (monotonic-microseconds) (ceiling (* timeout 1000000))))
        (t (error 'invalid-timeout :value timeout))))

(declaim (ftype function %observe %unobserve))

(defun %call-observing (n thunk)
  "Call THUNK with the lazy fluent N registered in the network (so that
changes of its sources reach its waiters), then unregister it again."
  (when (and *in-callback* (fluent-lazy n))
    (error 'fluent-recursive-update :fluent n :callback-of *in-callback*))
  (if (not (fluent-lazy n))
      (funcall thunk)
      (let ((observed nil))
        (unwind-protect
             (progn
               (sb-sys:without-interrupts
                 (sb-thread:with-mutex (*network-lock*)
                   (%observe n))
                 (setf observed t))
               (funcall thunk))
          (when observed
            (sb-sys:without-interrupts
              (sb-thread:with-mutex (*network-lock*)
                (%unobserve n))))))))

(defun %wait-on (n take deadline)
  (%call-observing n (lambda () (%%wait-on n take deadline))))

(defun %%wait-on (n take deadline)
  "Block until the function TAKE, called with N's lock held, returns true;
return its value, or NIL once DEADLINE (monotonic µs, or NIL) has passed.
Interruptible while sleeping; the lock and the waiter count are restored
when an interrupt unwinds the wait."
  (let ((lock (fluent-lock n))
        (queue (fluent-queue n))
        (counted nil)
        (result nil))
    (sb-sys:without-interrupts
      (unwind-protect
           (progn
             (sb-thread:grab-mutex lock)
             (incf (fluent-waiters n))
             (setf counted t)
             (loop
               (setf result (funcall take))
               (when result (return))
               (let ((left (and deadline (- deadline (monotonic-microseconds)))))
                 (when (and left (<= left 0)) (return))
                 (sb-sys:with-local-interrupts
                   (sb-thread:condition-wait queue lock
                                             :timeout (and left (* left 1d-6))))
                 (unless (sb-thread:holding-mutex-p lock)
                   (sb-thread:grab-mutex lock)))))
        (unless (sb-thread:holding-mutex-p lock)
          (sb-thread:grab-mutex lock))
        (when counted (decf (fluent-waiters n)))
        (sb-thread:release-mutex lock)))
    result))

(defgeneric %take-locked (fluent)
  (:documentation "FLUENT's value for WAIT-FOR, consuming it when that is
part of its meaning; called with the notifier's lock held."))

(defmethod %take-locked ((f fluent)) (fluent-value f))

(defgeneric %before-wait-locked (fluent)
  (:documentation "Called under the notifier's lock when WAIT-FOR starts.")
  (:method ((f fluent)) nil))

(defun wait-for (fluent &key timeout)
  "Block the calling thread until FLUENT is non-NIL and return that value,
or return NIL once TIMEOUT seconds (a non-negative real; NIL waits forever)
have passed — it never blocks past the timeout.  A change made before, during
or after the call is seen (no lost wake-up).  Waiting uses no CPU, and an
evaporating task blocked here unwinds at once.  Signals NOT-A-FLUENT and
INVALID-TIMEOUT on bad input, and FLUENT-RECURSIVE-UPDATE when called from
a derived fluent's function.  Any thread."
  (%check-fluent fluent)
  (when *in-callback*
    (error 'fluent-recursive-update :fluent fluent :callback-of *in-callback*))
  (let ((deadline (%deadline timeout)))
    (or (and (eq (fluent-notifier fluent) fluent) (value fluent))
        (let ((first t))
          (%wait-on (fluent-notifier fluent)
                    (lambda ()
                      (when first
                        (setf first nil)
                        (%before-wait-locked fluent))
                      (%take-locked fluent))
                    deadline)))))

(defmethod print-object ((f fluent) stream)
  (print-unreadable-object (f stream :type t :identity t)
    (format stream "~@[~S ~]~S" (fluent-name f) (fluent-value f))))
