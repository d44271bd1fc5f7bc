;;;; Table-driven cases for the Prolog engine (tests/prolog.lisp reads them).
;;;;
;;;; (:program NAME CLAUSE…)  defines the fact group NAME before the cases.
;;;; (:case NAME :query Q :vars (?V…) :expect (TUPLE…) [:take N] [:error TYPE])
;;;;   TUPLE lists the values of VARS in one solution; solutions must come in
;;;;   this order and there must be exactly these (or the first N with :take).
;;;;   In an expected value, ?_ matches any unbound variable.  (()) means
;;;;   "succeeds once", () "fails".  :error names the condition type expected.

(:program family
 (<- (parent tom bob)) (<- (parent tom liz)) (<- (parent bob ann))
 (<- (parent bob pat)) (<- (parent pat jim))
 (<- (male tom)) (<- (male bob)) (<- (male jim))
 (<- (female liz)) (<- (female ann)) (<- (female pat))
 (<- (ancestor ?x ?y) (parent ?x ?y))
 (<- (ancestor ?x ?y) (parent ?x ?z) (ancestor ?z ?y))
 (<- (father ?x ?y) (parent ?x ?y) (male ?x))
 (<- (sibling ?x ?y) (parent ?p ?x) (parent ?p ?y) (not (== ?x ?y))))

(:program lists
 (<- (app () ?l ?l))
 (<- (app (?h . ?t) ?l (?h . ?r)) (app ?t ?l ?r))
 (<- (rev () ()))
 (<- (rev (?h . ?t) ?r) (rev ?t ?rt) (app ?rt (?h) ?r))
 (<- (len () 0))
 (<- (len (?_ . ?t) ?n) (len ?t ?m) (lisp-fun + ?m 1 ?n))
 (<- (last-of (?x) ?x) !)
 (<- (last-of (?_ . ?t) ?x) (last-of ?t ?x))
 (<- (sel ?x (?x . ?t) ?t))
 (<- (sel ?x (?h . ?t) (?h . ?r)) (sel ?x ?t ?r))
 (<- (perm () ()))
 (<- (perm ?l (?h . ?t)) (sel ?h ?l ?r) (perm ?r ?t)))

(:program control
 (<- (num 1)) (<- (num 2)) (<- (num 3))
 (<- (first-num ?x) (num ?x) !)
 (<- (cut-mid ?x ?y) (num ?x) ! (num ?y))
 (<- (max-of ?x ?y ?x) (lisp-pred >= ?x ?y) !)
 (<- (max-of ?_ ?y ?y))
 (<- (cut-local ?x) (call (and (num ?x) !)))
 (<- (cut-local ?x) (= ?x 99))
 (<- (cut-or ?x) (or (and (num ?x) !) (= ?x 42)))
 (<- (cut-or ?x) (= ?x 43))
 (<- (neg-cut ?x) (num ?x) (not (and (num ?y) ! (== ?y 2))))
 (<- (one-of-two a) !)
 (<- (one-of-two b))
 (<- (nat 0))
 (<- (nat ?n) (nat ?m) (lisp-fun 1+ ?m ?n))
 (<- (classify ?x small) (lisp-pred < ?x 10) !)
 (<- (classify ?x big) (lisp-pred >= ?x 10))
 (<- (no-clauses-yet ?x) (lisp-pred null ?x) (lisp-pred identity ?x)))

(:program renaming
 (<- (pair ?x ?x))
 (<- (twice ?x (?x ?x)))
 (<- (both ?a ?b) (pair ?a 1) (pair ?b 2))
 (<- (chain ?x ?z) (link ?x ?y) (link ?y ?z))
 (<- (link a b)) (<- (link b c)) (<- (link c d))
 (<- (same-var (?x . ?x)))
 (<- (anon ?_ ?_))
 (<- (wrap ?x (w ?x))))

