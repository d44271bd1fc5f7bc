;;;; Offset classifiers: from a contact wrench to where the gripper is off.
;;;;
;;;; All assembly moves of the thesis end with a downward push (§5.2), so we
;;;; classify in a task frame aligned with the world: x, y horizontal in
;;;; :map, z up, and the contact force on the held part pointing up (Fz > 0
;;;; while pushing).  The sensor frame turns with the gripper; the thesis
;;;; re-ordered the compared torques per gripper orientation by hand
;;;; (§4.1.2).  AXIS-MAPPING-FROM-ORIENTATION does that from the sensor's
;;;; orientation: each task axis takes the sensor axis nearest to it, with
;;;; its sign (exact for the 90° orientations of the airplane).
;;;;
;;;; Physics (Fig. 3.3): the contact force F on the held part acts at the
;;;; contact point r relative to the sensor, so T = r × F.  With F ≈ (0 0 Fz):
;;;; Tx = ry·Fz and Ty = -rx·Fz.  A gripper off by +x lands with its -x side
;;;; on the target: r points to -x, Ty > 0 — the thesis' "+X offset: +Y
;;;; torque".  Both sensor sign conventions give the same ratios T/F, so the
;;;; centre of pressure r = (-Ty/Fz, Tx/Fz) does not depend on them.

