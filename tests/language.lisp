;;;; Tests of assembly.language: tasks, pursue/par, failure handling, retries.

(defpackage #:assembly.tests.language
  (:use #:cl #:assembly.core #:assembly.fluents #:assembly.language)
  (:import-from #:fiveam #:def-suite #:in-suite #:test #:is #:is-true
                #:is-false #:signals)
  (:import-from #:assembly.tests #:with-timeout-and-leak-check #:live-threads))

(in-package #:assembly.tests.language)

(def-suite language :in assembly.tests:all :description "The plan language.")
(in-suite language)

(define-condition test-failure (plan-failure)
  ((tag :initarg :tag :initform nil :reader test-failure-tag))
  (:report (lambda (c s) (format s "test failure ~S" (test-failure-tag c)))))

(defstruct (counter (:constructor make-counter ()))
  (n 0 :type sb-ext:word))

(defmacro bump (counter) `(sb-ext:atomic-incf (counter-n ,counter)))

(defmacro guarded ((entered cleaned) &body body)
  "BODY under an UNWIND-PROTECT whose cleanup counts into CLEANED; ENTERED
counts the protected bodies entered.  The entry is counted with interrupts
deferred, so an evaporation landing just before or after it cannot skew the
books: CLEANED = ENTERED exactly when every entered cleanup ran once."
  (let ((in (gensym "IN")))
    `(let ((,in nil))
       (unwind-protect
            (progn (sb-sys:without-interrupts (bump ,entered) (setf ,in t))
                   ,@body)
         (when ,in (bump ,cleaned))))))

(defun never () (make-fluent :name 'never :value nil))

(defun busy-forever ()
  (let ((x 0))
    (declare (fixnum x))
    (loop (setf x (logand (1+ x) #xffff)))))

;;; pursue

(test pursue.returns-first-finisher
  (with-timeout-and-leak-check (10)
    (is (eq :inline (pursue :inline (wait-for (never)))))
    (is (eq :child (pursue (wait-for (never)) :child)))
    (is (equal '(1 2) (multiple-value-list (pursue (values 1 2) (sleep 10)))))
    (is (eq :only (pursue :only)))
    (is (null (pursue)))))

(test pursue.evaporates-losers
  ;; Losers blocked in wait-for, in sleep, or busy computing, in the calling
  ;; thread or in a child: each unwinds, and its cleanup has run exactly once
  ;; when PURSUE returns.
  (with-timeout-and-leak-check (20)
    ;; The winner waits until the losers are inside their bodies (each sets
    ;; its own fluent on entry), so they are really blocked or busy when
    ;; evaporated; in (pursue :won (loser)) the loser may not have started.
    (let ((cleanups (make-counter)) (bodies (make-counter)))
      (flet ((loser (kind entered)
               (guarded (bodies cleanups)
                 (setf (value entered) t)
                 (ecase kind
                   (:wait (wait-for (never) :timeout 30))
                   (:sleep (sleep 30))
                   (:busy (busy-forever))))))
        (dolist (kind '(:wait :sleep :busy))
          (let ((t0 (monotonic-seconds))
                (one (make-fluent :value nil)) (none (make-fluent :value nil))
                (a (make-fluent :value nil)) (b (make-fluent :value nil)))
            (is (eq :won (pursue (loser kind one) (progn (wait-for one) :won))))
            (is (eq :won (pursue :won (loser kind none))))
            (is (eq :won (pursue (loser kind a) (loser kind b)
                                 (progn (wait-for (fl-and a b)) :won))))
            (is (< (- (monotonic-seconds) t0) 5))))
        ;; 3 + 6 bodies surely entered; the 3 of (pursue :won …) maybe
        (is (<= 9 (counter-n bodies) 12))
        (is (= (counter-n bodies) (counter-n cleanups)))))))

(test pursue.cancels-quickly
  ;; From the winner deciding to the loser's cleanup having run.  Loose bound
  ;; here (shared machine); scripts/bench language measures the p99.
  (with-timeout-and-leak-check (20)
    (let ((samples '()))
      (dotimes (i 50)
        (let ((started (make-fluent :value nil)) (t0 0) (t1 0))
          (pursue
            (progn (wait-for started)
                   (setf t0 (monotonic-microseconds))
                   :won)
            (unwind-protect
                 (progn (setf (value started) t)
                        (if (evenp i) (wait-for (never) :timeout 10) (busy-forever)))
              (setf t1 (monotonic-microseconds))))
          (push (- t1 t0) samples)))
      (let ((median (percentile samples 50)))
        (is (< 0 median 5000) "median cancel latency ~D us" median)))))

(test pursue.failure-propagates-same-object
  (with-timeout-and-leak-check (10)
    (let* ((failure (make-condition 'test-failure :tag :x))
           (cleanups (make-counter))
           (asleep (make-fluent :value nil))
           (caught (handler-case
                       (pursue (unwind-protect (progn (setf (value asleep) t) (sleep 10))
                                 (bump cleanups))
                               (progn (wait-for asleep) (error failure)))
                     (test-failure (c) c))))
      (is (eq failure caught))
      (is (= 1 (counter-n cleanups))))
    (let ((caught (handler-case (pursue (fail 'test-failure :tag :inline) (sleep 10))
                    (test-failure (c) c))))
      (is (eq :inline (test-failure-tag caught))))
    ;; a Lisp error in a child is re-signalled too, not lost in the thread
    (signals division-by-zero
      (pursue (sleep 10) (/ 1 (length (list)))))))

(test pursue.nested-three-deep
  (with-timeout-and-leak-check (20)
    (let ((cleanups (make-counter)) (bodies (make-counter)))
      (flet ((guarded (thunk)
               (guarded (bodies cleanups) (funcall thunk))))
        (dotimes (round 50)
          (let ((result
                  (pursue
                    (guarded (lambda ()
                               (pursue
                                 (guarded (lambda ()
                                            (pursue (guarded (lambda () (sleep 10)))
                                                    (guarded (lambda () (wait-for (never)))))))
                                 (guarded (lambda () (busy-forever))))))
                    (guarded (lambda ()
                               (par (guarded (lambda () (wait-for (never))))
                                    (guarded (lambda () (sleep 10))))))
                    (guarded (lambda () (sleep 0.002) round)))))
            (is (eql round result))))
        (is (= (counter-n bodies) (counter-n cleanups))
            "~D bodies, ~D cleanups" (counter-n bodies) (counter-n cleanups))))))

(test pursue.non-local-exit-joins-children
  (with-timeout-and-leak-check (10)
    (let ((cleanups (make-counter)) (started (make-fluent :value nil)))
      (is (eq :left (block out
                      (pursue (progn (wait-for started) (return-from out :left))
                              (unwind-protect (progn (setf (value started) t) (sleep 10))
                                (bump cleanups))))))
      (is (= 1 (counter-n cleanups))))))

(test pursue.cleanup-finishes-under-second-evaporation
  ;; B0's cleanup is running (the inner PURSUE was won by B1) when the outer
  ;; PURSUE, won by A1, evaporates A0 in the same thread: the second
  ;; evaporation waits for the cleanup instead of cutting it short.
  (with-timeout-and-leak-check (20)
    (let ((completed (make-counter)))
      (dotimes (round 20)
        (let ((b0-started (make-fluent :value nil))
              (in-cleanup (make-fluent :value nil)))
          (is (eq :outer
                  (pursue
                    (pursue
                      (unwind-protect (progn (setf (value b0-started) t)
                                             (wait-for (never)))
                        (setf (value in-cleanup) t)
                        (sleep 0.02)
                        (bump completed))
                      (progn (wait-for b0-started) :inner))
                    (progn (wait-for in-cleanup) :outer))))))
      (is (= 20 (counter-n completed))))))

(test pursue.without-evaporation-protects-normal-exit-cleanup
  ;; The loser's body has returned and its cleanup is running when it is
  ;; evaporated: WITHOUT-EVAPORATION lets the cleanup finish first.
  (with-timeout-and-leak-check (10)
    (let ((done (make-counter)))
      (dotimes (round 10)
        (let ((in-cleanup (make-fluent :value nil)))
          (is (eq :won (pursue (progn (wait-for in-cleanup) :won)
                               (unwind-protect :loser
                                 (without-evaporation
                                   (setf (value in-cleanup) t)
                                   (sleep 0.02)
                                   (bump done))))))))
      (is (= 10 (counter-n done))))))

(test pursue.signalling-cleanup-does-not-hang
  (with-timeout-and-leak-check (10)
    (let ((events '()) (lock (sb-thread:make-mutex)) (after (make-counter)))
      (let ((*event-sinks* (list (lambda (e) (sb-thread:with-mutex (lock) (push e events))))))
        (dotimes (i 10)
          (let ((started (make-fluent :value nil)))
            (is (eq :won (pursue (progn (wait-for started) :won)
                                 (unwind-protect
                                      (unwind-protect (progn (setf (value started) t)
                                                             (wait-for (never)))
                                        (error "cleanup broke"))
                                   (bump after))))))))
      (is (= 10 (counter-n after)) "outer cleanups still ran")
      (is (find :cleanup-failure events :key #'second)))))

(test pursue.evaporates-a-par-waiting-for-its-children
  ;; The losing branch is a PAR whose own first branch has finished and
  ;; which waits for a child blocked forever: it must still be evaporated.
  (with-timeout-and-leak-check (10)
    ;; The winner waits until the par's blocked child is inside its body.
    (let ((cleanups (make-counter)) (bodies (make-counter)))
      (let ((in (make-fluent :value nil)))
        (is (eq :winner (pursue (par :quick (guarded (bodies cleanups)
                                              (setf (value in) t) (wait-for (never))))
                                (progn (wait-for in) :winner)))))
      (let ((in (make-fluent :value nil)))
        (is (eq :winner (pursue (progn (wait-for in) :winner)
                                (par :quick (guarded (bodies cleanups)
                                              (setf (value in) t) (wait-for (never))))))))
      (is (= 2 (counter-n bodies)))
      (is (= (counter-n bodies) (counter-n cleanups))))))

(test pursue.stress-20k-cycles
  ;; Random winners (returning or failing) among branches that wait, sleep
  ;; or compute; every started body's cleanup runs exactly once.
  (with-timeout-and-leak-check (50)
    (let ((random (sb-ext:seed-random-state 7))
          (started (make-counter)) (cleaned (make-counter))
          (wins 0) (failures 0) (wrong 0))
      (dotimes (cycle 20000)
        (let* ((n (+ 2 (random 2 random)))
               (winner (random n random))
               (fails (zerop (random 3 random)))
               (kinds (loop repeat n collect (random 3 random))))
          (flet ((branch (i)
                   (guarded (started cleaned)
                     (if (= i winner)
                         (if fails (fail 'test-failure :tag i) i)
                         (ecase (nth i kinds)
                           (0 (wait-for (never)))
                           (1 (sleep 10))
                           (2 (busy-forever)))))))
            (handler-case
                (let ((r (ecase n
                           (2 (pursue (branch 0) (branch 1)))
                           (3 (pursue (branch 0) (branch 1) (branch 2))))))
                  (if (and (not fails) (eql r winner)) (incf wins) (incf wrong)))
              (test-failure (c)
                (if (and fails (eql (test-failure-tag c) winner)) (incf failures) (incf wrong)))))))
      (is (= 20000 (+ wins failures)))
      (is (= 0 wrong))
      (is (= (counter-n started) (counter-n cleaned))
          "~D started, ~D cleaned" (counter-n started) (counter-n cleaned)))))

;;; par, try-all, try-in-order

(test par.returns-last-value
  (with-timeout-and-leak-check (10)
    (let ((hits (make-counter)))
      (is (= 3 (par (progn (bump hits) 1) (progn (sleep 0.01) (bump hits) 2)
                    (progn (bump hits) 3))))
      (is (= 3 (counter-n hits))))))

(test par.failure-evaporates-siblings
  (with-timeout-and-leak-check (10)
    (let* ((cleanups (make-counter))
           (up (make-fluent :value 0))
           (failure (make-condition 'test-failure :tag :par))
           (caught (handler-case
                       (par (unwind-protect (progn (pulse up) (wait-for (never)))
                              (bump cleanups))
                            (unwind-protect (progn (pulse up) (busy-forever))
                              (bump cleanups))
                            (progn (wait-for (fl>= (fl-funcall (lambda (x) (declare (ignore x))
                                                                 (fluent-pulse-count up))
                                                               up)
                                                   2))
                                   (error failure)))
                     (plan-failure (c) c))))
      (is (eq failure caught))
      (is (= 2 (counter-n cleanups))))))

(test par.failure-inside-with-failure-handling
  (with-timeout-and-leak-check (10)
    (let ((attempts 0) (cleanups (make-counter)))
      (is (eq :recovered
              (with-failure-handling
                  ((test-failure (e)
                     (declare (ignore e))
                     (when (< attempts 3) (retry))))
                (incf attempts)
                (let ((asleep (make-fluent :value nil)))
                  (par (unwind-protect (progn (setf (value asleep) t)
                                              (sleep (if (< attempts 3) 10 0)))
                         (bump cleanups))
                       (progn (wait-for asleep)
                              (if (< attempts 3) (fail 'test-failure) :recovered)))))))
      (is (= 3 attempts))
      (is (= 3 (counter-n cleanups))))))

(test try-all.first-success-and-composite-failure
  (with-timeout-and-leak-check (10)
    (is (eq :b (try-all (fail 'test-failure :tag :a) :b (sleep 10))))
    (let ((c (handler-case (try-all (fail 'test-failure :tag 1)
                                    (progn (sleep 0.01) (fail 'test-failure :tag 2)))
               (composite-failure (c) c))))
      (is (typep c 'composite-failure))
      (is (equal '(1 2) (mapcar #'test-failure-tag (composite-failure-failures c))))
      (is (search "All 2 alternatives failed" (princ-to-string c))))))

(test try-in-order.sequential-alternatives
  (let ((order '()))
    (is (eq :second (try-in-order (progn (push 1 order) (fail 'test-failure))
                                  (progn (push 2 order) :second)
                                  (progn (push 3 order) :third))))
    (is (equal '(2 1) order))
    (signals composite-failure (try-in-order (fail "a") (fail "b")))
    (signals division-by-zero (try-in-order (/ 1 (length (list))) :never))))

;;; failure handling and retries

(test retry.hundred-retries
  (with-timeout-and-leak-check (20)
    (let ((attempts 0) (cleanups (make-counter)))
      (is (eq :finally
              (with-retry-counters ((tries 100))
                (with-failure-handling
                    ((test-failure (e) (declare (ignore e)) (do-retry tries (retry))))
                  (incf attempts)
                  (let ((waiting (make-fluent :value nil)))
                    (pursue (unwind-protect (progn (setf (value waiting) t) (wait-for (never)))
                              (bump cleanups))
                            (progn (wait-for waiting)
                                   (if (<= attempts 100) (fail 'test-failure) :finally))))))))
      (is (= 101 attempts))
      (is (= 101 (counter-n cleanups))))
    ;; exhausted counters let the failure through
    (let ((attempts 0))
      (signals test-failure
        (with-retry-counters ((tries 2))
          (with-failure-handling
              ((test-failure (e) (declare (ignore e)) (do-retry tries (retry))))
            (incf attempts)
            (fail 'test-failure))))
      (is (= 3 attempts)))))

(test retry.handler-return-and-decline
  (is (eq :returned (with-failure-handling ((test-failure (e) (declare (ignore e))
                                              (return :returned)))
                      (fail 'test-failure))))
  (signals test-failure
    (with-failure-handling ((test-failure (e) (declare (ignore e)) :declined))
      (fail 'test-failure)))
  (is (= 3 (with-failure-handling ((test-failure (e) (declare (ignore e)) (retry))) 3))))

(test retry.bad-use-is-typed
  (signals retry-outside-handler (retry))
  (signals invalid-argument (with-retry-counters ((n -1)) n))
  (signals invalid-argument (do-retry 3 :x))
  (signals invalid-argument (fail 'error))
  (signals invalid-argument (fail 42))
  (signals invalid-timeout (with-timeout (-1) :x))
  (signals invalid-timeout (with-timeout ("1") :x)))

(test fail.forms
  (let ((c (handler-case (fail "bad ~A" 7) (plan-failure (c) c))))
    (is (typep c 'simple-plan-failure))
    (is (string= "bad 7" (princ-to-string c))))
  (is (typep (handler-case (fail) (plan-failure (c) c)) 'simple-plan-failure))
  (is (eq :x (test-failure-tag (handler-case (fail 'test-failure :tag :x)
                                 (test-failure (c) c)))))
  (is (eq :propagated (handler-case (progn (ignore-errors (fail "not an error")) :swallowed)
                         (plan-failure () :propagated)))
      "IGNORE-ERRORS must not swallow a plan failure"))

(test with-timeout.fails-and-passes
  (with-timeout-and-leak-check (10)
    (let ((cleanups (make-counter)))
      (let ((c (handler-case (with-timeout (0.02)
                               (unwind-protect (sleep 10) (bump cleanups)))
                 (plan-failure (c) c))))
        (is (typep c 'timeout-failure))
        (is (= 1 (counter-n cleanups))))
      (is (eq :quick (with-timeout (5) :quick))))))

;;; tasks, task variables, events

(define-task-variable *robot-under-test* :none "A task variable for the tests.")

(test tasks.variables-are-inherited
  (with-timeout-and-leak-check (10)
    (let ((*robot-under-test* :pr2) (events '()) (lock (sb-thread:make-mutex)))
      (let ((*event-sinks* (list (lambda (e) (sb-thread:with-mutex (lock) (push e events))))))
        (let (a b)
          (par (progn (sleep 0.01) (setf a *robot-under-test*))
               (setf b *robot-under-test*))
          (is (eq :pr2 a))
          (is (eq :pr2 b)))
        (is (member '*robot-under-test* (task-variables)))
        (par :a (emit-event :from-child :x 1)))
      (is (find :from-child events :key #'second)))))

(test tasks.tree-and-events
  (with-timeout-and-leak-check (10)
    (let ((events '()) (lock (sb-thread:make-mutex)))
      (let ((*event-sinks* (list (lambda (e) (sb-thread:with-mutex (lock) (push e events))))))
        (top-level
          (let ((root (current-task)))
            (is (equal '(top-level) (task-name root)))
            (let (a b)
              (par (setf a (current-task)) (setf b (current-task)))
              (is (eq root (task-parent a)))
              (is (eq root (task-parent b)))
              (is (equal '(:par 1) (task-name b)))
              (is (eq :succeeded (task-status b))))
            (with-failure-handling ((test-failure (e) (declare (ignore e)) (return nil)))
              (pursue (fail 'test-failure) (sleep 10))))))
      (let ((kinds (mapcar #'second events)))
        (is (member :task-start kinds))
        (is (member :task-end kinds))
        (is (member :failure kinds))))))

(test tasks.no-thread-left-after-failures
  (let ((before (length (live-threads))))
    (dotimes (i 200)
      (ignore-errors
       (handler-case (par (sleep 1) (fail "x") (wait-for (never)))
         (plan-failure () nil))))
    (is (= before (length (live-threads))))))
