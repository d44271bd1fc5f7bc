;;;; Fluent networks: derived fluents computed from other fluents.
;;;;
;;;; A derived fluent holds its sources strongly.  It is registered with its
;;;; sources — they hold a weak pointer to it (trivial-garbage) and recompute
;;;; it when they change — only while it is observed: while a thread waits
;;;; for it (WAIT-FOR, FL-ACTIVE), while a registered derived fluent depends
;;;; on it, or for good once a consuming fluent (PULSED, FL-VALUE-CHANGED) was
;;;; made on it.  An unobserved derived fluent computes its value from its
;;;; sources when read.  So the CRAM idiom (wait-for (fl> force x)) leaves no
;;;; callback on FORCE once the wait is over, and the garbage collector frees
;;;; derived fluents nobody uses (dead weak pointers are pruned when met).
;;;;
;;;; Registration, unregistration and propagation all hold *NETWORK-LOCK*,
;;;; so they never interleave.  A propagation recomputes each registered
;;;; dependent under the dependent's own lock, wakes its waiters and goes on
;;;; down the network; readers use the seqlock in fluent.lisp.

(in-package #:assembly.fluents)

(defstruct (derived-fluent (:include fluent)
                           (:constructor %make-derived-fluent)
                           (:copier nil))
  (function nil :type function)
  (args '() :type list))

(defmethod value ((d derived-fluent))
  (if (fluent-registered d)
      (%consistent-read d)
      (%fresh-value d)))

(defgeneric %peek (x)
  (:documentation "The value of X as a source of a derived fluent: without
consuming anything; non-fluents stand for themselves.")
  (:method (x) x)
  (:method ((f fluent)) (fluent-value f)))

(declaim (ftype function %compute))

(defmethod %peek ((d derived-fluent))
  (if (fluent-registered d)
      (fluent-value d)
      (multiple-value-bind (v c) (%compute d)
        (if c (error c) v))))

(defun %fresh-value (d)
  "The value of the unregistered derived fluent D, computed from its sources
at one consistent moment of the network."
  (loop
    (let ((v1 **network-version**))
      (cond ((or (evenp v1) (sb-thread:holding-mutex-p *network-lock*))
             (sb-thread:barrier (:read))
             (multiple-value-bind (v c) (%compute d)
               (sb-thread:barrier (:read))
               (when (or (= v1 **network-version**)
                         (sb-thread:holding-mutex-p *network-lock*))
                 (if c (error c) (return v)))))
            (t (sb-thread:with-mutex (*network-lock*)))))))

;;; Dependents.

(defun %live-dependents (list)
  (remove-if-not #'tg:weak-pointer-value list))

(defun %set-dependents (n list)
  (setf (fluent-dependents n) list
        (fluent-dependent-count n) (length list)))

(defun %add-dependent (n dependent)
  (let ((wp (tg:make-weak-pointer dependent)))
    (sb-sys:without-interrupts
      (sb-thread:with-mutex ((fluent-lock n))
        (let ((list (cons wp (fluent-dependents n))))
          (if (> (1+ (fluent-dependent-count n)) (fluent-prune-mark n))
              (let ((live (%live-dependents list)))
                (%set-dependents n live)
                (setf (fluent-prune-mark n) (max 32 (* 2 (length live)))))
              (setf (fluent-dependents n) list
                    (fluent-dependent-count n) (1+ (fluent-dependent-count n)))))))))

(defun %remove-dependent (n dependent)
  (sb-sys:without-interrupts
    (sb-thread:with-mutex ((fluent-lock n))
      (%set-dependents n (remove-if (lambda (wp)
                                      (let ((d (tg:weak-pointer-value wp)))
                                        (or (null d) (eq d dependent))))
                                    (fluent-dependents n))))))

(defun %prune-dependents (n)
  (sb-sys:without-interrupts
    (sb-thread:with-mutex ((fluent-lock n))
      (%set-dependents n (%live-dependents (fluent-dependents n))))))

(defun fluent-callback-count (fluent)
  "The number of live derived fluents that FLUENT (or its base) keeps
recomputing, after pruning the ones the garbage collector has freed.  A
diagnostic: it stays bounded however many short-lived derived fluents are
made.  Any thread."
  (let ((n (fluent-notifier (%check-fluent fluent))))
    (%prune-dependents n)
    (fluent-dependent-count n)))

;;; Recomputation.

(defun %compute (d)
  "Apply D's function to the current source values.  Returns (values VALUE
NIL), or (values NIL CONDITION) when the function signalled."
  (let ((*in-callback* d))
    (handler-case
        (values (apply (derived-fluent-function d)
                       (mapcar #'%peek (derived-fluent-args d)))
                nil)
      (fluent-recursive-update (c) (values nil c))
      (serious-condition (c)
        (values nil (make-condition 'fluent-function-error :fluent d :original c))))))

(defun %recompute (d)
  "Recompute the derived fluent D and its network; the first condition met."
  (let ((problem nil) (changed nil))
    (sb-thread:with-mutex ((fluent-lock d))
      (multiple-value-bind (v c) (%compute d)
        (if c
            (setf problem c)
            (setf (fluent-value d) v
                  changed t)))
      (when changed (%notify-locked d)))
    (if (and changed (fluent-dependents d))
        (or (%propagate d) problem)
        problem)))

(defun %propagate (n)
  "Recompute every live dependent of N (interrupts are deferred by the
caller).  Returns the first condition met, or NIL."
  (let ((first nil) (dead nil))
    (dolist (wp (fluent-dependents n))
      (let ((d (tg:weak-pointer-value wp)))
        (if d
            (let ((c (%recompute d)))
              (when (and c (null first)) (setf first c)))
            (setf dead t))))
    (when dead (%prune-dependents n))
    first))

(defun %source-notifiers (d)
  (remove-duplicates
   (loop for a in (derived-fluent-args d) when (fluent-p a) collect (fluent-notifier a))))

(defun %observe (n)
  "Count one more observer of N; register N (and, first, its sources) when
it becomes observed.  Caller holds *NETWORK-LOCK* with interrupts deferred."
  (when (and (fluent-lazy n) (= 1 (incf (fluent-observers n))))
    (dolist (s (%source-notifiers n))
      (%observe s)
      (%add-dependent s n))
    (setf (fluent-registered n) t)
    ;; No write section is open (we hold the lock): bring the cache up to
    ;; date from the now registered, up-to-date sources.
    (sb-thread:with-mutex ((fluent-lock n))
      (multiple-value-bind (v c) (%compute n)
        (unless c (setf (fluent-value n) v))))))

(defun %unobserve (n)
  "Count one observer of N less; unregister N when none is left."
  (when (and (fluent-lazy n) (zerop (decf (fluent-observers n))))
    (setf (fluent-registered n) nil)
    (dolist (s (%source-notifiers n))
      (%remove-dependent s n)
      (%unobserve s))))

(defun %pin (n)
  "Observe N for good (consuming fluents need every pulse of their base)."
  (when (fluent-lazy n)
    (when *in-callback*
      (error 'fluent-recursive-update :fluent n :callback-of *in-callback*))
    (sb-sys:without-interrupts
      (sb-thread:with-mutex (*network-lock*)
        (%observe n)))))

(defun %make-derived (name function args)
  (let* ((function (if (functionp function)
                       function
                       (if (and (symbolp function) (fboundp function))
                           (fdefinition function)
                           (error 'invalid-argument :name 'function :value function
                                                    :expected "a function or fbound symbol"))))
         (d (%make-derived-fluent :name name :function function :args args
                                  :lazy t
                                  :lock (sb-thread:make-mutex :name "derived fluent")
                                  :queue (sb-thread:make-waitqueue :name "derived fluent"))))
    (setf (fluent-notifier d) d)
    ;; Unregistered: compute once, to report a failing function at once.
    (multiple-value-bind (v c) (%compute d)
      (when c (error c))
      (setf (fluent-value d) v))
    d))

(defun fl-funcall (function &rest args)
  "A derived fluent whose value is FUNCTION applied to the values of ARGS
(fluents stand for their current values, other objects for themselves).
While it is observed (a thread waits for it, a registered derived fluent
uses it, or PULSED/FL-VALUE-CHANGED was made on it) it is recomputed, in the
thread that changed a source, whenever any fluent among ARGS is set or
pulsed, and every recomputation pulses it; otherwise reading it computes it.
Either way a reader never sees it older than a source it has seen.
FUNCTION must be quick and must not set, pulse or wait for fluents
(FLUENT-RECURSIVE-UPDATE).  If it signals, FLUENT-FUNCTION-ERROR is signalled
at creation, by VALUE of an unobserved fluent, and for an observed one to
the setter of the source, the fluent keeping its old value.  Sources point
to it only weakly: it lives as long as its users keep it."
  (%make-derived (list 'fl-funcall (%function-label function)) function args))

(defun %function-label (function)
  (if (functionp function)
      (or (nth-value 2 (function-lambda-expression function)) 'function)
      function))

(defun fl-apply (function arg &rest more-args)
  "Like FL-FUNCALL, with the last argument a list spread as by APPLY."
  (let ((args (apply #'list* arg more-args)))
    (%make-derived (list 'fl-apply (%function-label function)) function args)))

(defmacro %define-fl-operator (name lisp-function doc)
  `(defun ,name (&rest args)
     ,doc
     (%make-derived (cons ',name (mapcar (lambda (a) (if (fluent-p a) (fluent-name a) a)) args))
                    ,lisp-function args)))

(%define-fl-operator fl< #'< "A derived fluent: (< ARGS…) over the values of ARGS.")
(%define-fl-operator fl> #'> "A derived fluent: (> ARGS…) over the values of ARGS.")
(%define-fl-operator fl<= #'<= "A derived fluent: (<= ARGS…) over the values of ARGS.")
(%define-fl-operator fl>= #'>= "A derived fluent: (>= ARGS…) over the values of ARGS.")
(%define-fl-operator fl= #'= "A derived fluent: (= ARGS…) over the values of ARGS.")
(%define-fl-operator fl-eq #'eq "A derived fluent: (EQ A B) over the values of ARGS.")
(%define-fl-operator fl-eql #'eql "A derived fluent: (EQL A B) over the values of ARGS.")
(%define-fl-operator fl+ #'+ "A derived fluent: (+ ARGS…) over the values of ARGS.")
(%define-fl-operator fl- #'- "A derived fluent: (- ARGS…) over the values of ARGS.")
(%define-fl-operator fl* #'* "A derived fluent: (* ARGS…) over the values of ARGS.")
(%define-fl-operator fl/ #'/ "A derived fluent: (/ ARGS…) over the values of ARGS.")
(%define-fl-operator fl-not #'not "A derived fluent: (NOT X) over the value of X.")
(%define-fl-operator fl-and (lambda (&rest xs)
                              (let ((last t))
                                (dolist (x xs last) (if x (setf last x) (return nil)))))
  "A derived fluent: like AND over the values of ARGS (the last value when all
are true, else NIL).")
(%define-fl-operator fl-or (lambda (&rest xs) (dolist (x xs nil) (when x (return x))))
  "A derived fluent: like OR over the values of ARGS (the first true value).")
