;;;; Tests of the Prolog-lite engine: the table in tests/data/prolog.sexp plus
;;;; laziness, deep recursion, errors, redefinition, handlers.

(defpackage #:assembly.tests.prolog
  (:use #:cl #:assembly.prolog)
  (:import-from #:fiveam #:is #:def-test #:signals))

(in-package #:assembly.tests.prolog)

(fiveam:def-suite prolog :in assembly.tests:all
  :description "The Prolog-lite engine (assembly.prolog).")
(fiveam:in-suite prolog)

(defparameter *data-file*
  ;; Read-time: the source file's directory, also when loaded from a fasl
  ;; in ASDF's cache.
  (merge-pathnames "data/prolog.sexp"
                   (make-pathname :name nil :type nil
                                  :defaults #.(or *compile-file-truename* *load-truename*))))

(defun read-table ()
  (with-open-file (in *data-file*)
    (let ((*package* (find-package '#:assembly.tests.prolog)))
      (loop for form = (read in nil in) until (eq form in) collect form))))

(defun matches (expected actual)
  "EXPECTED equals ACTUAL, where the symbol ?_ in EXPECTED matches any
variable symbol in ACTUAL."
  (cond ((and (symbolp expected) (string= (symbol-name expected) "?_"))
         (variable-symbol-p actual))
        ((consp expected) (and (consp actual)
                               (matches (car expected) (car actual))
                               (matches (cdr expected) (cdr actual))))
        ((stringp expected) (equal expected actual))
        (t (eql expected actual))))

(defun run-case (plist)
  "Solutions of the case as lists of the values of its :VARS."
  (let* ((stream (prolog (getf plist :query)))
         (solutions (if (getf plist :take)
                        (lazy-take (getf plist :take) stream)
                        (force-ll stream))))
    (mapcar (lambda (b) (mapcar (lambda (v) (var-value v b)) (getf plist :vars)))
            solutions)))

(def-test prolog.table-cases ()
  (let ((forms (read-table)) (cases 0))
    (dolist (f forms)
      (when (eq (first f) :program)
        (eval `(def-fact-group ,(second f) () ,@(cddr f)))))
    (dolist (f forms)
      (when (eq (first f) :case)
        (incf cases)
        (destructuring-bind (name &rest plist) (rest f)
          (let ((error-type (getf plist :error)))
            (if error-type
                (is (typep (handler-case (progn (run-case plist) :no-error)
                             (error (e) e))
                           error-type)
                    "~A: expected a ~A" name error-type)
                (let ((got (handler-case (run-case plist)
                             (error (e) (list :error (princ-to-string e))))))
                  (is (matches (getf plist :expect) got)
                      "~A: ~S~%  expected ~S~%  got      ~S"
                      name (getf plist :query) (getf plist :expect) got)))))))
    (is (>= cases 60) "only ~D table cases" cases)))

(defvar *calls* 0)
(defun note-call (x) (incf *calls*) x)

(def-fact-group test-lazy ()
  (<- (counted ?x) (member ?y (1 2 3 4 5)) (lisp-fun note-call ?y ?x))
  (<- (from ?n ?n))
  (<- (from ?n ?m) (lisp-fun 1+ ?n ?n1) (from ?n1 ?m)))

(def-test prolog.stream-is-lazy ()
  (setf *calls* 0)
  (let ((s (prolog '(counted ?x))))
    (is (= 1 *calls*) "the first solution alone was computed")
    (is (eql 1 (var-value '?x (lazy-car s))))
    (let ((s2 (lazy-cdr s)))
      (is (= 2 *calls*))
      (is (eql 2 (var-value '?x (lazy-car s2))))
      (is (eq s2 (lazy-cdr s)) "forcing twice does not recompute")
      (is (= 2 *calls*)))
    (is (equal '(1 2 3 4 5) (mapcar (lambda (b) (var-value '?x b)) (force-ll s))))
    (is (= 5 *calls*))))

(def-test prolog.infinite-solution-space ()
  (let ((s (prolog '(from 0 ?m))))
    (is (equal (loop for i below 1000 collect i)
               (mapcar (lambda (b) (var-value '?m b)) (lazy-take 1000 s))))
    (is (eql 2000 (var-value '?m (lazy-nth 2000 s))))))

(def-fact-group test-deep ()
  (<- (dapp () ?l ?l))
  (<- (dapp (?h . ?t) ?l (?h . ?r)) (dapp ?t ?l ?r))
  (<- (dlen () 0))
  (<- (dlen (?_ . ?t) ?n) (dlen ?t ?m) (lisp-fun 1+ ?m ?n))
  (<- (count-down 0) !)
  (<- (count-down ?n) (lisp-fun 1- ?n ?m) (count-down ?m)))

(defun time-of (thunk)
  (loop repeat 3
        minimize (let ((t0 (assembly.core:monotonic-microseconds)))
                   (funcall thunk)
                   (- (assembly.core:monotonic-microseconds) t0))))

(def-test prolog.deep-recursion ()
  (let* ((l10 (loop for i below 10000 collect i))
         (l40 (loop for i below 40000 collect i)))
    (is (eql 10000 (var-value '?n (lazy-car (prolog `(dlen ,l10 ?n))))))
    (is (equal (append l10 l10)
               (var-value '?r (lazy-car (prolog `(dapp ,l10 ,l10 ?r))))))
    (is (eql 9999 (var-value '?x (car (last (force-ll (prolog `(member ?x ,l10)))))))
        "backtracking through 10k choice points")
    (is (equal '(nil) (force-ll (prolog '(count-down 100000)))))
    ;; Splitting a list: one solution per split, found by backtracking (the
    ;; output itself is quadratic, so 1000 elements, not 10k).
    (is (= 1001 (length (force-ll (prolog `(dapp ?x ?y ,(subseq l10 0 1000)))))))
    ;; Linear, not quadratic: 4x the input takes far less than 16x the time.
    (let ((t10 (time-of (lambda () (prolog `(dapp ,l10 (x) ?r)))))
          (t40 (time-of (lambda () (prolog `(dapp ,l40 (x) ?r))))))
      (is (< t40 (* 10 (max t10 50))) "10k: ~D us, 40k: ~D us" t10 t40))))

(def-test prolog.unknown-predicate-names-it ()
  (let ((c (handler-case (progn (prolog '(and (member ?x (1)) (frobnicate ?x ?y))) nil)
             (unknown-predicate (c) c))))
    (is (typep c 'unknown-predicate))
    (is (typep c 'assembly.core:assembly-error))
    (is (eq 'frobnicate (unknown-predicate-name c)))
    (is (eql 2 (unknown-predicate-arity c)))
    (is (search "FROBNICATE" (princ-to-string c)))))

(def-test prolog.malformed-clause-at-definition ()
  (dolist (bad '((<- ?x (foo))
                 (<- (?p 1))
                 (<- 42)
                 (<- (good ?x) 17)
                 (<- (good ?x) (?p ?x))
                 (-> (good 1))
                 (<- (good . 1))))
    (let ((c (handler-case (progn (eval `(def-fact-group test-bad () ,bad)) nil)
               (malformed-clause (c) c))))
      (is (typep c 'malformed-clause) "~S was accepted" bad)
      (when c (is (equal bad (malformed-clause-clause c))))))
  (is (not (predicate-defined-p 'good)) "a rejected group defines nothing"))

(def-test prolog.redefinition-replaces-clauses ()
  (eval '(def-fact-group test-redef (colour) (<- (colour red)) (<- (colour green))))
  (eval '(def-fact-group test-redef-other () (<- (colour blue))))
  (is (equal '(red green blue)
             (mapcar (lambda (b) (var-value '?c b)) (force-ll (prolog '(colour ?c))))))
  (eval '(def-fact-group test-redef (colour) (<- (colour black))))
  (is (equal '(black blue)
             (mapcar (lambda (b) (var-value '?c b)) (force-ll (prolog '(colour ?c))))))
  (remove-fact-group 'test-redef-other)
  (eval '(def-fact-group test-redef (colour)))
  (is (null (prolog '(colour ?c))) "declared, no clauses: fails quietly")
  (remove-fact-group 'test-redef)
  (signals unknown-predicate (prolog '(colour ?c))))

(defvar *generated* 0)

(def-prolog-handler test-square (?n ?sq)
  (if (unbound-var-p ?n)
      (let ((i 0))
        (lambda () (incf *generated*) (incf i) (values (list i (* i i)) t)))
      (list (list ?n (* ?n ?n)))))

(def-test prolog.handler ()
  (is (eql 49 (var-value '?s (lazy-car (prolog '(test-square 7 ?s))))))
  (is (null (prolog '(test-square 7 50))))
  (setf *generated* 0)
  (let ((s (prolog '(and (test-square ?n ?s) (lisp-pred > ?s 10)))))
    (is (eql 4 (var-value '?n (lazy-car s))))
    (is (= 4 *generated*) "the generator ran only as far as needed")
    (is (eql 5 (var-value '?n (lazy-car (lazy-cdr s)))))
    (is (= 5 *generated*)))
  (signals prolog-error (prolog '(test-square 1))))

(def-test prolog.occurs-check ()
  ;; Without the check the cyclic binding is made (not reported: it has no
  ;; finite printed form).
  (is (not (null (prolog '(not (not (= ?x (f ?x))))))))
  (let ((*occurs-check* t))
    (is (null (prolog '(= ?x (f ?x)))))
    (is (null (prolog '(= (?y a) ((g ?y) a)))))
    (is (not (null (prolog '(= ?x (f ?y))))))))

(def-test prolog.initial-bindings-and-substitution ()
  (let ((b (lazy-car (prolog '(= ?y (p ?x)) '((?x . 3))))))
    (is (equal '(p 3) (var-value '?y b)))
    (is (eql 3 (var-value '?x b))))
  (is (eq '?z (var-value '?z '((?x . 1)))))
  (is (equal '(f 1 (g 2) ?w) (substitute-vars '(f ?x (g ?y) ?w) '((?x . 1) (?y . 2))))))

(def-test prolog.lisp-objects-as-terms ()
  (let* ((obj (make-hash-table))
         (b (lazy-car (prolog `(member (?k ?v) ((a 1) (,obj 2) (b 3)))
                              `((?k . ,obj))))))
    (is (eql 2 (var-value '?v b)))
    (is (eq obj (var-value '?k b)))))
