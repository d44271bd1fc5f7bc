;;;; Fluent networks: derived fluents computed from other fluents.
;;;;
;;;; A derived fluent holds its sources strongly; each source holds only a
;;;; weak pointer to it (trivial-garbage), so a derived fluent lives exactly
;;;; as long as somebody uses it.  When a source changes, the changing thread
;;;; recomputes every live dependent under the dependent's own lock (so a
;;;; recomputation is atomic and the last one always sees the newest source
;;;; values), wakes its waiters and goes on down the network.  Dead weak
;;;; pointers are pruned when met and when the list outgrows twice its live
;;;; size, so a long-lived sensor fluent does not accumulate callbacks.

(in-package #:assembly.fluents)

(defstruct (derived-fluent (:include fluent)
                           (:constructor %make-derived-fluent)
                           (:copier nil))
  (function nil :type function)
  (args '() :type list))

(defmethod value ((d derived-fluent)) (%consistent-read d))

(defgeneric %peek (x)
  (:documentation "The value of X as a source of a derived fluent: without
consuming anything; non-fluents stand for themselves.")
  (:method (x) x)
  (:method ((f fluent)) (fluent-value f)))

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

(defun %make-derived (name function args)
  (let* ((function (if (functionp function)
                       function
                       (if (and (symbolp function) (fboundp function))
                           (fdefinition function)
                           (error 'invalid-argument :name 'function :value function
                                                    :expected "a function or fbound symbol"))))
         (d (%make-derived-fluent :name name :function function :args args
                                  :lock (sb-thread:make-mutex :name "derived fluent")
                                  :queue (sb-thread:make-waitqueue :name "derived fluent")))
         (sources (remove-duplicates
                   (loop for a in args when (fluent-p a) collect (fluent-notifier a)))))
    (setf (fluent-notifier d) d)
    ;; Register first, then compute under D's lock: a source change racing
    ;; with the creation recomputes D after this initial value.
    (dolist (s sources) (%add-dependent s d))
    (let ((problem nil))
      (sb-sys:without-interrupts
        (sb-thread:with-mutex ((fluent-lock d))
          (multiple-value-bind (v c) (%compute d)
            (if c (setf problem c) (setf (fluent-value d) v)))))
      (when problem
        (dolist (s sources) (%remove-dependent s d))
        (error problem)))
    d))

(defun fl-funcall (function &rest args)
  "A derived fluent whose value is FUNCTION applied to the values of ARGS
(fluents stand for their current values, other objects for themselves).  It
is recomputed, in the thread that changed a source, whenever any fluent
among ARGS is set or pulsed, and every recomputation pulses it.  FUNCTION
must be quick and must not set fluents (FLUENT-RECURSIVE-UPDATE); if it
signals, FL-FUNCALL signals FLUENT-FUNCTION-ERROR at creation, and later the
setter receives it while the derived fluent keeps its old value.  The
result is kept alive only by its users: sources point to it weakly."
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