;;; Unification and facts.
(:case unify.atom :query (= a a) :vars () :expect (()))
(:case unify.atom-mismatch :query (= a b) :vars () :expect ())
(:case unify.bind :query (= ?x 5) :vars (?x) :expect ((5)))
(:case unify.structure :query (= (f ?x (g ?y)) (f 1 (g 2))) :vars (?x ?y) :expect ((1 2)))
(:case unify.shared-var :query (= (?x ?x) (1 ?y)) :vars (?x ?y) :expect ((1 1)))
(:case unify.dotted :query (= (?h . ?t) (1 2 3)) :vars (?h ?t) :expect ((1 (2 3))))
(:case unify.length-mismatch :query (= (1 2) (1 2 3)) :vars () :expect ())
(:case unify.strings :query (= "abc" "abc") :vars () :expect (()))
(:case unify.numbers-eql :query (= 1 1.0) :vars () :expect ())
(:case unify.var-var :query (and (= ?x ?y) (= ?y 7)) :vars (?x) :expect ((7)))
(:case unify.anonymous-independent :query (= (?_ ?_) (1 2)) :vars () :expect (()))
(:case unify.keywords :query (= (:type ?v) (:type :reaching)) :vars (?v) :expect ((:reaching)))
(:case facts.enumerate :query (parent tom ?c) :vars (?c) :expect ((bob) (liz)))
(:case facts.reverse-lookup :query (parent ?p ann) :vars (?p) :expect ((bob)))
(:case facts.none :query (parent ann ?c) :vars (?c) :expect ())
(:case facts.all-pairs :query (parent ?p ?c) :vars (?p ?c)
 :expect ((tom bob) (tom liz) (bob ann) (bob pat) (pat jim)))

;;; Backtracking and conjunction.
(:case backtrack.conjunction :query (father ?f ann) :vars (?f) :expect ((bob)))
(:case backtrack.grandparent :query (and (parent tom ?x) (parent ?x ?y)) :vars (?y)
 :expect ((ann) (pat)))
(:case backtrack.sibling :query (sibling ann ?s) :vars (?s) :expect ((pat)))
(:case backtrack.or :query (or (male ?x) (female ?x)) :vars (?x)
 :expect ((tom) (bob) (jim) (liz) (ann) (pat)))
(:case backtrack.or-three :query (or (= ?x 1) (= ?x 2) (= ?x 3)) :vars (?x) :expect ((1) (2) (3)))
(:case backtrack.true-fail :query (or fail true) :vars () :expect (()))
(:case backtrack.fail :query fail :vars () :expect ())

;;; Recursion.
(:case ancestor.descendants :query (ancestor tom ?d) :vars (?d)
 :expect ((bob) (liz) (ann) (pat) (jim)))
(:case ancestor.ancestors :query (ancestor ?a jim) :vars (?a) :expect ((pat) (tom) (bob)))
(:case ancestor.check :query (ancestor tom jim) :vars () :expect (()))
(:case ancestor.negative :query (ancestor jim tom) :vars () :expect ())
(:case append.concat :query (app (1 2) (3 4) ?l) :vars (?l) :expect (((1 2 3 4))))
(:case append.split :query (app ?x ?y (1 2)) :vars (?x ?y)
 :expect ((() (1 2)) ((1) (2)) ((1 2) ())))
(:case append.suffix :query (app (1) ?s (1 2 3)) :vars (?s) :expect (((2 3))))
(:case append.prefix :query (app ?p (3) (1 2 3)) :vars (?p) :expect (((1 2))))
(:case append.open :query (app ?x (z) ?l) :vars (?x ?l) :take 2
 :expect ((() (z)) ((?_) (?_ z))))
(:case reverse.naive :query (rev (a b c d) ?r) :vars (?r) :expect (((d c b a))))
(:case length.lisp-fun :query (len (a b c) ?n) :vars (?n) :expect ((3)))
(:case permutation.count :query (findall ?p (perm (1 2 3) ?p) ?all) :vars (?all)
 :expect ((((1 2 3) (1 3 2) (2 1 3) (2 3 1) (3 1 2) (3 2 1)))))