(in-package #:assembly.plans)

(defparameter +offset-classes+ '(:+x-off :-x-off :+y-off :-y-off)
  "The four offset classes of the thesis' heuristic (listing 4): the
direction in the world's x-y plane in which the gripper is off its goal.")

(defstruct (task-wrench (:constructor make-task-wrench
                            (&key (fx 0d0) (fy 0d0) (fz 0d0) (tx 0d0) (ty 0d0) (tz 0d0))))
  "A contact wrench in the task frame (world-aligned axes, origin at the
sensor, sign chosen so that the push reaction FZ is positive): forces FX FY
FZ in N, torques TX TY TZ in N·m, all double-floats."
  (fx 0d0 :type double-float) (fy 0d0 :type double-float) (fz 0d0 :type double-float)
  (tx 0d0 :type double-float) (ty 0d0 :type double-float) (tz 0d0 :type double-float))

(defstruct (axis-mapping (:constructor make-axis-mapping (indices signs)))
  "Which sensor axis (INDICES, a list of three of 0 1 2) with which sign
(SIGNS, a list of three of +1 -1) stands for the task axes x, y, z."
  (indices '(0 1 2) :type list)
  (signs '(1 1 1) :type list))

(defun axis-mapping-from-orientation (orientation)
  "The AXIS-MAPPING for a sensor whose frame has the quaternion ORIENTATION
in :map: for each world axis the sensor axis whose rotated direction is
nearest to it, and the sign of that alignment.  Signals INVALID-ARGUMENT
when two world axes would take the same sensor axis (only for orientations
near 45°, where the thesis' heuristic is undefined too)."
  (let* ((sensor-axes (list (rotate orientation (make-3d-vector 1 0 0))
                            (rotate orientation (make-3d-vector 0 1 0))
                            (rotate orientation (make-3d-vector 0 0 1))))
         (world-axes (list (make-3d-vector 1 0 0) (make-3d-vector 0 1 0)
                           (make-3d-vector 0 0 1)))
         (indices '()) (signs '()))
    (dolist (wa world-axes)
      (let ((best 0) (best-dot 0d0))
        (loop for sa in sensor-axes for i from 0
              for d = (v-dot sa wa)
              when (> (abs d) (abs best-dot)) do (setf best i best-dot d))
        (push best indices)
        (push (if (minusp best-dot) -1 1) signs)))
    (setf indices (nreverse indices) signs (nreverse signs))
    (unless (= 3 (length (remove-duplicates indices)))
      (error 'invalid-argument :name 'orientation :value orientation
                               :expected "a sensor orientation near a 90° step"))
    (make-axis-mapping indices signs)))

(defun %component (v i)
  (ecase i (0 (x v)) (1 (y v)) (2 (z v))))

(defun task-frame-components (force torque mapping)
  "FORCE and TORQUE (3d-vectors in the sensor frame) mapped through the
AXIS-MAPPING MAPPING: six values FX FY FZ TX TY TZ along the task axes
(before the sign normalisation of WRENCH->TASK-WRENCH)."
  (flet ((m (v k) (* (nth k (axis-mapping-signs mapping))
                     (%component v (nth k (axis-mapping-indices mapping))))))
    (values (m force 0) (m force 1) (m force 2)
            (m torque 0) (m torque 1) (m torque 2))))

(defun wrench->task-wrench (force torque &key orientation mapping (convention :auto))
  "The TASK-WRENCH for a reading with FORCE and TORQUE (3d-vectors in the
sensor frame).  Give the sensor's ORIENTATION in :map (the rotation is then
applied exactly) or an AXIS-MAPPING MAPPING (the thesis' axis re-ordering);
with neither the sensor is taken as world-aligned.  CONVENTION: :EXTERNAL
(the reading is the wrench on the tool), :REACTION (the wrench the tool puts
on the wrist; all signs flip) or :AUTO (flip when the world-z force is
negative, so that a downward push always reads FZ > 0)."
  (multiple-value-bind (fx fy fz tx ty tz)
      (cond (mapping (task-frame-components force torque mapping))
            (orientation
             (let ((f (rotate orientation force)) (tq (rotate orientation torque)))
               (values (x f) (y f) (z f) (x tq) (y tq) (z tq))))
            (t (values (x force) (y force) (z force)
                       (x torque) (y torque) (z torque))))
    (let ((s (ecase convention
               (:external 1d0) (:reaction -1d0) (:auto (if (minusp fz) -1d0 1d0)))))
      (make-task-wrench :fx (* s fx) :fy (* s fy) :fz (* s fz)
                        :tx (* s tx) :ty (* s ty) :tz (* s tz)))))

(defun task-wrench-about (task-wrench rx ry)
  "TASK-WRENCH with its torques taken about the point (RX RY 0) relative to
the sensor instead of the sensor origin: T' = T − r × F.  Use the point
where the contact should be when the gripper is on target (a part grasped
off its socket), so that classifiers and the centre of pressure read
offsets from there."
  (let* ((fx (task-wrench-fx task-wrench)) (fy (task-wrench-fy task-wrench))
         (fz (task-wrench-fz task-wrench))
         (rx (ensure-double rx)) (ry (ensure-double ry)))
    (make-task-wrench :fx fx :fy fy :fz fz
                      :tx (- (task-wrench-tx task-wrench) (* ry fz))
                      :ty (+ (task-wrench-ty task-wrench) (* rx fz))
                      :tz (- (task-wrench-tz task-wrench) (- (* rx fy) (* ry fx))))))

(defun sensor-relative-reference (reference tool-pose sensor-pose)
  "REFERENCE (RX . RY), a point given in world x-y relative to the origin
of the tool frame at TOOL-POSE, re-expressed relative to the origin of the
sensor frame at SENSOR-POSE (both poses in :map).  The wrench is measured
about the sensor origin, which sits a flange behind the tool point: for a
gripper pointing down the two share x-y, but a horizontal gripper (the
bottom-wing, held at its tip) has its sensor 0.1 m behind the tool
horizontally, and a reference taken about the tool point would misread
every push by that lever arm.  Returns a fresh cons."
  (let ((tool (origin tool-pose)) (sensor (origin sensor-pose)))
    (cons (+ (ensure-double (car reference)) (- (x tool) (x sensor)))
          (+ (ensure-double (cdr reference)) (- (y tool) (y sensor))))))

(defun average-task-wrenches (wrenches)
  "The component-wise mean of the non-empty list of TASK-WRENCHes WRENCHES."
  (let ((n (float (length wrenches) 1d0)))
    (flet ((avg (key) (/ (reduce #'+ wrenches :key key) n)))
      (make-task-wrench :fx (avg #'task-wrench-fx) :fy (avg #'task-wrench-fy)
                        :fz (avg #'task-wrench-fz) :tx (avg #'task-wrench-tx)
                        :ty (avg #'task-wrench-ty) :tz (avg #'task-wrench-tz)))))

(defun %heuristic-from-components (fz tx ty &key (min-force 1d0) (contact-sign 1))
  "Listing 4 of the thesis on raw task-frame numbers: NIL unless FZ exceeds
MIN-FORCE; else :±X-OFF when |TY| dominates (sign of TY) and :±Y-OFF when
|TX| does (against the sign of TX).  CONTACT-SIGN -1 flips the answer, for a
peg pushed into a hole, where the contact lies on the far side."
  (when (> fz min-force)
    (let ((class (if (> (abs ty) (abs tx))
                     (if (< 0 ty) :+x-off :-x-off)
                     (if (< 0 tx) :-y-off :+y-off))))
      (if (minusp contact-sign) (%opposite-class class) class))))

(defun %opposite-class (class)
  (ecase class (:+x-off :-x-off) (:-x-off :+x-off) (:+y-off :-y-off) (:-y-off :+y-off)))

(defun heuristic-classify (task-wrench &key (min-force 1d0) (contact-sign 1))
  "The thesis' heuristic classifier (listing 4) on TASK-WRENCH: one of
+OFFSET-CLASSES+, or NIL when the push force is at most MIN-FORCE newtons.
See %HEURISTIC-FROM-COMPONENTS for CONTACT-SIGN."
  (%heuristic-from-components (task-wrench-fz task-wrench) (task-wrench-tx task-wrench)
                              (task-wrench-ty task-wrench)
                              :min-force min-force :contact-sign contact-sign))

(defun centre-of-pressure (task-wrench &key (lever 0d0))
  "The contact point's horizontal position relative to the sensor, from
TASK-WRENCH: two values RX RY (metres) solving T = r × F.  LEVER is the
contact plane's height relative to the sensor (negative: below it); it
corrects for friction forces FX FY: RX = (LEVER·FX − TY)/FZ,
RY = (TX + LEVER·FY)/FZ.  With LEVER 0 this is the plain (−TY/FZ, TX/FZ).
Returns NIL NIL when FZ is not positive."
  (let ((fz (task-wrench-fz task-wrench)) (lever (check-finite lever 'lever)))
    (if (<= fz 0d0)
        (values nil nil)
        (values (/ (- (* lever (task-wrench-fx task-wrench)) (task-wrench-ty task-wrench)) fz)
                (/ (+ (task-wrench-tx task-wrench) (* lever (task-wrench-fy task-wrench))) fz)))))

(defun cop-offset-estimate (task-wrench &key (lever 0d0) (contact-sign 1))
  "Where the gripper is off its goal, estimated from the centre of pressure:
two values DX DY (metres, world frame).  A hollow part landing on a pin or
box touches at the target, so the gripper is off by minus the contact point
(CONTACT-SIGN 1); a peg landing beside a hole touches on the far side
(CONTACT-SIGN -1).  NIL NIL without a positive push force."
  (multiple-value-bind (rx ry) (centre-of-pressure task-wrench :lever lever)
    (if rx
        (values (* (- contact-sign) rx) (* (- contact-sign) ry))
        (values nil nil))))

(defun vector->offset-class (dx dy)
  "The offset class of the world-frame offset (DX DY): the axis of the larger
component with its sign; NIL for a zero vector."
  (cond ((and (zerop dx) (zerop dy)) nil)
        ((> (abs dx) (abs dy)) (if (plusp dx) :+x-off :-x-off))
        (t (if (plusp dy) :+y-off :-y-off))))

(defun cop-classify (task-wrench &key (min-force 1d0) (lever 0d0) (contact-sign 1))
  "The improved classifier: the offset class of COP-OFFSET-ESTIMATE, or NIL
when the push force is at most MIN-FORCE."
  (when (> (task-wrench-fz task-wrench) min-force)
    (multiple-value-bind (dx dy)
        (cop-offset-estimate task-wrench :lever lever :contact-sign contact-sign)
      (and dx (vector->offset-class dx dy)))))

(defun classify-wrench (method task-wrench &rest keys &key &allow-other-keys)
  "Dispatch on METHOD: :HEURISTIC (thesis, HEURISTIC-CLASSIFY) or :COP
(COP-CLASSIFY), passing KEYS through."
  (ecase method
    (:heuristic (apply #'heuristic-classify task-wrench
                       (alexandria:remove-from-plist keys :lever)))
    (:cop (apply #'cop-classify task-wrench keys))))
