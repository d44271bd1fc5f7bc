;;;; Consuming fluents: PULSED and FL-VALUE-CHANGED, and the WHENEVER loop.
;;;;
;;;; A consuming fluent is true when something happened to its base since it
;;;; was last read true; reading it true (VALUE, or WAIT-FOR returning)
;;;; consumes that.  It is not a callback of its base: it shares the base's
;;;; lock and wait queue and compares the base's pulse counter (or value) with
;;;; what it last consumed.  So making one costs no registration at all, and
;;;; 100k short-lived (wait-for (pulsed f)) leave nothing behind on F.
;;;;
;;;; Unlike CRAM's, a fresh (PULSED F) counts only pulses that happen after
;;;; it was made: an old change of F is not a pulse.  To react to F's current
;;;; value as well, test (VALUE F) before waiting.

(in-package #:assembly.fluents)

(defstruct (pulse-fluent (:include fluent)
                         (:constructor %make-pulse-fluent)
                         (:copier nil))
  (source nil)
  (mode :once :type (member :never :once :always))
  (consumed 0 :type fixnum))

(defstruct (value-changed-fluent (:include fluent)
                                 (:constructor %make-value-changed-fluent)
                                 (:copier nil))
  (source nil)
  (test #'eql :type function)
  (key #'identity :type function)
  (reference nil))

(defun %share-notifier (f base)
  (setf (fluent-notifier f) base
        (fluent-lock f) (fluent-lock base)
        (fluent-queue f) (fluent-queue base))
  f)

(defun pulsed (fluent &key (handle-missed-pulses :once))
  "A consuming fluent that is true when FLUENT (or, if FLUENT is itself
consuming, its base) was pulsed — set or PULSEd — since the last true read.
Only pulses after this call count (a fresh PULSED is NIL).
HANDLE-MISSED-PULSES says what happens to pulses that arrive while nobody is
reading:
  :ONCE   (default) any number of pending pulses give one true read;
  :ALWAYS every pulse gives its own true read (missed pulses are replayed);
  :NEVER  like :ONCE for VALUE, but WAIT-FOR (and so WHENEVER) first drops
          pending pulses and waits for a new one.
Signals NOT-A-FLUENT or INVALID-ARGUMENT on bad input."
  (%check-fluent fluent)
  (unless (member handle-missed-pulses '(:never :once :always))
    (error 'invalid-argument :name 'handle-missed-pulses :value handle-missed-pulses
                             :expected ":NEVER, :ONCE or :ALWAYS"))
  (let ((base (fluent-notifier fluent)))
    (%pin base)
    (%share-notifier
     (%make-pulse-fluent :name (list 'pulsed (fluent-name fluent))
                         :source fluent :mode handle-missed-pulses
                         :consumed (fluent-pulses base))
     base)))

(defun %pulse-pending-p (p)
  (/= (fluent-pulses (fluent-notifier p)) (pulse-fluent-consumed p)))

(defmethod %peek ((p pulse-fluent)) (%pulse-pending-p p))

(defmethod %take-locked ((p pulse-fluent))
  (when (%pulse-pending-p p)
    (if (eq (pulse-fluent-mode p) :always)
        (setf (pulse-fluent-consumed p)
              (logand most-positive-fixnum (1+ (pulse-fluent-consumed p))))
        (setf (pulse-fluent-consumed p) (fluent-pulses (fluent-notifier p))))
    t))

(defmethod %before-wait-locked ((p pulse-fluent))
  (when (eq (pulse-fluent-mode p) :never)
    (setf (pulse-fluent-consumed p) (fluent-pulses (fluent-notifier p)))))

(defun %take-consuming (f)
  (let ((lock (fluent-lock f)))
    (sb-sys:without-interrupts
      (sb-thread:with-mutex (lock)
        (%take-locked f)))))

(defmethod value ((p pulse-fluent)) (%take-consuming p))

(defun fl-value-changed (fluent &key (test #'eql) (key #'identity))
  "A consuming fluent that is true when (FUNCALL KEY (VALUE FLUENT)) differs,
by TEST, from the reference value: the keyed value when this was called,
then the one seen at each true read.  Signals NOT-A-FLUENT on bad input."
  (%check-fluent fluent)
  (let* ((test (coerce test 'function))
         (key (coerce key 'function))
         (base (fluent-notifier fluent)))
    (%pin base)
    (%share-notifier
     (%make-value-changed-fluent :name (list 'fl-value-changed (fluent-name fluent))
                                 :source fluent :test test :key key
                                 :reference (funcall key (%peek fluent)))
     base)))

(defun %changed-p (c)
  (let ((now (funcall (value-changed-fluent-key c) (%peek (value-changed-fluent-source c)))))
    (values (not (funcall (value-changed-fluent-test c) (value-changed-fluent-reference c) now))
            now)))

(defmethod %peek ((c value-changed-fluent)) (values (%changed-p c)))

(defmethod %take-locked ((c value-changed-fluent))
  (multiple-value-bind (changed now) (%changed-p c)
    (when changed
      (setf (value-changed-fluent-reference c) now)
      t)))

(defmethod value ((c value-changed-fluent)) (%take-consuming c))

(defmethod print-object ((f pulse-fluent) stream)
  (print-unreadable-object (f stream :type t :identity t)
    (format stream "~S ~(~A~) pending=~:[no~;yes~]" (fluent-name f)
            (pulse-fluent-mode f) (%pulse-pending-p f))))

(defmethod print-object ((f value-changed-fluent) stream)
  (print-unreadable-object (f stream :type t :identity t)
    (format stream "~S" (fluent-name f))))

(defmacro whenever ((fluent &key timeout) &body body)
  "Evaluate the form FLUENT once, then forever: WAIT-FOR it and run BODY.
Written (whenever ((pulsed f)) …) it runs BODY once per pulse of F (see
PULSED for missed pulses).  BODY is inside a NIL block: (RETURN value)
leaves the loop.  With TIMEOUT (seconds), the loop also ends, returning NIL,
when a wait lasts longer than that.  A plain true fluent makes BODY run
continuously, as in CRAM.  Blocks the calling thread."
  (let ((f (gensym "FLUENT")) (tm (gensym "TIMEOUT")))
    `(let ((,f ,fluent) (,tm ,timeout))
       (block nil
         (loop
           (unless (wait-for ,f :timeout ,tm) (return nil))
           (locally ,@body))))))
