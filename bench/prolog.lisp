;;;; Benchmark of the Prolog-lite engine and designator resolution.
;;;;   scripts/bench prolog [--json FILE] [--iterations N] [--runs N] [--no-swipl]
;;;; lips: logical inferences per second on naive reverse of a 30-element
;;;; list (496 inferences per reverse, the classic count).
;;;; resolve_touch_action_us: resolving a touching action designator into its
;;;; three complete motions (reference of the action and of each motion).
;;;; lips_swipl: the same naive reverse in SWI-Prolog when swipl is installed.

(quiet-load "assembly/designators")

(defpackage #:assembly.bench.prolog
  (:use #:cl #:assembly.prolog #:assembly.designators)
  (:shadowing-import-from #:assembly.prolog #:fail))

(in-package #:assembly.bench.prolog)

(def-fact-group bench-nrev ()
  (<- (app () ?l ?l))
  (<- (app (?h . ?t) ?l (?h . ?r)) (app ?t ?l ?r))
  (<- (nrev () ()))
  (<- (nrev (?h . ?t) ?r) (nrev ?t ?rt) (app ?rt (?h) ?r)))

(defparameter +inferences-per-nrev30+ 496)

(defun lips-run (iterations)
  (let ((list (loop for i below 30 collect i))
        (t0 (assembly.core:monotonic-seconds)))
    (dotimes (i iterations)
      (unless (prolog `(nrev ,list ?r)) (error "nrev failed")))
    (let ((dt (- (assembly.core:monotonic-seconds) t0)))
      (/ (* iterations +inferences-per-nrev30+) dt))))

(defun touch-resolution-us (samples)
  (let ((times '()))
    (with-memory-world ((list (list :holder :holder
                                    (assembly.transforms:make-pose
                                     (assembly.transforms:make-3d-vector 1 0 0.5)
                                     (assembly.transforms:make-identity-rotation)))))
      (dotimes (i (+ samples 100))
        (let ((t0 (assembly.core:monotonic-microseconds))
              (action (an action (type touching) (object (an object (name holder)))
                        (direction +x))))
          (destructuring-bind (fn &rest motions) (reference action)
            (declare (ignore fn))
            (dolist (m motions) (reference m)))
          (when (>= i 100)              ; the first 100 warm up
            (push (- (assembly.core:monotonic-microseconds) t0) times)))))
    times))

(defparameter +swipl-program+ "
app([], L, L).
app([H|T], L, [H|R]) :- app(T, L, R).
nrev([], []).
nrev([H|T], R) :- nrev(T, RT), app(RT, [H], R).
loop(0) :- !.
loop(N) :- numlist(1, 30, L), nrev(L, _), M is N - 1, loop(M).
main :- N = ~D, statistics(cputime, T0), loop(N), statistics(cputime, T1),
        T is T1 - T0, LIPS is N * 496 / T, format('~~w~~n', [LIPS]).
")

(defun swipl-lips (iterations)
  (let ((swipl (ignore-errors (uiop:run-program '("sh" "-c" "command -v swipl")
                                                :output '(:string :stripped t)))))
    (when (and swipl (plusp (length swipl)))
      (uiop:with-temporary-file (:pathname file :type "pl" :stream out :direction :output)
        (format out +swipl-program+ iterations)
        :close-stream
        (let ((output (uiop:run-program (list swipl "-q" "-O" "-g" "main" "-t" "halt"
                                              (namestring file))
                                        :output '(:string :stripped t))))
          (let ((*read-default-float-format* 'double-float))
            (coerce (read-from-string output) 'double-float)))))))

(defun main ()
  (let* ((options (assembly.core:parse-command-line
                   (assembly.core:script-args)
                   '((:json :string nil) (:iterations :integer 4000) (:runs :integer 5)
                     (:samples :integer 2000) (:no-swipl :flag nil))))
         (iterations (getf options :iterations)))
    (lips-run 200)                      ; warm-up
    (let* ((runs (loop repeat (getf options :runs) collect (lips-run iterations)))
           (lips (assembly.core:percentile runs 50))
           (best (reduce #'max runs))
           (times (touch-resolution-us (getf options :samples)))
           (p50 (assembly.core:percentile times 50))
           (p99 (assembly.core:percentile times 99))
           (swipl (unless (getf options :no-swipl)
                    (let ((r (loop repeat (getf options :runs)
                                   collect (swipl-lips (* 10 iterations)))))
                      (when (every #'realp r) (assembly.core:percentile r 50))))))
      (format t "~&prolog benchmark (2 shared cores: timings are noisy)~%")
      (format t "~&  ~38A ~14,0F  (median of ~D runs of ~D nrev30; best ~,0F)~%"
              "lips (naive reverse, 30 elements)" lips (length runs) iterations best)
      (if swipl
          (format t "~&  ~38A ~14,0F  (ours / swipl = ~,3F)~%" "lips_swipl" swipl (/ lips swipl))
          (format t "~&  ~38A ~14A~%" "lips_swipl" "not measured"))
      (format t "~&  ~38A ~14D  (p99 ~D us, ~D samples)~%"
              "resolve_touch_action_us (median)" p50 p99 (length times))
      (format t "~&  targets: lips >= 500000 ~:[MISSED~;met~]; resolve <= 200 us ~:[MISSED~;met~]~%"
              (>= lips 500000) (<= p50 200))
      (when (getf options :json)
        (assembly.core:write-json-file
         (getf options :json)
         (list :lips lips :lips_best best :lips_runs runs :nrev_iterations iterations
               :lips_swipl swipl :lips_ratio (and swipl (/ lips swipl))
               :resolve_touch_action_us p50 :resolve_touch_action_us_p99 p99
               :resolve_samples (length times)))))))

(main)
