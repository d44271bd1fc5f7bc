;;;; Voting over classified contacts: when is an offset class trusted?
;;;;
;;;; The thesis (listing 8, lines 12-23) counts results and adjusts when one
;;;; class holds over 50 % once at least 3 results exist; it forgets all
;;;; results after 10.  Two sequential alternatives decide sooner when the
;;;; evidence is clear and later when it is not: plurality (the leader is
;;;; ahead of the runner-up by a margin) and Bayesian (the posterior of one
;;;; class under a symmetric confusion model passes a threshold).

(in-package #:assembly.plans)

(defclass voter ()
  ((counts :initform (make-hash-table) :reader voter-counts
           :documentation "Class → number of results since the last reset."))
  (:documentation "Accumulates offset classes and says when one is trusted.
Not thread-safe: one plan owns a voter."))

(defgeneric voter-add (voter class)
  (:documentation "Record the classified result CLASS (one of
+OFFSET-CLASSES+; NIL is ignored) in VOTER.  Returns the trusted class when
the evidence now suffices (and resets VOTER), else NIL."))

(defgeneric voter-reset (voter)
  (:documentation "Forget every result VOTER holds.")
  (:method ((v voter)) (clrhash (voter-counts v)) v))

(defun voter-total (voter)
  "The number of results VOTER holds."
  (loop for n being the hash-values of (voter-counts voter) sum n))

(defun %count (voter class) (gethash class (voter-counts voter) 0))

(defun %leader (voter)
  "The class with most results and its count, then the runner-up's count."
  (let ((best nil) (best-n 0) (second-n 0))
    (dolist (c +offset-classes+)
      (let ((n (%count voter c)))
        (cond ((> n best-n) (setf second-n best-n best c best-n n))
              ((> n second-n) (setf second-n n)))))
    (values best best-n second-n)))

;;; The thesis' dominance voting.

(defclass dominance-voter (voter)
  ((min-results :initarg :min-results :reader min-results)
   (max-results :initarg :max-results :reader max-results)
   (fraction :initarg :fraction :reader fraction))
  (:documentation "Listing 8: trust CLASS once at least MIN-RESULTS exist and
CLASS holds more than FRACTION of them; reset after more than MAX-RESULTS."))

(defun make-dominance-voter (&key (min-results 3) (max-results 10) (fraction 0.5d0))
  "The thesis' voter: after each result, when at least MIN-RESULTS (3) exist
and the new result's class holds more than FRACTION (50 %) of them, trust it;
when more than MAX-RESULTS (10) exist without that, forget them all."
  (make-instance 'dominance-voter :min-results min-results
                                  :max-results max-results :fraction fraction))

(defmethod voter-add ((v dominance-voter) class)
  (when class
    (incf (gethash class (voter-counts v) 0))
    (let ((total (voter-total v)))
      (cond ((and (>= total (min-results v))
                  (> (/ (%count v class) total) (fraction v)))
             (voter-reset v) class)
            ((> total (max-results v)) (voter-reset v) nil)
            (t nil)))))

;;; Sequential plurality voting.

(defclass plurality-voter (voter)
  ((margin :initarg :margin :reader margin)
   (max-results :initarg :max-results :reader max-results))
  (:documentation "Trust the leading class once it leads the runner-up by
MARGIN results; forget everything after MAX-RESULTS."))

(defun make-plurality-voter (&key (margin 2) (max-results 10))
  "A sequential plurality voter: the leader is trusted as soon as it is
MARGIN results ahead of the runner-up (two agreeing contacts by default,
where the thesis needs at least three); reset after MAX-RESULTS."
  (make-instance 'plurality-voter :margin margin :max-results max-results))

(defmethod voter-add ((v plurality-voter) class)
  (when class
    (incf (gethash class (voter-counts v) 0))
    (multiple-value-bind (leader n second) (%leader v)
      (cond ((>= (- n second) (margin v)) (voter-reset v) leader)
            ((>= (voter-total v) (max-results v)) (voter-reset v) nil)
            (t nil)))))

;;; Sequential Bayesian voting.

(defclass bayes-voter (voter)
  ((accuracy :initarg :accuracy :reader accuracy)
   (threshold :initarg :threshold :reader threshold)
   (log-posterior :initform (make-hash-table) :reader %log-posterior))
  (:documentation "A posterior over the four classes under the model: the
classifier answers the true class with probability ACCURACY and each other
class with (1 − ACCURACY)/3.  Trusts a class once its posterior reaches
THRESHOLD."))

(defun make-bayes-voter (&key (accuracy 0.7d0) (threshold 0.95d0))
  "A sequential Bayesian voter with a uniform prior; see BAYES-VOTER.  With
the defaults two agreeing results give 0.94 and three 0.99, while a
disagreeing result costs as much as an agreeing one gains."
  (unless (< 0.25d0 accuracy 1d0)
    (error 'invalid-argument :name 'accuracy :value accuracy
                             :expected "a probability above 0.25 and below 1"))
  (unless (< 0d0 threshold 1d0)
    (error 'invalid-argument :name 'threshold :value threshold
                             :expected "a probability in (0, 1)"))
  (voter-reset (make-instance 'bayes-voter :accuracy (ensure-double accuracy)
                                           :threshold (ensure-double threshold))))

(defmethod voter-reset ((v bayes-voter))
  (call-next-method)
  (dolist (c +offset-classes+) (setf (gethash c (%log-posterior v)) 0d0))
  v)

(defun voter-posterior (voter)
  "For a Bayesian VOTER, a plist class → posterior probability."
  (let* ((lp (%log-posterior voter))
         (m (loop for c in +offset-classes+ maximize (gethash c lp)))
         (z (loop for c in +offset-classes+ sum (exp (- (gethash c lp) m)))))
    (loop for c in +offset-classes+
          append (list c (/ (exp (- (gethash c lp) m)) z)))))

(defmethod voter-add ((v bayes-voter) class)
  (when class
    (incf (gethash class (voter-counts v) 0))
    (let ((hit (log (accuracy v))) (miss (log (/ (- 1 (accuracy v)) 3))))
      (dolist (c +offset-classes+)
        (incf (gethash c (%log-posterior v)) (if (eq c class) hit miss))))
    (let ((post (voter-posterior v)))
      (loop for (c p) on post by #'cddr
            when (>= p (threshold v))
              do (voter-reset v) (return c)))))
