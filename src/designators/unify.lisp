;;;; Terms, runtime variables, the binding trail and unification.
;;;;
;;;; A query or clause is written with ?symbols.  At run time variables are
;;;; PVAR structures bound destructively; every binding is recorded on the
;;;; machine's trail so backtracking can undo it.  Clauses are compiled once,
;;;; at definition time, into templates whose variables are frame indices
;;;; (TVAR); a clause use allocates one frame vector -- the renaming -- and
;;;; instantiates only what unification actually needs.

(in-package #:assembly.prolog)

;;; Conditions.

(define-condition prolog-error (assembly-error)
  ((term :initarg :term :initform nil :reader prolog-error-term)
   (reason :initarg :reason :initform nil :reader prolog-error-reason))
  (:report (lambda (c s)
             (format s "Prolog error~@[: ~A~]~@[ in ~S~]"
                     (prolog-error-reason c) (prolog-error-term c))))
  (:documentation "Misuse of the Prolog engine: TERM is the offending goal or
clause, REASON says what is wrong."))

(define-condition unknown-predicate (prolog-error)
  ((name :initarg :name :reader unknown-predicate-name)
   (arity :initarg :arity :initform nil :reader unknown-predicate-arity))
  (:report (lambda (c s)
             (format s "Unknown Prolog predicate ~S~@[/~D~] called in ~S"
                     (unknown-predicate-name c) (unknown-predicate-arity c)
                     (prolog-error-term c))))
  (:documentation "A goal called a predicate no fact group, handler or
built-in defines.  NAME is the predicate symbol, TERM the goal."))

(define-condition malformed-clause (prolog-error)
  ((clause :initarg :clause :reader malformed-clause-clause))
  (:report (lambda (c s)
             (format s "Malformed Prolog clause ~S: ~A"
                     (malformed-clause-clause c) (prolog-error-reason c))))
  (:documentation "A clause handed to DEF-FACT-GROUP is not of the form
(<- HEAD GOAL…) with a non-variable compound or symbol HEAD.  Signalled when
the group is defined."))

;;; Variables.

(declaim (inline variable-symbol-p))
(defun variable-symbol-p (x)
  "True when X is a symbol whose name starts with ?, i.e. a Prolog variable
in a query or clause (?_ is the anonymous variable)."
  (and (symbolp x) x (not (eq x t))
       (let ((n (symbol-name x)))
         (and (plusp (length n)) (char= (char n 0) #\?)))))

(defun anonymous-symbol-p (x)
  (and (symbolp x) (string= (symbol-name x) "?_")))

(defconstant +unbound+ '+unbound+)

(defstruct (pvar (:constructor make-pvar (&optional name)))
  (value +unbound+)
  (name nil))

(defmethod print-object ((v pvar) s)
  (if (eq (pvar-value v) +unbound+)
      (format s "#<?~A>" (or (pvar-name v) "_"))
      (format s "#<?~A=~S>" (or (pvar-name v) "_") (pvar-value v))))

(declaim (inline deref))
(defun deref (x)
  (loop while (and (pvar-p x) (not (eq (pvar-value x) +unbound+)))
        do (setf x (pvar-value x)))
  x)

(declaim (inline unbound-var-p))
(defun unbound-var-p (x)
  "True when X (a term a handler or LISP-FUN received) is a variable that is
still unbound."
  (let ((x (deref x))) (pvar-p x)))

;;; The machine state unification needs: the trail.

(defstruct (machine (:constructor %make-machine))
  (trail (make-array 64) :type simple-vector)
  (tp 0 :type fixnum)
  (stack (make-array 32) :type simple-vector)
  (sp 0 :type fixnum)
  (cont nil)
  (occurs-check nil)
  (state :fresh))

(defun %grow (vector)
  (let ((new (make-array (* 2 (length vector)))))
    (replace new vector)
    new))

(declaim (inline bind))
(defun bind (var value m)
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (setf (pvar-value var) value)
  (let ((tp (machine-tp m)))
    (when (= tp (length (machine-trail m)))
      (setf (machine-trail m) (%grow (machine-trail m))))
    (setf (svref (machine-trail m) tp) var
          (machine-tp m) (1+ tp)))
  t)

(defun undo-trail (m height)
  (declare (type machine m) (type fixnum height) (optimize (speed 3) (safety 0)))
  (let ((trail (machine-trail m)))
    (loop for i of-type fixnum from (1- (machine-tp m)) downto height
          do (setf (pvar-value (svref trail i)) +unbound+
                   (svref trail i) nil))
    (setf (machine-tp m) height)))

(defun occurs-p (var term)
  (loop
    (setf term (deref term))
    (cond ((eq var term) (return t))
          ((consp term) (when (occurs-p var (car term)) (return t))
                        (setf term (cdr term)))
          (t (return nil)))))

(declaim (inline bind-checked))
(defun bind-checked (var value m)
  (if (and (machine-occurs-check m) (occurs-p var value))
      nil
      (bind var value m)))

(declaim (inline atom-equal))
(defun atom-equal (a b)
  (or (eql a b) (and (stringp a) (stringp b) (string= a b))))

(defun unify (a b m)
  "Unify the runtime terms A and B, trailing bindings on M."
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (loop
    (setf a (deref a) b (deref b))
    (cond ((eq a b) (return t))
          ((pvar-p a) (return (bind-checked a b m)))
          ((pvar-p b) (return (bind-checked b a m)))
          ((consp a)
           (unless (and (consp b) (unify (car a) (car b) m)) (return nil))
           (setf a (cdr a) b (cdr b)))
          (t (return (atom-equal a b))))))

;;; Templates: the compiled form of clause terms.

(defstruct (tvar (:constructor make-tvar (index name)))
  (index 0 :type fixnum) (name nil))
(defstruct (void (:constructor make-void ())))
(defstruct (gterm (:constructor make-gterm (value))) value)

(defun ground-template-p (term)
  (loop
    (cond ((variable-symbol-p term) (return nil))
          ((consp term) (unless (ground-template-p (car term)) (return nil))
                        (setf term (cdr term)))
          (t (return t)))))

(defun compile-term (term table)
  "Template for TERM; TABLE is a cons whose CAR is an alist name → TVAR and
CDR the next free index."
  (cond ((anonymous-symbol-p term) (make-void))
        ((variable-symbol-p term)
         (or (cdr (assoc term (car table)))
             (let ((tv (make-tvar (cdr table) term)))
               (push (cons term tv) (car table))
               (incf (cdr table))
               tv)))
        ((and (consp term) (ground-template-p term)) (make-gterm term))
        ((consp term) (cons (compile-term (car term) table)
                            (compile-term (cdr term) table)))
        (t term)))

(defun instantiate (tmpl frame)
  (declare (type simple-vector frame) (optimize (speed 3) (safety 0)))
  (typecase tmpl
    (tvar (let* ((i (tvar-index tmpl)) (v (svref frame i)))
            (if (eq v +unbound+)
                (setf (svref frame i) (make-pvar (tvar-name tmpl)))
                v)))
    (void (make-pvar))
    (gterm (gterm-value tmpl))
    (cons (cons (instantiate (car tmpl) frame) (instantiate (cdr tmpl) frame)))
    (t tmpl)))

(defun unify-head (tmpl term frame m)
  "Unify the template TMPL (under FRAME) with the runtime TERM."
  (declare (type simple-vector frame) (type machine m)
           (optimize (speed 3) (safety 0)))
  (loop
    (typecase tmpl
      (tvar (let* ((i (tvar-index tmpl)) (v (svref frame i)))
              (return (if (eq v +unbound+)
                          (progn (setf (svref frame i) term) t)
                          (unify v term m)))))
      (void (return t))
      (gterm (return (unify (gterm-value tmpl) term m)))
      (cons (setf term (deref term))
            (cond ((consp term)
                   (unless (unify-head (car tmpl) (car term) frame m) (return nil))
                   (setf tmpl (cdr tmpl) term (cdr term)))
                  ((pvar-p term)
                   (return (bind-checked term (instantiate tmpl frame) m)))
                  (t (return nil))))
      (t (let ((term (deref term)))
           (return (if (pvar-p term)
                       (bind term tmpl m)
                       (atom-equal tmpl term))))))))

;;; From user data to runtime terms and back.

(defun term->runtime (term table)
  "Replace the ?symbols of TERM by PVARs; TABLE is a cons whose CAR is an
alist symbol → PVAR shared across calls."
  (cond ((anonymous-symbol-p term) (make-pvar))
        ((variable-symbol-p term)
         (or (cdr (assoc term (car table)))
             (let ((v (make-pvar term)))
               (push (cons term v) (car table))
               v)))
        ((consp term)
         (if (ground-template-p term)
             term
             (cons (term->runtime (car term) table) (term->runtime (cdr term) table))))
        (t term)))

(defun resolve (term &optional (unbound #'%unbound-symbol))
  "A copy of the runtime TERM with every bound variable replaced by its value;
an unbound variable V becomes (funcall UNBOUND V).  Iterative along list
spines, so 10k-element lists are fine."
  (let ((term (deref term)))
    (cond ((pvar-p term) (funcall unbound term))
          ((consp term)
           (let* ((head (cons (resolve (car term) unbound) nil))
                  (tail head)
                  (rest (deref (cdr term))))
             (loop while (consp rest)
                   do (let ((cell (cons (resolve (car rest) unbound) nil)))
                        (setf (cdr tail) cell tail cell rest (deref (cdr rest)))))
             (setf (cdr tail) (if (pvar-p rest) (funcall unbound rest) rest))
             head))
          (t term))))

(defun %unbound-symbol (v)
  (or (pvar-name v)
      (setf (pvar-name v) (make-symbol (format nil "?_G~D" (incf *gensym-counter*))))))

(defun copy-runtime (term)
  "A copy of the runtime TERM with fresh variables for its unbound ones (what
FINDALL collects)."
  (let ((renaming '()))
    (resolve term (lambda (v)
                    (or (cdr (assoc v renaming))
                        (let ((new (make-pvar (pvar-name v))))
                          (push (cons v new) renaming)
                          new))))))

(defun identical-p (a b)
  "Structural identity of runtime terms without binding (Prolog ==)."
  (loop
    (setf a (deref a) b (deref b))
    (cond ((eq a b) (return t))
          ((and (consp a) (consp b))
           (unless (identical-p (car a) (car b)) (return nil))
           (setf a (cdr a) b (cdr b)))
          ((or (pvar-p a) (pvar-p b) (consp a) (consp b)) (return nil))
          (t (return (atom-equal a b))))))

(defun ground-p (term)
  (loop
    (setf term (deref term))
    (cond ((pvar-p term) (return nil))
          ((consp term) (unless (ground-p (car term)) (return nil))
                        (setf term (cdr term)))
          (t (return t)))))

(defun term-variables (term &optional acc)
  "The distinct unbound variables of the runtime TERM, first occurrence first."
  (let ((acc (reverse acc)))
    (labels ((walk (x)
               (loop
                 (setf x (deref x))
                 (cond ((pvar-p x) (pushnew x acc) (return))
                       ((consp x) (walk (car x)) (setf x (cdr x)))
                       (t (return))))))
      (walk term))
    (nreverse acc)))

(defun term-order (x)
  (cond ((pvar-p x) 0) ((realp x) 1) ((symbolp x) 2) ((stringp x) 3)
        ((consp x) 5) (t 4)))

(defun term< (a b)
  "Standard order of resolved terms: variables < numbers < symbols < strings
< other objects < lists; lists compare element by element."
  (let ((a (deref a)) (b (deref b)))
    (let ((oa (term-order a)) (ob (term-order b)))
      (if (/= oa ob)
          (< oa ob)
          (case oa
            (1 (< a b))
            (2 (string< (symbol-name a) (symbol-name b)))
            (3 (string< a b))
            (5 (cond ((term< (car a) (car b)) t)
                     ((term< (car b) (car a)) nil)
                     (t (term< (cdr a) (cdr b)))))
            (t nil))))))
