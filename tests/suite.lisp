;;;; The root FiveAM suite and the runner `make test' uses.
;;;;
;;;; Each layer's tests live in tests/<layer>.lisp, in a package of their own
;;;; (assembly.tests.<layer>), in a suite that is :IN ALL.  Shared test
;;;; helpers (timeouts, thread-leak checks) live here.

(defpackage #:assembly.tests
  (:use #:cl)
  (:export #:all #:ros #:run-all #:with-timeout-and-leak-check
           #:live-threads #:approx= #:*test-timeout*))

(in-package #:assembly.tests)

(fiveam:def-suite all :description "Every suite of the assembly library.")
(fiveam:def-suite ros :description "ROS integration tests (need roscore).")

(defvar *test-timeout* 60 "Default seconds a guarded test may take.")

(defun approx= (a b &optional (tolerance 1d-9))
  "True when the reals A and B differ by at most TOLERANCE."
  (<= (abs (- a b)) tolerance))

(defun live-threads ()
  "The threads other than the finalizer/system threads, as a list."
  (remove-if (lambda (th)
               (let ((name (bt:thread-name th)))
                 (or (not (bt:thread-alive-p th))
                     (and (stringp name)
                          (or (search "finalizer" name)
                              (search "ros" name :test #'char-equal)
                              (search "lparallel" name))))))
             (bt:all-threads)))

(defun call-with-timeout-and-leak-check (seconds thunk)
  ;; Runs THUNK in the test thread (so FiveAM records its checks) under an
  ;; SBCL deadline-free timer; afterwards asserts no new thread survived.
  (let ((before (live-threads))
        (result nil))
    (handler-case
        (sb-ext:with-timeout seconds
          (setf result (funcall thunk)))
      (sb-ext:timeout ()
        (fiveam:fail "timed out after ~A s" seconds)))
    ;; Give exiting threads a bounded chance to finish (join, not sleep).
    (dolist (th (set-difference (live-threads) before))
      (ignore-errors
       (handler-case (sb-ext:with-timeout 2 (bt:join-thread th))
         (sb-ext:timeout () nil))))
    (let ((leaked (set-difference (live-threads) before)))
      (fiveam:is (null leaked) "leaked threads: ~S" leaked))
    result))

(defmacro with-timeout-and-leak-check ((&optional (seconds '*test-timeout*)) &body body)
  "Run BODY in the test thread; fail the test when it takes longer than SECONDS
or when a thread started during BODY is still alive afterwards."
  `(call-with-timeout-and-leak-check ,seconds (lambda () ,@body)))

(defun count-results (results)
  (let ((pass 0) (fail 0) (skip 0))
    (dolist (r results)
      (typecase r
        (fiveam::test-passed (incf pass))
        (fiveam::test-skipped (incf skip))
        (t (incf fail))))
    (values pass fail skip)))

(defun run-all (&key (suite :all) (summary t))
  "Run the root suite (SUITE :ALL) or the ROS suite (SUITE :ROS), explain the
failures, and print the summary line `N passed, N failed, N skipped'.
Returns true when nothing failed."
  (let* ((results (let ((fiveam:*on-error* nil) (fiveam:*on-failure* nil))
                    (fiveam:run (if (eq suite :ros) 'ros 'all))))
         (failures (remove-if (lambda (r) (typep r '(or fiveam::test-passed
                                                       fiveam::test-skipped)))
                              results)))
    (when failures
      (format t "~&~%Failures:~%")
      (fiveam:explain! failures))
    (multiple-value-bind (pass fail skip) (count-results results)
      (when summary
        (format t "~&~D passed, ~D failed, ~D skipped~%" pass fail skip))
      (finish-output)
      (zerop fail))))
