;;;; Tests of the offset classifiers (thesis listing 4, Table 4.2): the pure
;;;; parts on synthetic wrenches built from a known contact point, the voters,
;;;; and short simulated pushes per airplane scenario.

(defpackage #:assembly.tests.plans-classifier
  (:use #:cl #:assembly.core #:assembly.transforms #:assembly.plans)
  (:import-from #:assembly.tests #:approx= #:with-timeout-and-leak-check))

(in-package #:assembly.tests.plans-classifier)

(fiveam:def-suite plans-classifier :in assembly.tests:all
  :description "Classifiers on synthetic wrenches, voters, short simulated pushes.")
(fiveam:in-suite plans-classifier)

(defun %wrench-at (rx ry rz fx fy fz)
  "The task wrench of the force (FX FY FZ) acting at (RX RY RZ) relative to
the sensor: T = r × F."
  (make-task-wrench :fx fx :fy fy :fz fz
                    :tx (- (* ry fz) (* rz fy))
                    :ty (- (* rz fx) (* rx fz))
                    :tz (- (* rx fy) (* ry fx))))

(fiveam:test classifier.centre-of-pressure-recovers-the-contact-point
  "For a force at a known point the centre of pressure gives the point back:
exactly with friction forces when the lever (contact height) is known, and
off by lever × friction / push force when the lever is ignored."
  (let ((w (%wrench-at 0.012d0 -0.007d0 -0.14d0 0.3d0 -0.2d0 4d0)))
    (multiple-value-bind (rx ry) (centre-of-pressure w :lever -0.14d0)
      (fiveam:is (approx= rx 0.012d0 1d-12))
      (fiveam:is (approx= ry -0.007d0 1d-12)))
    (multiple-value-bind (rx ry) (centre-of-pressure w)
      (fiveam:is (approx= rx (- 0.012d0 (/ (* -0.14d0 0.3d0) 4d0)) 1d-12))
      (fiveam:is (approx= ry (- -0.007d0 (/ (* -0.14d0 -0.2d0) 4d0)) 1d-12))))
  (multiple-value-bind (rx ry) (centre-of-pressure (make-task-wrench :fz -1d0 :ty 1d0))
    (fiveam:is (null rx))
    (fiveam:is (null ry))))

(fiveam:test classifier.four-offsets-on-synthetic-wrenches
  "A socket landing on a pin with the gripper off by +x touches at -x of the
socket (thesis Fig. 3.3: +x offset, +Ty): the heuristic and the CoP
classifier both read the four offsets; a peg (contact sign -1) touches on
the far side and reads the same offsets from the opposite contacts; a push
at most MIN-FORCE gives no class."
  (loop for (class rx ry) in '((:+x-off -0.01d0 0.001d0) (:-x-off 0.01d0 -0.002d0)
                               (:+y-off 0.002d0 -0.01d0) (:-y-off -0.001d0 0.01d0))
        for w = (%wrench-at rx ry -0.1d0 0d0 0d0 3d0)
        for peg = (%wrench-at (- rx) (- ry) -0.1d0 0d0 0d0 3d0)
        do (fiveam:is (eq class (heuristic-classify w)))
           (fiveam:is (eq class (cop-classify w :lever -0.1d0)))
           (fiveam:is (eq class (heuristic-classify peg :contact-sign -1)))
           (fiveam:is (eq class (cop-classify peg :lever -0.1d0 :contact-sign -1))))
  (fiveam:is (null (heuristic-classify (%wrench-at -0.01d0 0d0 0d0 0d0 0d0 0.5d0))))
  (fiveam:is (null (cop-classify (%wrench-at -0.01d0 0d0 0d0 0d0 0d0 0.5d0)))))

(fiveam:test classifier.cop-estimate-is-the-offset
  "COP-OFFSET-ESTIMATE gives the offset's size, not just its direction."
  (multiple-value-bind (dx dy)
      (cop-offset-estimate (%wrench-at -0.0042d0 0.0017d0 -0.05d0 0.1d0 0.05d0 5d0) :lever -0.05d0)
    (fiveam:is (approx= dx 0.0042d0 1d-12))
    (fiveam:is (approx= dy -0.0017d0 1d-12))))

(fiveam:test classifier.sensor-relative-reference-for-a-horizontal-gripper
  "A horizontal gripper pointing +x has its sensor a flange (0.1 m) behind
the tool point: a contact 80 mm ahead of the tool is 180 mm ahead of the
sensor.  A part held 80 mm off its socket then classifies right only with
the torques taken about the sensor-relative reference."
  (let* ((q (axis-angle->quaternion (make-3d-vector 0 1 0) (/ pi 2)))
         (tool (make-pose (make-3d-vector -0.23d0 0.19d0 0.066d0) q))
         (sensor (make-pose (make-3d-vector -0.33d0 0.19d0 0.066d0) q))
         (ref (sensor-relative-reference '(0.08d0 . 0d0) tool sensor)))
    (fiveam:is (approx= (car ref) 0.18d0 1d-12))
    (fiveam:is (approx= (cdr ref) 0d0 1d-12))
    ;; the gripper off by +x: contact 10 mm on the -x side of the socket
    (let ((w (%wrench-at (- 0.18d0 0.01d0) 0.0005d0 -0.003d0 0d0 0d0 2d0)))
      (fiveam:is (eq :+x-off (cop-classify (task-wrench-about w (car ref) (cdr ref)))))
      (fiveam:is (eq :-x-off (cop-classify (task-wrench-about w 0.08d0 0d0))))
      (fiveam:is (eq :-x-off (heuristic-classify w))))))

(fiveam:test classifier.sensor-frame-reading-rotates-into-the-task-frame
  "A reading in the sensor frame of a gripper pointing down (sensor aligned
with :map) and of a horizontal one (sensor z along world +y, as the
bottom-wing's) gives the same task wrench and class once rotated."
  (let* ((down (make-identity-rotation))
         ;; sensor axes: x_s = world x, y_s = world -z, z_s = world +y
         (side (axis-angle->quaternion (make-3d-vector 1 0 0) (/ pi 2)))
         (f-world (make-3d-vector 0d0 0d0 3d0))
         (t-world (make-3d-vector 0d0 0.03d0 0d0)))   ; +Ty: gripper off +x
    (dolist (q (list down side))
      (let* ((inv (q-inv q))
             (tw (wrench->task-wrench (rotate inv f-world) (rotate inv t-world) :orientation q)))
        (fiveam:is (approx= (task-wrench-fz tw) 3d0 1d-9))
        (fiveam:is (approx= (task-wrench-ty tw) 0.03d0 1d-9))
        (fiveam:is (eq :+x-off (cop-classify tw)))
        (fiveam:is (eq :+x-off (heuristic-classify tw)))))))

(fiveam:test voting.dominance-plurality-and-bayes
  "The thesis' dominance voter trusts a class holding over half of at least
three results and forgets after ten; the plurality voter trusts a lead of
two; the Bayesian voter trusts two agreeing results only once its posterior
passes the threshold."
  (let ((v (make-dominance-voter)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (eq :+x-off (voter-add v :+x-off)))
    (fiveam:is (zerop (voter-total v)))
    ;; alternating results never dominate: forgotten after more than ten
    (loop repeat 11 for c in '#1=(:+y-off :-y-off :+x-off :-x-off . #1#)
          do (fiveam:is (null (voter-add v c))))
    (fiveam:is (zerop (voter-total v))))
  (let ((v (make-plurality-voter)))
    (fiveam:is (null (voter-add v :-y-off)))
    (fiveam:is (null (voter-add v :+x-off)))
    (fiveam:is (null (voter-add v :-y-off)))
    (fiveam:is (eq :-y-off (voter-add v :-y-off))))
  (let ((v (make-bayes-voter :accuracy 0.9d0 :threshold 0.95d0)))
    (fiveam:is (null (voter-add v :+y-off)))
    (fiveam:is (eq :+y-off (voter-add v :+y-off))))
  (let ((v (make-bayes-voter :accuracy 0.7d0 :threshold 0.95d0)))
    (fiveam:is (null (voter-add v :+y-off)))
    (fiveam:is (null (voter-add v :+y-off)))
    (fiveam:is (eq :+y-off (voter-add v :+y-off))))
  (fiveam:signals assembly-error (make-bayes-voter :accuracy 0.2d0)))

;;; Short simulated pushes (realistic sensor), one per scenario and direction

(defun %push (scenario class magnitude seed &key probe)
  (classifier-trial :scenario scenario :class class :magnitude magnitude
                    :sensor :realistic :seed seed :probe probe))

(fiveam:test classifier.simulated-pushes-per-airplane-step
  "On the simulated robot with the realistic sensor the improved classifier
reads a 10 mm offset right on every airplane step where a socket meets a
pin, including the bottom-wing held at its tip by a horizontal gripper,
whose raw sensor torques (the thesis heuristic) read -x whatever the
offset; its estimate is within 5 mm of the true offset along the class axis
(the contact's centroid is not the pin's centre)."
  (with-timeout-and-leak-check (120)
    (loop for (scenario class seed) in '((:chassis-on-holder :-y-off 11)
                                         (:bottom-wing-on-chassis :+x-off 12)
                                         (:bottom-wing-on-chassis :+y-off 13)
                                         (:underbody-on-bottom-wing :-x-off 14)
                                         (:upper-body-on-underbody :+y-off 15))
          for r = (%push scenario class 0.01d0 seed)
          do (fiveam:is (eq class (getf r :cop)) "~A ~A read ~A" scenario class (getf r :cop))
             (let ((est (getf r :estimate)) (off (getf r :offset)))
               (fiveam:is (and est
                               (if (member class '(:+x-off :-x-off))
                                   (< (abs (- (car est) (car off))) 0.005d0)
                                   (< (abs (- (cdr est) (cdr off))) 0.005d0)))
                          "~A ~A: estimate ~A, offset ~A" scenario class est off))
             (when (eq scenario :bottom-wing-on-chassis)
               (fiveam:is (eq :-x-off (getf r :heuristic)))))))

(fiveam:test classifier.bolt-reads-only-while-over-the-hole
  "The bolt is a flat peg on a flat block: 5 mm off, part of its end hangs
over the 12 mm hole and the contact lies on the far side (read right); 15
mm off its whole end sits on the flat top and the centre of pressure stays
within 2 mm of its axis — no direction to read (thesis §4.1.2's failure)."
  (with-timeout-and-leak-check (120)
    (let ((near (%push :bolt-through-rear :-y-off 0.005d0 21))
          (far (%push :bolt-through-rear :-x-off 0.015d0 22)))
      (fiveam:is (eq :-y-off (getf near :cop)))
      (let ((est (getf far :estimate)))
        (fiveam:is (and est (< (sqrt (+ (expt (car est) 2) (expt (cdr est) 2))) 0.002d0))
                   "estimate ~A" est)))))

(fiveam:test classifier.summary-separates-airplane-from-the-metre-rig
  "CLASSIFIER-SUMMARY counts per scenario, over the airplane steps (all but
the metre rig) and over everything; NIL answers count as wrong; the JSON's
ACCURACY is the probing classifier over the airplane steps, PUSHES its mean
pushes per classification there."
  (let* ((results (list (list :scenario :thesis-box :true :+x-off :heuristic :-x-off
                              :heuristic-ref :-x-off :cop :+x-off :probe :+x-off :probe-pushes 1)
                        (list :scenario :bolt-through-rear :true :+y-off :heuristic :+y-off
                              :heuristic-ref :+y-off :cop nil :probe :+y-off :probe-pushes 3)
                        (list :scenario :bolt-through-rear :true :-y-off :heuristic :+x-off
                              :heuristic-ref :-y-off :cop :-y-off :probe :+x-off :probe-pushes 2)))
         (s (classifier-summary results))
         (air (getf s :airplane)) (all (getf s :all)))
    (fiveam:is (= 2 (getf air :n)))
    (fiveam:is (= 3 (getf all :n)))
    (fiveam:is (approx= 0.5d0 (getf (getf air :cop) :accuracy)))
    (fiveam:is (approx= 0.5d0 (getf (getf air :heuristic) :accuracy)))
    (fiveam:is (approx= 1d0 (getf (getf air :heuristic-ref) :accuracy)))
    (fiveam:is (approx= (/ 2d0 3) (getf (getf all :cop) :accuracy)))
    ;; the NIL answer lands in the last column of its row
    (fiveam:is (equal '((0 0 0 0 0) (0 0 0 0 0) (0 0 0 0 1) (0 0 0 1 0))
                      (getf (getf air :cop) :confusion)))
    (fiveam:is (equal '(:thesis-box :bolt-through-rear)
                      (mapcar (lambda (b) (getf b :scenario)) (getf s :scenarios))))
    (fiveam:is (approx= 2.5d0 (getf air :pushes)))
    (fiveam:is (approx= 2d0 (getf all :pushes)))
    (let ((json (classifier-json s :sensor :realistic :trials 1 :seed 1 :wall 0d0)))
      (fiveam:is (approx= 0.5d0 (getf json :accuracy)))
      (fiveam:is (approx= 0.5d0 (getf json :cop_accuracy)))
      (fiveam:is (approx= 2.5d0 (getf json :pushes)))
      (fiveam:is (approx= 0.5d0 (getf json :heuristic_accuracy)))
      (fiveam:is (approx= (/ 2d0 3) (getf json :accuracy_all))))))

;;; The probing classifier (probe-classifier.lisp)

(defun %pose (x y z) (make-pose (make-3d-vector x y z) (make-identity-rotation)))

(defparameter *plate*
  ;; a 30 x 36 x 10 mm block, top at z 0.01, with a 12 mm square hole at
  ;; its centre (four boxes, as the airplane's plate-with-hole)
  (list :compound
        (list (%pose -0.0105d0 0 0.005d0) '(:box 0.009d0 0.036d0 0.01d0))
        (list (%pose 0.0105d0 0 0.005d0) '(:box 0.009d0 0.036d0 0.01d0))
        (list (%pose 0 -0.012d0 0.005d0) '(:box 0.012d0 0.012d0 0.01d0))
        (list (%pose 0 0.012d0 0.005d0) '(:box 0.012d0 0.012d0 0.01d0))))

(defparameter *peg* '(:cylinder 0.004d0 0.02d0)
  "An 8 mm peg 20 mm long, frame at its centre.")

(defun %peg-model ()
  ;; seated: the peg's tip 4 mm above the plate's underside, its frame 10 mm higher
  (make-contact-model *peg* (%pose 0 0 0.014d0) *plate* (%pose 0 0 0)
                      :radius 0.035d0 :cell 0.001d0 :sample 0.0005d0 :extent 0.006d0))

(fiveam:test probe.vertical-extent-of-shapes
  "The vertical line through a point meets a box, an upright cylinder, a box
turned on its side and a compound where their geometry says, and misses
beside them."
  (multiple-value-bind (lo hi) (shape-vertical-extent '(:box 0.02d0 0.02d0 0.01d0) (%pose 0 0 0.005d0) 0.009d0 0)
    (fiveam:is (approx= lo 0d0 1d-12))
    (fiveam:is (approx= hi 0.01d0 1d-12)))
  (fiveam:is (null (shape-vertical-extent '(:box 0.02d0 0.02d0 0.01d0) (%pose 0 0 0.005d0) 0.011d0 0)))
  (multiple-value-bind (lo hi) (shape-vertical-extent *peg* (%pose 0 0 0.014d0) 0.003d0 0)
    (fiveam:is (approx= lo 0.004d0 1d-12))
    (fiveam:is (approx= hi 0.024d0 1d-12)))
  (fiveam:is (null (shape-vertical-extent *peg* (%pose 0 0 0.014d0) 0.003d0 0.003d0)))
  ;; a 40 mm long, 10 mm thick box turned 90° about x: 40 mm tall
  (multiple-value-bind (lo hi)
      (shape-vertical-extent '(:box 0.01d0 0.04d0 0.01d0)
                             (make-pose (make-3d-vector 0 0 0.02d0)
                                        (axis-angle->quaternion (make-3d-vector 1 0 0) (/ pi 2)))
                             0 0.004d0)
    (fiveam:is (approx= lo 0d0 1d-9))
    (fiveam:is (approx= hi 0.04d0 1d-9)))
  (multiple-value-bind (lo hi) (shape-vertical-extent *plate* (%pose 0 0 0) 0 0.01d0)
    (fiveam:is (approx= lo 0d0 1d-12))
    (fiveam:is (approx= hi 0.01d0 1d-12)))
  (fiveam:is (null (shape-vertical-extent *plate* (%pose 0 0 0) 0 0)))
  (fiveam:signals assembly-error (shape-vertical-extent '(:sphere 0.01d0) (%pose 0 0 0) 0 0)))

(fiveam:test probe.contact-model-of-a-peg-on-a-plate
  "The contact model of a peg over a plate with a hole: centred it goes in
(meets nothing before its seat); on the flat top it stops 6 mm up and
presses about its axis; beside the hole it tips onto the hole's edge on the
far side; over the outer edge onto the edge toward the hole; off the plate
it meets nothing."
  (let ((m (%peg-model)))
    (fiveam:is (<= (contact-model-predict m 0 0) 0d0))
    (multiple-value-bind (gap rx ry) (contact-model-predict m 0.012d0 0)
      (fiveam:is (approx= gap 0.006d0 1d-9))
      (fiveam:is (approx= rx 0d0 1d-9))
      (fiveam:is (approx= ry 0d0 1d-9)))
    (multiple-value-bind (gap rx) (contact-model-predict m 0.004d0 0)
      (fiveam:is (approx= gap 0.006d0 1d-9))
      (fiveam:is (approx= rx 0.002d0 0.0006d0)))
    (multiple-value-bind (gap rx ry) (contact-model-predict m 0 0.02d0)
      (fiveam:is (approx= gap 0.006d0 1d-9))
      (fiveam:is (approx= rx 0d0 0.0006d0))
      (fiveam:is (approx= ry -0.002d0 0.0006d0)))
    (fiveam:is (approx= -1d0 (contact-model-predict m 0.025d0 0)))
    (fiveam:is (null (contact-model-predict m 0.1d0 0)))))

(defun %model-reading (m dx dy)
  (multiple-value-bind (gap rx ry) (contact-model-predict m dx dy)
    (if (> gap 0d0) (list :contact (+ 0.1d0 gap) rx ry) (list :none))))

(fiveam:test probe.outer-edge-needs-a-second-push
  "A peg 20 mm off along +y overhangs the plate's outer edge and presses
toward the hole, exactly as one 8 mm off along -y presses beside the hole's
edge: after that one reading no class is sure, and the plain peg rule
reads -y.  The probe chosen by expected entropy (a sideways shift of the
set offered) and its predicted reading then make +y sure."
  (let* ((m (%peg-model))
         (b (make-probe-belief m :radius 0.025d0))
         (shifts (loop for k in '(0.003d0 0.006d0 0.009d0)
                       append (list (cons k 0d0) (cons (- k) 0d0) (cons 0d0 k) (cons 0d0 (- k))))))
    (probe-belief-observe b 0d0 0d0 (%model-reading m 0d0 0.02d0))
    (let ((classes (probe-belief-classes b)))
      (fiveam:is (< (getf classes :+y-off) 0.8d0))
      (fiveam:is (> (getf classes :-y-off) 0.1d0) "the hole edge explains it too: ~A" classes))
    ;; the centred candidate belongs to no class
    (fiveam:is (< 0.99d0 (loop for (nil p) on (probe-belief-classes b) by #'cddr sum p) 1.000001d0))
    (loop repeat 3
          while (< (nth-value 1 (probe-belief-best b)) 0.8d0)
          do (let ((s (choose-probe-shift b shifts)))
               (fiveam:is (member s shifts :test #'equalp))
               (setf shifts (remove s shifts :test #'equalp))
               (probe-belief-observe b (car s) (cdr s)
                                     (%model-reading m (car s) (+ 0.02d0 (cdr s))))))
    (multiple-value-bind (class p) (probe-belief-best b)
      (fiveam:is (eq :+y-off class))
      (fiveam:is (>= p 0.8d0)))))

(fiveam:test probe.simulated-bolt-beyond-the-hole
  "On the simulated robot (realistic sensor) the bolt 15 mm off along +x
sits flat on the block, where the centre of pressure has no direction; the
probing classifier pushes again aside and reads +x (more than one push)."
  (with-timeout-and-leak-check (120)
    (let ((r (%push :bolt-through-rear :+x-off 0.015d0 23 :probe t)))
      (fiveam:is (eq :+x-off (getf r :probe)) "read ~A after ~A pushes" (getf r :probe)
                 (getf r :probe-pushes))
      (fiveam:is (> (getf r :probe-pushes) 1)))))
