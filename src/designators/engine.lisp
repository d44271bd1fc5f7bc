;;;; The solver: predicates and fact groups, the goal (continuation) stack,
;;;; the choice-point stack, and lazy solution streams.
;;;;
;;;; Execution never recurses in Lisp per goal: the pending goals are a
;;;; linked list of CONT nodes (heap), alternatives are CHOICE structures on
;;;; an explicit stack, bindings are undone from the trail.  A cut pops the
;;;; choice stack down to the height recorded when its clause was entered.
;;;; First-argument indexing skips clauses that cannot match and, when only
;;;; one can, pushes no choice point at all (so a deterministic recursion over
;;;; a 10k list stays linear and keeps no choice points).

(in-package #:assembly.prolog)

(defvar *occurs-check* nil
  "When true, PROLOG queries started afterwards refuse bindings that would
make a cyclic term.  Read once when a query starts.")

;;; Predicates.

(defstruct (pred (:constructor make-pred (name)))
  name
  (kind nil)            ; NIL (undefined) :clauses :builtin :handler
  (clauses '())         ; list of CLAUSE, all groups, in definition order
  (groups '())          ; alist group-name → list of CLAUSE
  (declared '())        ; groups that declare this predicate
  (function nil))       ; builtin: (m args barrier cont) → cont | +fail+;
                        ; handler: args… → solution source

(defvar *predicates* (make-hash-table :test 'eq :synchronized t))
(defvar *definition-lock* (bt:make-recursive-lock "prolog definitions"))

(defun find-pred (name)
  (or (gethash name *predicates*)
      (setf (gethash name *predicates*) (make-pred name))))

(defun predicate-defined-p (name)
  "True when NAME names a built-in, a handler, or a predicate some fact group
declares or defines clauses for."
  (let ((p (gethash name *predicates*)))
    (and p (pred-kind p) t)))

(defstruct (clause (:constructor make-clause (head body nvars key-kind key source)))
  head                  ; template of the argument list
  body                  ; list of GTMPL
  (nvars 0 :type fixnum)
  (key-kind 0 :type fixnum)   ; 0 any, 1 cons, 2 atom (KEY)
  key
  source)

(defstruct (gtmpl (:constructor make-gtmpl (pred args))) pred args)

(defun %malformed (clause reason)
  (error 'malformed-clause :clause clause :term clause :reason reason))

(defun normalize-goal (goal clause)
  (cond ((variable-symbol-p goal) (list 'call goal))
        ((and (symbolp goal) goal (not (eq goal t))) (list goal))
        ((and (consp goal) (symbolp (car goal)) (car goal)
              (not (variable-symbol-p (car goal))))
         (unless (null (cdr (last goal)))
           (%malformed clause (format nil "goal ~S is not a proper list" goal)))
         goal)
        (t (%malformed clause (format nil "goal ~S is neither a symbol nor a list starting with a predicate symbol" goal)))))

(defun compile-clause (clause)
  "Compile the user clause (<- HEAD GOAL…) into a CLAUSE; returns it and the
predicate symbol.  Signals MALFORMED-CLAUSE."
  (unless (and (consp clause) (eq (car clause) '<-) (consp (cdr clause))
               (null (cdr (last clause))))
    (%malformed clause "a clause is (<- HEAD GOAL…)"))
  (let* ((head (second clause))
         (head (if (and (symbolp head) head (not (variable-symbol-p head)))
                   (list head) head)))
    (unless (and (consp head) (symbolp (car head)) (car head)
                 (not (variable-symbol-p (car head))) (null (cdr (last head))))
      (%malformed clause "the head must be a symbol or a proper list starting with a non-variable symbol"))
    (let* ((table (cons '() 0))
           (args (compile-term (cdr head) table))
           (body (mapcar (lambda (g)
                           (let ((g (normalize-goal g clause)))
                             (make-gtmpl (find-pred (car g))
                                         (compile-term (cdr g) table))))
                         (cddr clause)))
           (first (and (consp (cdr head)) (second head))))
      (multiple-value-bind (kind key)
          (cond ((null (cdr head)) (values 0 nil))
                ((variable-symbol-p first) (values 0 nil))
                ((consp first) (values 1 nil))
                (t (values 2 first)))
        (values (make-clause args body (cdr table) kind key clause)
                (car head))))))

(defun %recompute-clauses (pred)
  (setf (pred-clauses pred)
        (loop for (nil . clauses) in (pred-groups pred) append clauses))
  (when (member (pred-kind pred) '(nil :clauses))
    (setf (pred-kind pred)
          (if (or (pred-groups pred) (pred-declared pred)) :clauses nil))))

(defvar *fact-groups* (make-hash-table :test 'eq)
  "Group name → list of predicate symbols the group touched.")

(defun %define-fact-group (name declared clauses)
  ;; Compile everything first, so a malformed clause changes nothing.  A
  ;; redefined group keeps its place among the groups of each predicate.
  (let ((compiled (mapcar (lambda (c) (multiple-value-list (compile-clause c))) clauses))
        (by-pred '()))
    (dolist (c compiled)
      (let ((entry (assoc (second c) by-pred)))
        (if entry (push (first c) (cdr entry)) (push (list (second c) (first c)) by-pred))))
    (bt:with-recursive-lock-held (*definition-lock*)
      (loop for (p) in by-pred
            for pred = (find-pred p)
            when (member (pred-kind pred) '(:builtin :handler))
              do (error 'prolog-error :term p
                                      :reason (format nil "~S is a ~(~A~) and cannot get clauses"
                                                      p (pred-kind pred))))
      (let ((touched (union (gethash name *fact-groups*)
                            (mapcar #'find-pred (append declared (mapcar #'car by-pred))))))
        (dolist (pred touched)
          (let ((new (reverse (cdr (assoc (pred-name pred) by-pred))))
                (entry (assoc name (pred-groups pred))))
            (cond ((and entry new) (setf (cdr entry) new))
                  (entry (setf (pred-groups pred) (remove entry (pred-groups pred))))
                  (new (setf (pred-groups pred)
                             (append (pred-groups pred) (list (cons name new))))))
            (if (member (pred-name pred) declared)
                (pushnew name (pred-declared pred))
                (setf (pred-declared pred) (remove name (pred-declared pred))))
            (%recompute-clauses pred)))
        (setf (gethash name *fact-groups*)
              (remove-if-not (lambda (p) (or (assoc name (pred-groups p))
                                             (member name (pred-declared p))))
                             touched))
        name))))

(defun remove-fact-group (name)
  "Remove every clause and declaration the fact group NAME contributed.
Returns true when the group existed."
  (bt:with-recursive-lock-held (*definition-lock*)
    (let ((touched (gethash name *fact-groups*)))
      (dolist (p touched)
        (setf (pred-groups p) (remove name (pred-groups p) :key #'car)
              (pred-declared p) (remove name (pred-declared p)))
        (%recompute-clauses p))
      (remhash name *fact-groups*))))

(defmacro def-fact-group (name (&rest predicates) &body clauses)
  "Define (or redefine) the fact group NAME: CLAUSES are (<- HEAD GOAL…)
forms, facts have no goals.  PREDICATES lists predicates the group declares
even when it has no clause for them (calling them then fails instead of
signalling UNKNOWN-PREDICATE).  Re-evaluating the form replaces the group's
clauses; clauses other groups add to the same predicates stay.  Signals
MALFORMED-CLAUSE (naming the clause) when a clause is malformed.  Safe from
any thread; running queries keep the clauses they started with."
  `(%define-fact-group ',name ',predicates ',clauses))

(defun %define-builtin (name function)
  (bt:with-recursive-lock-held (*definition-lock*)
    (let ((p (find-pred name)))
      (setf (pred-kind p) :builtin (pred-function p) function)
      name)))

(defmacro define-builtin (name (m args barrier cont) &body body)
  `(%define-builtin ',name (lambda (,m ,args ,barrier ,cont)
                             (declare (ignorable ,m ,args ,barrier ,cont))
                             ,@body)))

(defun %define-handler (name arity function)
  (bt:with-recursive-lock-held (*definition-lock*)
    (let ((p (find-pred name)))
      (when (pred-groups p)
        (error 'prolog-error :term name :reason "a predicate with clauses cannot become a handler"))
      (setf (pred-kind p) :handler
            (pred-function p) (cons arity function))
      name)))

(defmacro def-prolog-handler (name (&rest args) &body body)
  "Define the predicate NAME of (length ARGS) arguments computed in Lisp.
When a goal (NAME a1 … an) runs, BODY runs with ARGS bound to the goal's
arguments, resolved as far as they are bound (UNBOUND-VAR-P tells an unbound
variable).  BODY returns the solutions: a list, a lazy list, or a function of
no arguments returning (values TUPLE T) or (values NIL NIL) at the end; each
TUPLE is a list of n values unified with the arguments in turn.  Lazy lists
and functions are consumed only as far as the query backtracks into them."
  (let ((doc (when (and (stringp (first body)) (rest body)) (list (first body)))))
    `(%define-handler ',name ,(length args)
                      (lambda ,args ,@doc (declare (ignorable ,@args))
                        ,@(if doc (rest body) body)))))

;;; Continuations and choice points.

(defstruct (cont (:constructor make-cont (goals frame barrier next)))
  goals                 ; GTMPL list (FRAME non-NIL) or runtime goal terms
  frame
  (barrier 0 :type fixnum)
  next)

(defconstant +fail+ '+fail+)

(defstruct (choice (:constructor make-choice (kind trail cont a b c)))
  kind (trail 0 :type fixnum) cont a b c)

(declaim (inline push-choice))
(defun push-choice (m kind trail cont a b c)
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (let ((sp (machine-sp m)))
    (when (= sp (length (machine-stack m)))
      (setf (machine-stack m) (%grow (machine-stack m))))
    (setf (svref (machine-stack m) sp) (make-choice kind trail cont a b c)
          (machine-sp m) (1+ sp))))

(defun cut-to (m height)
  (declare (type machine m) (type fixnum height) (optimize (speed 3) (safety 0)))
  (let ((stack (machine-stack m)))
    (loop for i of-type fixnum from height below (machine-sp m)
          do (setf (svref stack i) nil))
    (when (< height (machine-sp m)) (setf (machine-sp m) height))))

;;; Calling predicates.

(declaim (inline clause-may-match))
(defun clause-may-match (clause a1)
  (case (clause-key-kind clause)
    (0 t)
    (1 (or (consp a1) (pvar-p a1)))
    (t (or (pvar-p a1) (and (atom a1) (atom-equal a1 (clause-key clause)))))))

(defun next-matching (clauses a1)
  (declare (optimize (speed 3) (safety 0)))
  (loop for tail on clauses
        when (clause-may-match (car tail) a1) return tail))

(defvar +no-argument+ (make-pvar)
  "Stands for the missing first argument of a 0-ary goal: never bound.")

(defun try-clauses (m pred args clauses cont)
  "Try CLAUSES for the goal (PRED . ARGS), leaving a choice point when a later
clause may match too."
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (let* ((a1 (if (consp args) (deref (car args)) +no-argument+))
         (tp (machine-tp m))
         (barrier (machine-sp m))
         (clauses (next-matching clauses a1)))
    (declare (type fixnum tp barrier))
    (loop
      (when (null clauses) (return +fail+))
      (let* ((clause (car clauses))
             (rest (next-matching (cdr clauses) a1))
             (frame (make-array (clause-nvars clause) :initial-element +unbound+)))
        (declare (type clause clause))
        (cond ((unify-head (clause-head clause) args frame m)
               ;; The choice point restores the trail to before the head unified.
               (when rest (push-choice m :clauses tp cont pred args rest))
               (return (if (clause-body clause)
                           (make-cont (clause-body clause) frame barrier cont)
                           cont)))
              (t (undo-trail m tp)
                 (setf clauses rest)))))))

(defun goal-pred (goal)
  "The PRED and argument list of the runtime goal term GOAL."
  (let ((g (deref goal)))
    (cond ((pvar-p g)
           (error 'prolog-error :term goal :reason "a goal is an unbound variable"))
          ((and (symbolp g) g) (values (find-pred g) '()))
          ((and (consp g) (symbolp (deref (car g))))
           (values (find-pred (deref (car g)))
                   (let ((args (deref (cdr g))))
                     (if (listp args)
                         (loop for tail = args then (deref (cdr tail))
                               while (consp tail) collect (car tail))
                         (error 'prolog-error :term goal :reason "improper goal")))))
          (t (error 'prolog-error :term (resolve goal) :reason "not a callable goal")))))

(defun call-pred (m pred args barrier cont)
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (case (pred-kind pred)
    (:clauses (try-clauses m pred args (pred-clauses pred) cont))
    (:builtin (funcall (the function (pred-function pred)) m args barrier cont))
    (:handler (call-handler m pred args cont))
    (t (error 'unknown-predicate :name (pred-name pred) :arity (length args)
                                 :term (resolve (cons (pred-name pred) args))))))

(defun call-handler (m pred args cont)
  (destructuring-bind (arity . function) (pred-function pred)
    (unless (= arity (length args))
      (error 'prolog-error :term (resolve (cons (pred-name pred) args))
                           :reason (format nil "handler ~S takes ~D arguments"
                                           (pred-name pred) arity)))
    (next-from-source m (apply function (mapcar #'resolve-keeping-vars args)) args cont)))

(defun resolve-keeping-vars (term)
  (resolve term #'identity))

(defun next-from-source (m source targets cont)
  "Take the next tuple from SOURCE (list, lazy list or generator function),
leave a choice point for the rest, unify the tuple with TARGETS."
  (let (tuple rest)
    (cond ((functionp source)
           (multiple-value-bind (value found) (funcall source)
             (unless found (return-from next-from-source +fail+))
             (setf tuple value rest source)))
          ((null source) (return-from next-from-source +fail+))
          ((lazy-list-p source)
           ;; Keep the cell itself: its rest is forced only on backtracking.
           (setf tuple (lazy-car source) rest (list :after source)))
          ((consp source) (setf tuple (car source) rest (cdr source)))
          (t (error 'prolog-error :term source :reason "a handler returned neither a list nor a generator")))
    (when rest (push-choice m :source (machine-tp m) cont rest targets nil))
    (if (unify targets tuple m) cont +fail+)))

(defun resume (m ch)
  "Continue from the choice point CH (already popped, trail restored)."
  (declare (type machine m) (type choice ch))
  (let ((cont (choice-cont ch)))
    (ecase (choice-kind ch)
      (:clauses (try-clauses m (choice-a ch) (choice-b ch) (choice-c ch) cont))
      (:goals (let ((goals (choice-a ch)) (barrier (choice-b ch)))
                (when (cdr goals)
                  (push-choice m :goals (machine-tp m) cont (cdr goals) barrier nil))
                (make-cont (list (car goals)) nil barrier cont)))
      (:succeed cont)
      (:findall (if (unify (choice-b ch) (reverse (choice-c ch)) m) cont +fail+))
      (:source (let ((rest (choice-a ch)))
                 (next-from-source m (if (and (consp rest) (eq (car rest) :after)
                                              (lazy-list-p (second rest)) (null (cddr rest)))
                                         (lazy-cdr (second rest))
                                         rest)
                                   (choice-b ch) cont)))
      (:stop +fail+))))

(defun backtrack (m)
  "Pop choice points until one yields a continuation; +FAIL+ when none is left."
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (loop
    (let ((sp (machine-sp m)))
      (when (zerop sp)
        (undo-trail m 0)
        (return +fail+))
      (let ((ch (svref (machine-stack m) (1- sp))))
        (setf (svref (machine-stack m) (1- sp)) nil
              (machine-sp m) (1- sp))
        (undo-trail m (choice-trail ch))
        (let ((c (resume m ch)))
          (unless (eq c +fail+) (return c)))))))

(defun run (m cont)
  "Run from CONT until the goal list is empty (returns T, a solution) or no
alternative is left (returns NIL)."
  (declare (type machine m) (optimize (speed 3) (safety 0)))
  (loop
    (when (eq cont +fail+)
      (setf cont (backtrack m))
      (when (eq cont +fail+)
        (setf (machine-state m) :exhausted)
        (return nil)))
    (when (null cont)
      (setf (machine-state m) :solution)
      (return t))
    (let* ((c cont) (goals (cont-goals c)) (frame (cont-frame c))
           (barrier (cont-barrier c))
           (next (if (cdr goals)
                     (make-cont (cdr goals) frame barrier (cont-next c))
                     (cont-next c))))
      (declare (type cont c) (type fixnum barrier))
      (if frame
          (let ((g (car goals)))
            (declare (type gtmpl g))
            (setf cont (call-pred m (gtmpl-pred g) (instantiate (gtmpl-args g) frame)
                                  barrier next)))
          (multiple-value-bind (pred args) (goal-pred (car goals))
            (setf cont (call-pred m pred args barrier next)))))))

;;; Lazy lists.

(defstruct (lazy-cons (:constructor %lazy-cons (car thunk)))
  car (thunk nil) (cdr nil) (lock nil))

(defun lazy-list-p (x)
  "True when X is a lazy list cell (as PROLOG and LAZY-MAPCAR return)."
  (lazy-cons-p x))

(defun make-lazy-list (first rest-thunk)
  "A lazy list whose first element is FIRST and whose rest is computed, once,
by calling REST-THUNK (returning a lazy list, a list, or NIL) when LAZY-CDR
first asks for it."
  (%lazy-cons first rest-thunk))

(defun lazy-car (list)
  "The first element of the lazy (or ordinary) LIST."
  (if (lazy-cons-p list) (lazy-cons-car list) (car list)))

(defun lazy-cdr (list)
  "The rest of the lazy (or ordinary) LIST, computing it on first use (only
that much work).  Forcing one lazy list from two threads at once is not
supported."
  (if (lazy-cons-p list)
      (let ((thunk (lazy-cons-thunk list)))
        (when thunk
          (setf (lazy-cons-cdr list) (funcall thunk)
                (lazy-cons-thunk list) nil))
        (lazy-cons-cdr list))
      (cdr list)))

(defun force-ll (list)
  "All elements of the lazy LIST as an ordinary list (never returns for an
infinite one)."
  (loop for l = list then (lazy-cdr l) while l collect (lazy-car l)))

(defun lazy-take (n list)
  "The first N elements (or fewer) of the lazy LIST as an ordinary list."
  (loop repeat n for l = list then (lazy-cdr l) while l collect (lazy-car l)))

(defun lazy-nth (n list)
  "The Nth (from 0) element of the lazy LIST, or NIL; second value true when
it exists."
  (loop for l = list then (lazy-cdr l) repeat n while l
        finally (return (if l (values (lazy-car l) t) (values nil nil)))))

(defun lazy-mapcar (function list)
  "A lazy list of FUNCTION applied to each element of the lazy LIST, computed
as it is consumed."
  (when list
    (make-lazy-list (funcall function (lazy-car list))
                    (lambda () (lazy-mapcar function (lazy-cdr list))))))

(defun lazy-list-from-function (function)
  "A lazy list of the values FUNCTION returns, called until its second value
is NIL: FUNCTION returns (values ELEMENT T) or (values NIL NIL)."
  (multiple-value-bind (x found) (funcall function)
    (when found
      (make-lazy-list x (lambda () (lazy-list-from-function function))))))

;;; Queries.

(defun %bindings (names)
  (loop for (name . var) in names
        for value = (deref var)
        unless (pvar-p value)
          collect (cons name (resolve value))))

(defun %solutions (m cont names)
  (when (run m cont)
    (make-lazy-list (%bindings names)
                    (lambda ()
                      (if (eq (machine-state m) :exhausted)
                          nil
                          (%solutions m +fail+ names))))))

(defun prolog (query &optional bindings)
  "Prove QUERY (a goal term with ?variables) and return a lazy list of its
solutions, NIL when there is none.  Each solution is a bindings alist
((?VAR . VALUE) …) of the query's variables (and those of BINDINGS) that are
bound; values are fully substituted.  BINDINGS pre-binds variables.  The
first solution is computed now, each further one only when LAZY-CDR asks
for it, so infinite solution spaces are fine.  Signals UNKNOWN-PREDICATE
when a goal calls an undefined predicate.  A stream belongs to one thread at
a time."
  (let* ((table (cons '() nil))
         (m (%make-machine :occurs-check *occurs-check*)))
    (loop for (name . value) in bindings
          when (variable-symbol-p name)
            do (let ((v (make-pvar name)))
                 (push (cons name v) (car table))
                 (setf (pvar-value v) (term->runtime value table))))
    (let ((goal (term->runtime query table)))
      (%solutions m (make-cont (list goal) nil 0 nil) (reverse (car table))))))

(defun var-value (var bindings)
  "The value of VAR in the bindings alist BINDINGS (substituted as far as
BINDINGS allows), or VAR itself when unbound."
  (let ((entry (assoc var bindings)))
    (if entry (substitute-vars (cdr entry) bindings) var)))

(defun substitute-vars (term bindings)
  "TERM with each ?variable that BINDINGS binds replaced by its value."
  (cond ((variable-symbol-p term)
         (let ((entry (assoc term bindings)))
           (if (and entry (not (eq (cdr entry) term)))
               (substitute-vars (cdr entry) bindings)
               term)))
        ((consp term)
         (let ((a (substitute-vars (car term) bindings))
               (d (substitute-vars (cdr term) bindings)))
           (if (and (eq a (car term)) (eq d (cdr term))) term (cons a d))))
        (t term)))

(defun clear-solutions (stream)
  "Drop the solver state of the lazy solution STREAM so its memory can be
reclaimed; later LAZY-CDRs of it return NIL."
  (loop for l = stream then (lazy-cons-cdr l)
        while (lazy-cons-p l)
        do (when (lazy-cons-thunk l) (setf (lazy-cons-thunk l) nil)))
  nil)
