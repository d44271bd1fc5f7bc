;;;; What the procedures need from the robot, in one place: the motions of
;;;; the shared vocabulary (docs/interfaces.md) as plain functions, contact
;;;; watching on the wrench fluent, wrench sampling, and the plan failures
;;;; the procedures signal.

(in-package #:assembly.plans)

;;; Plan failures

(define-condition force-detected (plan-failure)
  ((wrench :initarg :wrench :initform nil :reader force-detected-wrench)
   (pose :initarg :pose :initform nil :reader force-detected-pose))
  (:report (lambda (c s) (format s "Contact detected~@[ at ~A~]~@[ with ~A~]"
                                 (force-detected-pose c) (force-detected-wrench c))))
  (:documentation "The contact watcher fired while the gripper moved (thesis
listings 7, 8, 12).  WRENCH is the reading that fired it, POSE the measured
gripper pose then."))

(define-condition object-missed (plan-failure)
  ((object :initarg :object :reader object-missed-object)
   (direction :initarg :direction :reader object-missed-direction))
  (:report (lambda (c s) (format s "Pushed to the end along ~S but never touched ~S"
                                 (object-missed-direction c) (object-missed-object c))))
  (:documentation "A touch trajectory ended without contact (listing 10 line
15): the object is further off than the trajectory overshoots.  Propagates
to the caller, which may re-plan (move the base, widen the trajectory)."))

(define-condition push-adjust-failed (plan-failure)
  ((attempts :initarg :attempts :reader push-adjust-failed-attempts)
   (pushes :initarg :pushes :reader push-adjust-failed-pushes))
  (:report (lambda (c s) (format s "Push-adjust gave up after ~D attempts (~D pushes)"
                                 (push-adjust-failed-attempts c) (push-adjust-failed-pushes c))))
  (:documentation "PUSH-ADJUST used all its attempts without reaching the
trajectory's end (thesis: 100 attempts)."))

;;; Motions

(defparameter *sensor-period* 0.008d0
  "Seconds between wrench readings assumed by sampling and gating (125 Hz,
the thesis' sensor).  Faster sensors are sampled at this rate.")


(defun %perform-motion (type &rest properties)
  "Perform the motion designator of TYPE with PROPERTIES (a plist of
keyword → value) on the active process module."
  (perform (make-designator :motion (list* (list :type type)
                                           (loop for (k v) on properties by #'cddr
                                                 collect (list k v))))))

(defun move-along (poses &key (type :pushing) (collision-mode :allow-all)
                              (constraints '(:base)) guard)
  "Move the gripper through POSES with a motion of TYPE (:PUSHING, :REACHING
or :RETRACTING).  GUARD, NIL or a fluent, makes a guarded motion (the
motion property (guard F) of docs/interfaces.md): a backend that supports
it stops the gripper in the control step in which F becomes true, as a
robot controller's force-threshold stop condition does, instead of when a
watcher thread gets round to preempting it.  Blocks until done;
preemptible."
  (apply #'%perform-motion type :poses poses :collision-mode collision-mode
                                :constraints constraints
                                (and guard (list :guard guard))))

(defun reach (pose &key (collision-mode :avoid-all))
  "Reach POSE (no contact expected)."
  (%perform-motion :reaching :poses (list pose) :collision-mode collision-mode
                             :constraints '(:base :torso)))

(defun retract-to (pose)
  "Retract the gripper to POSE with collisions allowed (it starts in contact)."
  (%perform-motion :retracting :poses (list pose) :collision-mode :allow-all
                               :constraints '()))

(defun close-gripper () "Close the gripper." (%perform-motion :closing-gripper))
(defun open-gripper () "Open the gripper." (%perform-motion :opening-gripper))

(defun gate-sensor (&key (robot *robot*) (periods 3))
  "The thesis' FL-GATE on ROBOT's wrench fluent, after letting ROBOT's clock
run for PERIODS sensor periods (a simulated clock only advances while the
world is stepped, so a sensor that is alive has pulsed just before the
check).  Signals FLUENT-INACTIVE when the sensor is silent."
  (robot-sleep robot (* periods *sensor-period*))
  (fl-gate (robot-wrench-fluent robot)))

;;; Readings

(defun gripper-pose (&optional (robot *robot*))
  "The measured tool-frame pose of ROBOT."
  (measured-gripper-pose robot))

(defun current-task-wrench (&key (robot *robot*) (convention :auto))
  "The latest wrench of ROBOT's fluent as a TASK-WRENCH (world-aligned axes,
push reaction positive), rotated by the measured sensor orientation."
  (let ((w (value (robot-wrench-fluent robot))))
    (wrench->task-wrench (wrench-force w) (wrench-torque w)
                         :orientation (orientation (sensor-frame-pose robot))
                         :convention convention)))

(defun sample-task-wrench (n &key (robot *robot*) (convention :auto))
  "The mean TASK-WRENCH over N readings of ROBOT's wrench fluent taken one
*SENSOR-PERIOD* of robot time apart (ROBOT-SLEEP, so a simulated robot keeps
stepping while it is sampled)."
  (let ((samples '()))
    (dotimes (i (max 1 n))
      (robot-sleep robot *sensor-period*)
      (push (current-task-wrench :robot robot :convention convention) samples))
    (average-task-wrenches samples)))

(defparameter *tare-settle* 0.3d0
  "Seconds of robot time the hand is left to settle before the sensor is
zeroed: a compliant wrist still swings from the last motion, and a zero
taken mid-swing offsets every later reading.")

(defun tare-sensor (&key (robot *robot*))
  "Zero ROBOT's wrench sensor and wait three sensor periods of robot time so
that the fluent holds a reading taken after the zeroing (a stale pressing
reading would fire the next contact watcher at once)."
  (robot-sleep robot *tare-settle*)      ; let the hand stop swinging first
  (prog1 (zero-wrench-sensor robot)
    (robot-sleep robot (* 3 *sensor-period*))))

(defun press-until (poses force &key (robot *robot*))
  "From a contact, keep moving through POSES until the push force exceeds
FORCE newtons (a guarded motion) or the poses end; the gripper then stays
there, pressing.  Returns :PRESSED or :END."
  (handler-case
      (progn (move-until-contact poses (contact-fluent force :robot robot) :robot robot)
             :end)
    (force-detected () :pressed)))

(defun push-force-fluent (&key (robot *robot*))
  "A fluent of the push force (task-frame FZ, newtons) on ROBOT's sensor."
  (let ((q (orientation (sensor-frame-pose robot))))
    (fl-funcall (lambda (w)
                  (if w
                      (task-wrench-fz (wrench->task-wrench (wrench-force w) (wrench-torque w)
                                                           :orientation q))
                      0d0))
                (robot-wrench-fluent robot))))

(defparameter *contact-blanking* 0.15d0
  "Seconds of robot time after a contact watcher is made during which it
ignores the sensor.  A motion starting from rest jerks the compliant hand:
its inertia loads the wrist spring with a transient (about v·sqrt(k·m),
several newtons) that the thesis' 1 N threshold would take for a contact.
Real controllers blank the same way.")

(defun contact-fluent (threshold &key (robot *robot*) (measure :push-force)
                                      (blanking *contact-blanking*))
  "A fluent that becomes true on contact: MEASURE :PUSH-FORCE (task-frame FZ
above THRESHOLD, thesis listing 8) or :AGGREGATE (|Fx|+|Fy|+|Fz| above
THRESHOLD, thesis listing 12).  Readings stamped less than BLANKING seconds
after now (robot time) are ignored."
  (let* ((armed (+ (robot-time robot) blanking))
         (fluent (robot-wrench-fluent robot))
         (late (fl-funcall (lambda (w) (and w (>= (assembly.platform:wrench-stamp w) armed)))
                           fluent)))
    (fl-and late
            (ecase measure
              (:push-force (fl< threshold (push-force-fluent :robot robot)))
              (:aggregate (fl< threshold (fl-funcall (lambda (w) (or (aggregate-force w) 0d0))
                                                     fluent)))))))

(defun move-until-contact (poses contact &key (robot *robot*) (type :pushing) on-end)
  "Move through POSES while watching the fluent CONTACT.  On contact the
motion is preempted and FORCE-DETECTED is signalled with the wrench and the
measured pose.  When the motion ends first, call ON-END (a function; its
value is returned) — e.g. to signal OBJECT-MISSED."
  (let ((fluent (robot-wrench-fluent robot)))
    (pursue
      (progn (wait-for contact)
             (fail 'force-detected :wrench (value fluent) :pose (gripper-pose robot)))
      ;; the motion is guarded on the same fluent: the robot stops in the
      ;; step of the contact, the watcher then preempts it
      (let ((outcome (move-along poses :type type :guard contact)))
        (cond ((eq outcome :guard)
               ;; stopped by the guard but not yet preempted (the watcher's
               ;; thread was slow): the same contact, reported the same way
               (fail 'force-detected :wrench (value fluent) :pose (gripper-pose robot)))
              (on-end (funcall on-end))
              (t :reached))))))

(defun %v->list (v) (list (x v) (y v) (z v)))
