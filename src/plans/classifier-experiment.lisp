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

(defun %below (traj z) (remove-if-not (lambda (p) (< (z (origin p)) z)) traj))

;;; The probing classifier in a trial (probe-classifier.lisp)

(defvar *contact-models* (make-hash-table :test 'equalp)
  "Contact models by believed geometry: every trial of a scenario shares one.")
(defvar *contact-models-lock* (bt:make-lock "contact-models"))

(defparameter *probe-settings* '(:confidence 0.8d0 :max-probes 3)
  "The probing classifier stops probing once one offset class has posterior
probability :CONFIDENCE, or after :MAX-PROBES extra pushes.")

(defun %rig-object (rig name) (find name (getf rig :objects) :key (lambda (o) (getf o :name))))

(defun rig-probe-shifts (rig)
  "The sideways shifts (SX . SY) a probe push may make: 1.5, 3 and 4.5
times the rig's clearance along ±x and ±y (3, 6 and 9 mm on the airplane)."
  (let ((c (ensure-double (getf rig :clearance))))
    (loop for k in (list (* 1.5d0 c) (* 3d0 c) (* 4.5d0 c))
          append (list (cons k 0d0) (cons (- k) 0d0) (cons 0d0 k) (cons 0d0 (- k))))))

(defun rig-contact-model (rig)
  "The CONTACT-MODEL of RIG's believed geometry — the held part seated on
the target at its believed pose — on a grid of half the clearance, wide
enough for the search radius plus the largest probe shift; shared between
trials with the same geometry (safe from several threads)."
  (let* ((c (ensure-double (getf rig :clearance)))
         (held (%rig-object rig (getf rig :held)))
         (target (%rig-object rig (getf rig :target)))
         (seat (transform-pose (pose->transform (getf rig :believed-target)) (getf rig :goal)))
         (radius (+ (ensure-double (getf rig :search-radius)) (* 5 c)))
         (key (list (getf held :shape) seat (getf target :shape) (getf rig :believed-target) radius)))
    (or (bt:with-lock-held (*contact-models-lock*) (gethash key *contact-models*))
        (let ((model (make-contact-model (getf held :shape) seat (getf target :shape)
                                         (getf rig :believed-target)
                                         :radius radius :cell (/ c 2) :sample (/ c 4)
                                         :extent (* 30 c))))
          (bt:with-lock-held (*contact-models-lock*)
            (setf (gethash key *contact-models*) model))))))

(defun %probe-reading (w lever z)
  (multiple-value-bind (rx ry) (centre-of-pressure w :lever lever)
    (if rx (list :contact z rx ry) (list :none))))

(defun classifier-trial (&key (scenario :chassis-on-holder) (class :+x-off) (magnitude 0.01d0)
                              (sensor :ideal) (seed 0) (jitter 0.25d0) record-trace
                              (retare-height 0.002d0) (low-force 1.5d0) (high-force 5d0)
                              (samples 10) (settle 0.2d0) (probe t))
  "Put the gripper MAGNITUDE metres off its goal in the direction CLASS (plus
a random sideways JITTER fraction) and push down as the thesis did: until
contact (1 N), pressing on to 3 N, settling 0.3 s; the thesis heuristic
classifies one frame of that contact.  The improved
classifier then lifts RETARE-HEIGHT, re-tares the sensor in the push pose
(no bias from the reach or the tare pose), pushes again to LOW-FORCE,
presses on to HIGH-FORCE (N) and, after SETTLE seconds, takes the centre of
pressure (with the friction correction over the lever arm) from the mean of
SAMPLES frames.
The thesis heuristic reads the raw torques about the sensor (:HEURISTIC)
and, beside it, about the expected contact (:HEURISTIC-REF).
Returns a plist :TRUE :HEURISTIC :HEURISTIC-REF :COP (classes or NIL), :OFFSET (the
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
         (sign (getf rig :contact-sign))
         (thesis (%method-defaults :thesis)))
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
            ;; the thesis' push: contact at 1 N, press on to 3 N (listing 8)
            (setf contact (contact-on (rest traj) (getf thesis :trigger)))
            (when (null contact)
              (return-from classifier-trial
                (append (and probe
                             (%probe-trial rig traj nil (list :none) #'contact-on #'ref
                                           :low-force low-force :high-force high-force
                                           :samples samples :settle settle))
                        (list* :contact nil :heuristic nil :cop nil :trace nil result))))
            (press-until (%below traj (z (origin contact))) (getf thesis :press))
            (when record-trace
              (setf trace (%record-trace (robot-wrench-fluent robot) robot 0.5d0)))
            (robot-sleep robot (getf thesis :settle))
            ;; the thesis read one frame's torques about the sensor (listing
            ;; 4); the same frame about the expected contact is shown beside
            (let* ((r (ref))
                   (raw (current-task-wrench))
                   (about (task-wrench-about raw (car r) (cdr r))))
              (setf result (list* :heuristic (heuristic-classify raw :contact-sign sign)
                                  :heuristic-ref (heuristic-classify about :contact-sign sign)
                                  :trace trace result)))
            ;; the improved reading: re-tare just above the contact, push again
            (let* ((cz (z (origin contact)))
                   (above (translate-pose contact :z retare-height)))
              (retract-to above)
              (tare-sensor :robot robot)
              (let ((again (contact-on (%below traj (z (origin above))) low-force)))
                (if (null again)
                    (setf result (list* :cop nil result))
                    (let* ((lever (contact-lever))
                           (r (ref))
                           (w (progn (press-until (%below traj cz) high-force)
                                     (robot-sleep robot settle)
                                     (task-wrench-about (sample-task-wrench samples)
                                                        (car r) (cdr r)))))
                      (multiple-value-bind (dx dy)
                          (cop-offset-estimate w :lever lever :contact-sign sign)
                        (setf result
                              (list* :cop (and dx (> (task-wrench-fz w) low-force)
                                               (vector->offset-class dx dy))
                                     :estimate (and dx (cons dx dy))
                                     :fz (task-wrench-fz w)
                                     result)))
                      (when probe
                        (setf result
                              (append (%probe-trial rig traj (getf result :cop)
                                                    ;; pressed and settled: heights compare
                                                    (%probe-reading w lever (z (origin (gripper-pose robot))))
                                                    #'contact-on #'ref
                                                    :low-force low-force :high-force high-force
                                                    :samples samples :settle settle)
                                      result))))))))
          result)))))

