;;;; Built-in predicates.  Control constructs manipulate the machine directly
;;;; (continuations and choice points), so none of them recurses in Lisp per
;;;; goal; BAGOF/SETOF run a nested machine over their goal.

(in-package #:assembly.prolog)

(define-builtin true (m args barrier cont) cont)

(define-builtin fail (m args barrier cont) +fail+)

(define-builtin ! (m args barrier cont)
  (cut-to m barrier)
  cont)

(define-builtin = (m args barrier cont)
  (if (unify (first args) (second args) m) cont +fail+))

(define-builtin == (m args barrier cont)
  (if (identical-p (first args) (second args)) cont +fail+))

(define-builtin and (m args barrier cont)
  ;; Cut inside AND is transparent: it cuts the enclosing clause.
  (if args (make-cont args nil barrier cont) cont))

(define-builtin or (m args barrier cont)
  ;; Cut inside an alternative cuts the enclosing clause too.
  (cond ((null args) +fail+)
        (t (when (cdr args)
             (push-choice m :goals (machine-tp m) cont (cdr args) barrier nil))
           (make-cont (list (car args)) nil barrier cont))))

(define-builtin call (m args barrier cont)
  ;; (call G EXTRA…): G with EXTRA appended to its arguments; cut inside G
  ;; is local to G.
  (let* ((goal (if (cdr args)
                   (let ((g (deref (first args))))
                     (if (consp g) (append g (rest args)) (cons g (rest args))))
                   (first args))))
    (make-cont (list goal) nil (machine-sp m) cont)))

(define-builtin not (m args barrier cont)
  ;; Negation as failure: a choice point that, when G fails entirely,
  ;; continues with CONT; when G succeeds, %NOT-CUT removes it and fails.
  (let ((height (machine-sp m)))
    (push-choice m :succeed (machine-tp m) cont nil nil nil)
    (make-cont (list (first args)) nil (machine-sp m)
               (make-cont (list (list '%not-cut height)) nil 0 nil))))

(define-builtin %not-cut (m args barrier cont)
  (cut-to m (first args))
  +fail+)

(define-builtin findall (m args barrier cont)
  ;; (findall TEMPLATE GOAL LIST): GOAL runs to exhaustion above a :FINDALL
  ;; choice point; %COLLECT copies TEMPLATE into it and fails; when GOAL has
  ;; no more solutions the choice point unifies LIST with the copies.
  (destructuring-bind (template goal result) args
    (push-choice m :findall (machine-tp m) cont nil result '())
    (let ((ch (svref (machine-stack m) (1- (machine-sp m)))))
      (make-cont (list goal) nil (machine-sp m)
                 (make-cont (list (list '%collect ch template)) nil 0 nil)))))

(define-builtin %collect (m args barrier cont)
  (let ((ch (first args)))
    (push (copy-runtime (second args)) (choice-c ch))
    +fail+))

(defun %strip-quantifiers (goal)
  "GOAL without its ^ prefixes, and the variables they quantify."
  (let ((vars '()))
    (loop
      (let ((g (deref goal)))
        (if (and (consp g) (eq (deref (car g)) '^))
            (setf vars (term-variables (second g) vars)
                  goal (third g))
            (return (values g vars)))))))

(defun %all-solutions (m goal template)
  "Copies of TEMPLATE for every solution of GOAL, run in a nested machine
that leaves no bindings behind."
  (let ((sub (%make-machine :occurs-check (machine-occurs-check m)))
        (results '()))
    (when (run sub (make-cont (list goal) nil 0 nil))
      (loop (push (copy-runtime template) results)
            (unless (run sub +fail+) (return))))
    (nreverse results)))

(defun %bagof (m args cont sortp)
  (destructuring-bind (template qgoal result) args
    (multiple-value-bind (goal quantified) (%strip-quantifiers qgoal)
      (let* ((excluded (term-variables template quantified))
             (witness (remove-if (lambda (v) (member v excluded))
                                 (term-variables goal)))
             (pairs (%all-solutions m goal (cons witness template)))
             (groups '()))
        (dolist (p pairs)
          (let ((g (assoc (car p) groups :test #'identical-p)))
            (if g (push (cdr p) (cdr g)) (push (list (car p) (cdr p)) groups))))
        (flet ((bag (items)
                 (let ((items (reverse items)))
                   (if sortp
                       (let ((sorted (stable-sort (copy-list items) #'term<)))
                         (loop for (x . rest) on sorted
                               unless (and rest (identical-p x (car rest)))
                                 collect x))
                       items))))
          (let ((tuples (mapcar (lambda (g) (list (car g) (bag (cdr g))))
                                (reverse groups))))
            (next-from-source m tuples (list witness result) cont)))))))

(define-builtin bagof (m args barrier cont)
  ;; (bagof TEMPLATE GOAL BAG): one solution per binding of GOAL's free
  ;; variables (those not in TEMPLATE nor ^-quantified); fails when GOAL has
  ;; no solution.  Witnesses are grouped by identity of their instances.
  (%bagof m args cont nil))

(define-builtin setof (m args barrier cont)
  ;; BAGOF with each bag sorted in the standard order, duplicates removed.
  (%bagof m args cont t))

(defun %lisp-function (f)
  (let ((f (resolve-keeping-vars f)))
    (cond ((functionp f) f)
          ((and (consp f) (eq (car f) 'function) (symbolp (second f)))
           (fdefinition (second f)))
          ((and (symbolp f) f (fboundp f)) (fdefinition f))
          (t (error 'prolog-error :term f :reason "not a function designator")))))

(define-builtin lisp-fun (m args barrier cont)
  ;; (lisp-fun F ARG… RESULT): call the Lisp function F on the resolved ARGs
  ;; (unbound variables are passed as variables) and unify RESULT with its
  ;; value.
  (let* ((fn (%lisp-function (first args)))
         (call-args (butlast (rest args)))
         (value (apply fn (mapcar #'resolve-keeping-vars call-args))))
    (if (unify (car (last args)) value m) cont +fail+)))

(define-builtin lisp-pred (m args barrier cont)
  ;; (lisp-pred F ARG…): succeed when F applied to the resolved ARGs is true.
  (if (apply (%lisp-function (first args)) (mapcar #'resolve-keeping-vars (rest args)))
      cont
      +fail+))

(define-builtin bound (m args barrier cont)
  (if (pvar-p (deref (first args))) +fail+ cont))

(define-builtin ground (m args barrier cont)
  (if (ground-p (first args)) cont +fail+))

(def-fact-group %lists (member)
  (<- (member ?x (?x . ?_)))
  (<- (member ?x (?_ . ?tail)) (member ?x ?tail)))
