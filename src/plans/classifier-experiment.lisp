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

(defun %wrench-difference (a b)
  "The TASK-WRENCH B − A (component-wise)."
  (make-task-wrench :fx (- (task-wrench-fx b) (task-wrench-fx a))
                    :fy (- (task-wrench-fy b) (task-wrench-fy a))
                    :fz (- (task-wrench-fz b) (task-wrench-fz a))
                    :tx (- (task-wrench-tx b) (task-wrench-tx a))
                    :ty (- (task-wrench-ty b) (task-wrench-ty a))
                    :tz (- (task-wrench-tz b) (task-wrench-tz a))))

(defun %below (traj z) (remove-if-not (lambda (p) (< (z (origin p)) z)) traj))

(defun classifier-trial (&key (scenario :chassis-on-holder) (class :+x-off) (magnitude 0.01d0)
                              (sensor :ideal) (seed 0) (jitter 0.25d0) record-trace
                              (retare-height 0.002d0) (low-force 1.5d0) (high-force 5d0)
                              (samples 10) (settle 0.2d0))
  "Put the gripper MAGNITUDE metres off its goal in the direction CLASS (plus
a random sideways JITTER fraction) and push down until contact (2 N).  The
thesis heuristic classifies one frame of that contact.  The improved
classifier then lifts RETARE-HEIGHT, re-tares the sensor in the push pose,
pushes again to LOW-FORCE and presses on to HIGH-FORCE (N), averaging
SAMPLES frames after SETTLE seconds at each level, and takes the centre of
pressure from the difference of the two windows (slope of torque over force
across the loading transient: constant biases cancel).
Returns a plist :TRUE :HEURISTIC :COP (classes or NIL), :OFFSET (the
gripper's true offset), :ESTIMATE (DX . DY), :FZ and :TRACE."
  (let* ((rs (sb-ext:seed-random-state seed))
         (off (%class-offset class magnitude))
         (side (* magnitude jitter (- (random 2d0 rs) 1d0)))
         (gripper-off (if (member class '(:+x-off :-x-off))
                          (cons (car off) side) (cons side (cdr off))))
         ;; the gripper off by +d is the target off by -d from its belief
         (target-off (cons (- (car gripper-off)) (- (cdr gripper-off))))
         (rig (if (eq scenario :thesis-box)
                  (thesis-rig target-off)
                  (airplane-step-rig scenario target-off)))
         (sign (getf rig :contact-sign)))
    (with-trial-world (robot belief rig :sensor sensor :seed seed)
      (multiple-value-bind (traj reference) (rig-push-trajectory rig)
        (let ((contact nil) (trace nil) (result (list :true class :offset gripper-off)))
          (flet ((contact-on (poses force)
                   (handler-case (progn (move-until-contact poses (contact-fluent force)) nil)
                     (force-detected (e) (force-detected-pose e))))
                 (ref ()
                   ;; torques about where the contact should be, relative
                   ;; to the sensor origin (not the tool point)
                   (sensor-relative-reference reference (gripper-pose robot)
                                              (sensor-frame-pose robot))))
            (reach (first traj) :collision-mode :allow-all)
            (tare-sensor :robot robot)
            (setf contact (contact-on (rest traj) 2d0))
            (when (null contact)
              (return-from classifier-trial
                (list* :contact nil :heuristic nil :cop nil :trace nil result)))
            (when record-trace
              (setf trace (%record-trace (robot-wrench-fluent robot) robot 0.5d0)))
            (robot-sleep robot 0.3d0)
            (let* ((r (ref))
                   (single (task-wrench-about (current-task-wrench) (car r) (cdr r))))
              (setf result (list* :heuristic (heuristic-classify single :contact-sign sign)
                                  :trace trace result)))
            ;; the improved reading: re-tare just above the contact, load twice
            (let* ((cz (z (origin contact)))
                   (above (translate-pose contact :z retare-height)))
              (retract-to above)
              (tare-sensor :robot robot)
              (let ((again (contact-on (%below traj (z (origin above))) low-force)))
                (if (null again)
                    (setf result (list* :cop nil result))
                    (let* ((lever (contact-lever))
                           (r (ref))
                           (w1 (progn (robot-sleep robot settle)
                                      (task-wrench-about (sample-task-wrench samples) (car r) (cdr r))))
                           (w2 (progn (press-until (%below traj cz) high-force)
                                      (robot-sleep robot settle)
                                      (task-wrench-about (sample-task-wrench samples) (car r) (cdr r))))
                           (slope (%wrench-difference w1 w2)))
                      (multiple-value-bind (dx dy)
                          (cop-offset-estimate slope :lever lever :contact-sign sign)
                        (multiple-value-bind (ax ay)
                            (cop-offset-estimate w2 :lever lever :contact-sign sign)
                          (setf result
                                (list* :cop (and ax (vector->offset-class ax ay))
                                       :cop-slope (and dx (> (task-wrench-fz slope) 0.5d0)
                                                       (vector->offset-class dx dy))
                                       :cop-low (multiple-value-bind (lx ly)
                                                    (cop-offset-estimate w1 :lever lever :contact-sign sign)
                                                  (and lx (vector->offset-class lx ly)))
                                       :estimate (and ax (cons ax ay))
                                       :fz (task-wrench-fz w2)
                                       result)))))))))
          result)))))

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