(:case select.each :query (sel ?x (a b c) ?r) :vars (?x ?r)
 :expect ((a (b c)) (b (a c)) (c (a b))))

;;; Cut.
(:case cut.first-solution :query (first-num ?x) :vars (?x) :expect ((1)))
(:case cut.after-commits-left :query (cut-mid ?x ?y) :vars (?x ?y) :expect ((1 1) (1 2) (1 3)))
(:case cut.max-first :query (max-of 5 3 ?m) :vars (?m) :expect ((5)))
(:case cut.max-second :query (max-of 2 3 ?m) :vars (?m) :expect ((3)))
(:case cut.local-to-call :query (cut-local ?x) :vars (?x) :expect ((1) (99)))
(:case cut.inside-or-cuts-clause :query (cut-or ?x) :vars (?x) :expect ((1)))
(:case cut.inside-not-is-local :query (neg-cut ?x) :vars (?x) :expect ((1) (2) (3)))
(:case cut.last-of :query (last-of (a b c) ?x) :vars (?x) :expect ((c)))
(:case cut.one-of-two :query (one-of-two ?x) :vars (?x) :expect ((a)))
(:case cut.bound-one-of-two :query (one-of-two b) :vars () :expect (()))
(:case cut.classify-small :query (classify 3 ?c) :vars (?c) :expect ((small)))
(:case cut.classify-big :query (classify 30 ?c) :vars (?c) :expect ((big)))
(:case cut.top-level :query (and (num ?x) !) :vars (?x) :expect ((1)))

;;; Negation.
(:case not.succeeds :query (not (parent ann ?_)) :vars () :expect (()))
(:case not.fails :query (not (parent tom ?_)) :vars () :expect ())
(:case not.filter :query (and (parent bob ?c) (not (male ?c))) :vars (?c) :expect ((ann) (pat)))
(:case not.no-bindings-escape :query (and (not (not (= ?x 1))) (= ?x 2)) :vars (?x) :expect ((2)))
(:case not.double :query (not (not (parent tom bob))) :vars () :expect (()))

