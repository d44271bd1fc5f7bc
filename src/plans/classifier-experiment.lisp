;;;; The offset-classifier experiment (thesis Table 4.2, Fig. 4.5, App. A):
;;;; one trial pushes a held part down with its gripper off the goal in a
;;;; known direction and classifies the wrench; confusion matrices and
;;;; accuracies summarise a batch.

(in-package #:assembly.plans)

;;; Classifier trials (Table 4.2, Fig. 4.5, App. A)

(defparameter *classifier-scenarios*
  '(:thesis-box :chassis-on-holder :bottom-wing-on-chassis :underbody-on-bottom-wing
    :upper-body-on-underbody :bolt-through-rear)
  "The scenarios of the classifier experiment: the thesis' Gazebo rig and the
five airplane steps of Fig. 4.2 / Appendix A.")

(defun %class-offset (class magnitude)
  (multiple-value-bind (dx dy) (offset-class-vector class)
    (cons (* dx magnitude) (* dy magnitude))))

(defun classifier-trial (&key (scenario :chassis-on-holder) (class :+x-off) (magnitude 0.01d0)
                              (sensor :ideal) (seed 0) (jitter 0.25d0) record-trace)
  "Put the gripper MAGNITUDE metres off its goal in the direction CLASS (plus
a random sideways JITTER fraction), push down until contact, press, settle
and classify the wrench with the thesis heuristic and the CoP classifier.
Returns a plist :TRUE :HEURISTIC :COP (classes or NIL) and :TRACE."
  (let* ((rs (sb-ext:seed-random-state seed))
         (off (%class-offset class magnitude))
         (side (* magnitude jitter (- (random 2d0 rs) 1d0)))
         (gripper-off (if (member class '(:+x-off :-x-off))
                          (cons (car off) side) (cons side (cdr off))))
         ;; the gripper off by +d is the target off by -d from its belief
         (target-off (cons (- (car gripper-off)) (- (cdr gripper-off))))
         (rig (if (eq scenario :thesis-box)
                  (thesis-rig target-off)
                  (airplane-step-rig scenario target-off))))
    (with-trial-world (robot belief rig :sensor sensor :seed seed)
      (multiple-value-bind (traj reference) (rig-push-trajectory rig)
       (let* ((defaults (%method-defaults :cop))
             (contact nil) (trace nil))
        (reach (first traj) :collision-mode :allow-all)
        (tare-sensor :robot robot)
        (handler-case (move-until-contact (rest traj) (contact-fluent (getf defaults :trigger)))
          (force-detected (e) (setf contact (force-detected-pose e))))
        (if (null contact)
            (list :true class :heuristic nil :cop nil :trace nil :contact nil)
            (progn
              (when (getf defaults :press)
                (press-until (remove-if-not (lambda (p) (< (z (origin p)) (z (origin contact)))) traj)
                             (getf defaults :press)))
              (when record-trace
                (setf trace (%record-trace (robot-wrench-fluent robot) robot 0.5d0)))
              (robot-sleep robot (getf defaults :settle))
              (let* ((lever (contact-lever))
                     (single (task-wrench-about (current-task-wrench)
                                                (car reference) (cdr reference)))
                     (window (task-wrench-about (sample-task-wrench (getf defaults :samples))
                                                (car reference) (cdr reference)))
                     (sign (getf rig :contact-sign)))
                (list :true class :contact t
                      :heuristic (heuristic-classify single :contact-sign sign)
                      :cop (cop-classify window :lever lever :contact-sign sign)
                      :trace trace)))))))))

(defun confusion-matrix (pairs &key (classes +offset-classes+))
  "Rows of counts: for each true class (in CLASSES order) how often each
class, then NIL (no decision), was predicted.  PAIRS: (true . predicted)."
  (loop for true in classes
        collect (append (loop for pred in classes
                              collect (count-if (lambda (p) (and (eq (car p) true) (eq (cdr p) pred)))
                                                pairs))
                        (list (count-if (lambda (p) (and (eq (car p) true) (null (cdr p)))) pairs)))))

(defun matrix-accuracy (matrix)
  "Diagonal over total of a confusion MATRIX (NIL predictions count as wrong)."
  (let ((total (reduce #'+ (mapcar (lambda (row) (reduce #'+ row)) matrix)))
        (diag (loop for row in matrix for i from 0 sum (nth i row))))
    (if (zerop total) 0d0 (/ diag (float total 1d0)))))