(defun %probe-trial (rig traj cop-class first-reading contact-on ref
                     &key low-force high-force samples settle (robot *robot*))
  "The probing classifier after the re-tared push (FIRST-READING): keep
COP-CLASS when its centre of pressure lies at least twice the rig's
clearance from the part's axis, or when the believed geometry gives it
probability :CONFIDENCE of *PROBE-SETTINGS*; else probe — lift the rig's hop, shift sideways by the
most telling of RIG-PROBE-SHIFTS, re-tare, push, press, read — until one
class is that probable.  Returns (:PROBE class :PROBE-P p :PROBE-PUSHES n
:PROBE-SHIFTS shifts), N counting the re-tared push."
  (let ((confidence (getf *probe-settings* :confidence 0.8d0))
        (max-probes (getf *probe-settings* :max-probes 3)))
    (let* ((belief (probe-belief-observe
                    (make-probe-belief (rig-contact-model rig) :radius (getf rig :search-radius))
                    0d0 0d0 first-reading))
           (classes (probe-belief-classes belief))
           (pushes 1) (shifts '()))
      (if (and cop-class
               (or (>= (getf classes cop-class) confidence)
                   ;; a contact further than twice the clearance from the
                   ;; part's axis is the part's own feature on the target's
                   ;; edge: the plain reading stands, no probe
                   (>= (sqrt (+ (expt (third first-reading) 2) (expt (fourth first-reading) 2)))
                       (* 2 (ensure-double (getf rig :clearance))))))
          (list :probe cop-class :probe-p (getf classes cop-class) :probe-pushes 1 :probe-shifts '())
          (let ((hop (ensure-double (getf rig :hop 0.012d0))))
            (loop repeat max-probes
                  while (< (nth-value 1 (probe-belief-best belief)) confidence)
                  do (let* ((s (choose-probe-shift belief (set-difference (rig-probe-shifts rig) shifts
                                                                          :test #'equalp)))
                            (here (gripper-pose robot))
                            ;; up to the push's start height (a peg that went
                            ;; down beside the target must clear it), then aside
                            (up (translate-pose here :z (max hop (- (z (origin (first traj)))
                                                                    (z (origin here))))))
                            (aside (translate-pose (first traj) :x (car s) :y (cdr s)))
                            (path (rest (mapcar (lambda (p) (translate-pose p :x (car s) :y (cdr s)))
                                                traj))))
                       (retract-to up)
                       (retract-to aside)
                       (tare-sensor :robot robot)
                       (incf pushes)
                       (push s shifts)
                       (let ((c (funcall contact-on path low-force)))
                         (probe-belief-observe
                          belief (car s) (cdr s)
                          (if (null c)
                              (list :none)
                              (let* ((lever (contact-lever))
                                     (r (funcall ref)))
                                (press-until (%below path (z (origin c))) high-force)
                                (robot-sleep robot settle)
                                (%probe-reading (task-wrench-about (sample-task-wrench samples)
                                                                   (car r) (cdr r))
                                                lever (z (origin (gripper-pose robot))))))))))
            (multiple-value-bind (class p) (probe-belief-best belief)
              (list :probe class :probe-p p :probe-pushes pushes
                    :probe-shifts (reverse shifts)
                    :probe-readings (probe-belief-observations belief))))))))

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

;;; The batch: jobs, table, figures and numbers

(defun %classifier-magnitudes (scenario)
  "Offsets (m) tried per direction: 0.3/0.6/0.9 m on the metre rig (thesis
§4.1.1), 5–20 mm on the airplane (2 mm clearance per side)."
  (if (eq scenario :thesis-box) '(0.3d0 0.6d0 0.9d0) '(0.005d0 0.01d0 0.015d0 0.02d0)))

(defun run-classifier-trials (scenarios &key (trials 5) (seed 1) (sensor :realistic)
                                             (workers (%kernel-workers)) (traces t))
  "Run CLASSIFIER-TRIAL for every scenario of SCENARIOS, offset class and
magnitude, TRIALS times each (seeds from SEED), over WORKERS lparallel
workers.  With TRACES the first trial of each offset records its force
trace.  Returns the trial plists, each with :SCENARIO and :MAGNITUDE added."
  (let ((jobs (loop for sc in scenarios
                    append (loop for class in +offset-classes+
                                 append (loop for m in (%classifier-magnitudes sc)
                                              append (loop for k below trials
                                                           collect (list sc class m k)))))))
    (run-trials (length jobs)
                (lambda (i)
                  (destructuring-bind (sc class m k) (nth i jobs)
                    (list* :scenario sc :magnitude m
                           (classifier-trial :scenario sc :class class :magnitude m
                                             :sensor sensor :seed (+ seed (* 1000 k) i)
                                             :record-trace (and traces (zerop k))))))
                :label "classifier" :workers workers)))

(defparameter +classifier-columns+
  '((:heuristic "thesis" "the thesis heuristic, one frame, torques about the sensor (listing 4)")
    (:heuristic-ref "thesis@ref" "the same heuristic on torques about the expected contact")
    (:cop "improved" "centre of pressure after re-taring in the push pose, pressed to >= 5 N, 10 frames")
    (:probe "probing" "improved, plus sideways probe pushes read through the believed geometry while no class has p >= 0.8"))
  "The classifiers the experiment compares: result key, column title, what it is.")

(defun %matrix-of (results key)
  (confusion-matrix (mapcar (lambda (r) (cons (getf r :true) (getf r key))) results)))

(defun %mean-pushes (results)
  "Mean pushes per classification of the probing classifier over RESULTS
(the re-tared push plus its probes; trials without a reading count 0)."
  (if (null results)
      0d0
      (/ (reduce #'+ results :key (lambda (r) (getf r :probe-pushes 0)))
         (float (length results) 1d0))))

(defun classifier-summary (results)
  "The numbers of Table 4.2 for RESULTS (from RUN-CLASSIFIER-TRIALS): a
plist with :SCENARIOS (per scenario: :SCENARIO :N and per classifier of
+CLASSIFIER-COLUMNS+ its accuracy and confusion matrix), :AIRPLANE and :ALL
(the same over the airplane scenarios, i.e. all but the metre rig, and over
everything)."
  (flet ((block-of (rs)
           (list* :pushes (%mean-pushes rs)
                  (loop for (key) in +classifier-columns+
                        for m = (%matrix-of rs key)
                        append (list key (list :accuracy (matrix-accuracy m) :confusion m))))))
    (let ((scenarios (remove-duplicates (mapcar (lambda (r) (getf r :scenario)) results)
                                        :from-end t))
          (airplane (remove :thesis-box results :key (lambda (r) (getf r :scenario)))))
      (list :scenarios (loop for sc in scenarios
                             for rs = (remove sc results :key (lambda (r) (getf r :scenario))
                                                         :test-not #'eq)
                             collect (list* :scenario sc :n (length rs) (block-of rs)))
            :airplane (list* :n (length airplane) (block-of airplane))
            :all (list* :n (length results) (block-of results))))))

(defun %accuracy (block key) (getf (getf block key) :accuracy))

(defun print-classifier-table (summary &key (stream *standard-output*))
  "Print SUMMARY (from CLASSIFIER-SUMMARY) as the readable Table 4.2."
  (format stream "~&~26A~{ ~11A~} ~5A ~A~%" "scenario" (mapcar #'second +classifier-columns+) "n"
          "pushes(probing)")
  (flet ((row (name block)
           (format stream "~&~(~26A~)~{ ~11,3F~} ~5D ~,2F~%" name
                   (loop for (key) in +classifier-columns+ collect (%accuracy block key))
                   (getf block :n) (getf block :pushes))))
    (dolist (b (getf summary :scenarios)) (row (getf b :scenario) b))
    (row "total, airplane" (getf summary :airplane))
    (row "total, all" (getf summary :all)))
  (format stream "~&thesis heuristic on the real robot: 0.261 0.227 0.750 0.387 0.659, total 0.486~%")
  (format stream "~&columns:~%~:{  ~*~A: ~A~%~}" (mapcar (lambda (c) (list (first c) (second c) (third c)))
                                                    +classifier-columns+))
  (format stream "~&airplane confusion, rows actual +x -x +y -y, columns +x -x +y -y none:~%")
  (loop for (key title) in +classifier-columns+
        do (format stream "  ~11A ~S~%" title (getf (getf (getf summary :airplane) key) :confusion))))

(defun classifier-figures (summary results dir)
  "Write Fig. 4.5 (airplane confusion matrices of the thesis heuristic, the
improved and the probing classifier) and Appendix A (per scenario, one force trace per
offset direction) into DIR.  Returns the files written; a missing gnuplot
is reported on *ERROR-OUTPUT*, not fatal."
  (let ((airplane (getf summary :airplane)) (files '()))
    (flet ((safe (thunk)
             (handler-case (push (funcall thunk) files)
               (gnuplot-failed (e) (format *error-output* "~&warning: ~A~%" e)))))
      (safe (lambda () (plot-confusion-matrix (getf (getf airplane :heuristic) :confusion) dir
                                              :name "fig-4-5-confusion-heuristic"
                                              :title "Thesis heuristic, airplane steps (cf. Fig. 4.5)")))
      (safe (lambda () (plot-confusion-matrix (getf (getf airplane :cop) :confusion) dir
                                              :name "fig-4-5-confusion-cop"
                                              :title "Improved (re-tared centre of pressure), airplane steps")))
      (safe (lambda () (plot-confusion-matrix (getf (getf airplane :probe) :confusion) dir
                                              :name "fig-4-5-confusion-probing"
                                              :title "Probing classifier (CoP + probe pushes), airplane steps")))
      (dolist (sc (remove-duplicates (mapcar (lambda (r) (getf r :scenario)) results) :from-end t))
        (let ((traces (loop for class in +offset-classes+
                            for r = (find-if (lambda (r) (and (eq (getf r :scenario) sc)
                                                              (eq (getf r :true) class)
                                                              (getf r :trace)))
                                             results)
                            when r append (list class (getf r :trace)))))
          (when traces
            (safe (lambda () (plot-force-traces traces dir
                                                :name (format nil "appendix-a-~(~A~)" sc)
                                                :title (format nil "Contact wrench, ~(~A~)" sc))))))))
    (nreverse files)))

(defun classifier-json (summary &key sensor trials seed wall)
  "The --json document of the classifier experiment: ACCURACY is the
probing classifier over the airplane scenarios (the target), PUSHES its
mean pushes per classification there (re-tared push plus probes),
HEURISTIC_ACCURACY the thesis heuristic there; *_ALL over every scenario
including the metre rig; per scenario accuracies and confusion matrices."
  (let ((air (getf summary :airplane)) (all (getf summary :all)))
    (flet ((flat (block)
             (loop for (key) in +classifier-columns+
                   for name = (substitute #\_ #\- (string-downcase key))
                   append (list (intern (string-upcase (format nil "~A_accuracy" name)) :keyword)
                                (%accuracy block key)
                                (intern (string-upcase (format nil "~A_confusion" name)) :keyword)
                                (getf (getf block key) :confusion)))))
      (list* :sensor sensor :trials_per_offset trials :seed seed :wall_s wall
             :accuracy (%accuracy air :probe) :pushes (getf air :pushes)
             :accuracy_all (%accuracy all :probe) :heuristic_accuracy_all (%accuracy all :heuristic)
             :n_airplane (getf air :n) :n_all (getf all :n)
             :scenarios (mapcar (lambda (b) (list* :scenario (getf b :scenario) :n (getf b :n)
                                                   :pushes (getf b :pushes) (flat b)))
                                (getf summary :scenarios))
             (flat air)))))