;;; Lisp calls.
(:case lisp-fun.arith :query (lisp-fun + 1 2 ?x) :vars (?x) :expect ((3)))
(:case lisp-fun.list :query (lisp-fun list a ?y ?x) :vars (?x) :expect (((a ?_))))
(:case lisp-fun.check-result :query (lisp-fun * 2 3 6) :vars () :expect (()))
(:case lisp-fun.wrong-result :query (lisp-fun * 2 3 7) :vars () :expect ())
(:case lisp-fun.sharp-quote :query (lisp-fun #'max 3 9 4 ?m) :vars (?m) :expect ((9)))
(:case lisp-pred.true :query (lisp-pred evenp 4) :vars () :expect (()))
(:case lisp-pred.false :query (lisp-pred evenp 3) :vars () :expect ())
(:case lisp-pred.filter :query (and (num ?x) (lisp-pred oddp ?x)) :vars (?x) :expect ((1) (3)))

;;; Type tests and identity.
(:case bound.yes :query (and (= ?x 1) (bound ?x)) :vars () :expect (()))
(:case bound.no :query (bound ?x) :vars () :expect ())
(:case bound.compound :query (bound (f ?x)) :vars () :expect (()))
(:case ground.yes :query (ground (f a (b))) :vars () :expect (()))
(:case ground.no :query (ground (f ?x)) :vars () :expect ())
(:case ground.after-binding :query (and (= ?x 1) (ground (f ?x))) :vars () :expect (()))
(:case identical.same :query (== (f a) (f a)) :vars () :expect (()))
(:case identical.unbound :query (== ?x ?y) :vars () :expect ())
(:case identical.same-var :query (== ?x ?x) :vars () :expect (()))
(:case identical.no-binding :query (and (not (== ?x 1)) (= ?x 2)) :vars (?x) :expect ((2)))

;;; Lists built-in.
(:case member.enumerate :query (member ?x (a b c)) :vars (?x) :expect ((a) (b) (c)))
(:case member.check :query (member b (a b c)) :vars () :expect (()))
(:case member.absent :query (member d (a b c)) :vars () :expect ())
(:case member.pattern :query (member (?k 2) ((a 1) (b 2) (c 2))) :vars (?k) :expect ((b) (c)))

;;; All-solutions predicates.
(:case findall.children :query (findall ?c (parent tom ?c) ?l) :vars (?l) :expect (((bob liz))))
(:case findall.empty :query (findall ?c (parent jim ?c) ?l) :vars (?l) :expect ((())))
(:case findall.template :query (findall (?p ?c) (and (parent ?p ?c) (= ?c ann)) ?l) :vars (?l) :expect ((((bob ann)))))
(:case findall.nested :query (findall ?n (and (parent ?p ?_) (findall ?c (parent ?p ?c) ?cs) (len ?cs ?n)) ?ns)
 :vars (?ns) :expect (((2 2 2 2 1))))
(:case findall.fresh-vars :query (findall (?x ?y) (member ?x (1 2)) ?l) :vars (?l) :expect ((((1 ?_) (2 ?_)))))
(:case bagof.fails-when-empty :query (bagof ?c (parent jim ?c) ?l) :vars () :expect ())
(:case bagof.groups :query (bagof ?c (parent ?p ?c) ?l) :vars (?p ?l)
 :expect ((tom (bob liz)) (bob (ann pat)) (pat (jim))))
(:case bagof.caret :query (bagof ?c (^ ?p (parent ?p ?c)) ?l) :vars (?l) :expect (((bob liz ann pat jim))))
(:case setof.sorted :query (setof ?x (member ?x (c a b a)) ?l) :vars (?l) :expect (((a b c))))
(:case setof.numbers :query (setof ?x (member ?x (3 1 2 3)) ?l) :vars (?l) :expect (((1 2 3))))

;;; Renaming: each clause use gets fresh variables.
(:case rename.twice-distinct :query (and (pair ?a 1) (pair ?b 2)) :vars (?a ?b) :expect ((1 2)))
(:case rename.clause-body :query (both ?a ?b) :vars (?a ?b) :expect ((1 2)))
(:case rename.chain :query (chain a ?z) :vars (?z) :expect ((c)))
(:case rename.chain-all :query (chain ?x ?z) :vars (?x ?z) :expect ((a c) (b d)))
(:case rename.same-name-query :query (twice ?x ?y) :vars (?y) :expect (((?_ ?_))))
(:case rename.head-var-twice :query (same-var (1 . ?z)) :vars (?z) :expect ((1)))
(:case rename.head-var-clash :query (same-var (1 . 2)) :vars () :expect ())
(:case rename.anonymous-head :query (anon 1 2) :vars () :expect (()))
(:case rename.wrap-twice :query (and (wrap 1 ?a) (wrap 2 ?b)) :vars (?a ?b) :expect (((w 1) (w 2))))
(:case rename.nested-call :query (and (wrap ?x ?w) (= ?x 5)) :vars (?w) :expect (((w 5))))

;;; Infinite solution spaces: only what is taken is computed.
(:case lazy.naturals :query (nat ?n) :vars (?n) :take 5 :expect ((0) (1) (2) (3) (4)))
(:case lazy.member-open :query (member a ?l) :vars (?l) :take 2 :expect (((a . ?_)) ((?_ a . ?_))))

;;; call/N.
(:case call.goal :query (call (parent tom ?c)) :vars (?c) :expect ((bob) (liz)))
(:case call.extra-args :query (call (parent tom) ?c) :vars (?c) :expect ((bob) (liz)))
(:case call.variable-goal :query (and (= ?g (male ?x)) (call ?g)) :vars (?x) :expect ((tom) (bob) (jim)))

;;; Errors.
(:case error.unknown-predicate :query (no-such-predicate 1) :error unknown-predicate)
(:case error.unknown-in-body :query (and (num ?x) (undefined-thing ?x)) :error unknown-predicate)
(:case error.unbound-goal :query (call ?g) :error prolog-error)
