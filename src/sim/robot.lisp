;;;; The simulated robot as a platform backend: a SIM-ROBOT is an
;;;; ASSEMBLY.PLATFORM:ROBOT (so a process module) that executes the motion
;;;; vocabulary of docs/interfaces.md on a SIM, publishes every sensor frame
;;;; into its wrench fluent, and keeps the robot's belief state (built from
;;;; the same scene specs as the truth, with the seeded errors applied) in
;;;; step with what it does: grasped objects are attached to the gripper in
;;;; the belief, detections update believed poses.

(in-package #:assembly.sim)

(defclass sim-robot (platform:robot)
  ((sim :initarg :sim :reader sim-robot-sim)
   (belief :initarg :belief :initform nil :reader sim-robot-belief)
   (owns-belief :initarg :owns-belief :initform nil)
   (fluent :initarg :wrench-fluent :reader sim-robot-wrench-fluent)
   (gripper-object :initarg :gripper-object :initform :gripper
                   :reader sim-robot-gripper-object))
  (:default-initargs :name :sim)
  (:documentation "The embedded simulated robot (see MAKE-SIM-ROBOT).
Readers: SIM-ROBOT-SIM (the SIM), SIM-ROBOT-BELIEF (the belief state it
built, or NIL), SIM-ROBOT-WRENCH-FLUENT (where its frames go),
SIM-ROBOT-GRIPPER-OBJECT (the name of the gripper in the belief)."))

(defun %frame->wrench (stamp vector)
  (platform:make-wrench :force (tf:make-3d-vector (aref vector 0) (aref vector 1) (aref vector 2))
                        :torque (tf:make-3d-vector (aref vector 3) (aref vector 4) (aref vector 5))
                        :stamp stamp :frame :sensor))

(defun %order-specs (specs)
  "SPECS with every holder before the objects it holds."
  (let ((done '()) (out '()))
    (labels ((visit (spec depth)
               (let ((name (getf spec :name)))
                 (unless (member name done)
                   (when (> depth (length specs))
                     (error 'invalid-argument :name 'scene :value name
                                              :expected "a scene without holder cycles"))
                   (let ((holder (find (getf spec :holder) specs
                                       :key (lambda (s) (getf s :name)))))
                     (when holder (visit holder (1+ depth))))
                   (push name done)
                   (push spec out)))))
      (dolist (s specs) (visit s 0)))
    (nreverse out)))

(defun fill-belief (belief sim)
  "Add SIM's scene objects to BELIEF at the poses the robot believes (true
poses with SIM's seeded errors), holders attached loosely as in the specs.
Returns BELIEF."
  (dolist (spec (%order-specs (mapcar #'truth-object-spec
                                      (loop for o being the hash-values of (sim-objects sim)
                                            collect o))))
    (let ((name (getf spec :name)))
      (belief:add-object name (or (getf spec :type) :object) (getf spec :shape)
                         (believed-pose (sim-errors sim) name (getf spec :pose))
                         :holder (getf spec :holder) :belief belief)))
  belief)

(defun make-sim-robot (&rest args &key (sensor :ideal) (seed 0) scene errors
                                    (belief t) (wrench-fluent platform:*wrench-state-fluent*)
                                    (gripper-object :gripper) &allow-other-keys)
  "A simulated robot (a SIM-ROBOT) in the true world of SCENE (object specs,
see world.lisp) with the sensor preset SENSOR (:IDEAL or :REALISTIC) and
every random draw from SEED.  ERRORS, the seeded differences between truth
and belief, is a SCENE-ERRORS or a plist of MAKE-SCENE-ERRORS keys
(:LOCALISATION-ERROR :OBJECT-OFFSETS :GRASP-OFFSET, each NIL, :RANDOM or
explicit).  BELIEF: T (default) builds a fresh belief state from SCENE with
the errors applied (the robot owns and frees it); a BELIEF-STATE is filled
the same way (the caller owns it); NIL keeps no belief.  WRENCH-FLUENT
receives every valid frame as a WRENCH (default the global
*WRENCH-STATE-FLUENT*; give a fresh fluent to run several robots in one
process).  The other ARGS go to MAKE-SIM (:GRIPPER-POSE :SENSOR-OPTIONS
:WRIST-OPTIONS :FRICTION :GRASP-SLIP-FORCE :REAL-TIME-FACTOR :MAX-SPEED
:BASE-POSE :REACH …).  Free with DESTROY-SIM-ROBOT."
  (let* ((sim-args (loop for (k v) on args by #'cddr
                         unless (member k '(:sensor :seed :scene :errors :belief
                                            :wrench-fluent :gripper-object))
                           append (list k v)))
         (error-args (cond ((or (null errors) (scene-errors-p errors)) '())
                           ((listp errors) errors)
                           (t (error 'invalid-argument :name 'errors :value errors
                                                       :expected "a SCENE-ERRORS or a plist"))))
         (sink (lambda (stamp vector)
                 (setf (fl:value wrench-fluent) (%frame->wrench stamp vector))))
         (sim (apply #'make-sim :sensor sensor :seed seed :scene scene :sink sink
                                :errors (and (scene-errors-p errors) errors)
                                (append error-args sim-args)))
         (owned (eq belief t))
         (belief-state nil))
    (handler-bind ((serious-condition
                     (lambda (c) (declare (ignore c))
                       (when (and owned belief-state) (belief:destroy-belief-state belief-state))
                       (destroy-sim sim))))
      (setf belief-state (cond (owned (belief:make-belief-state :name :sim-robot))
                               ((null belief) nil)
                               (t belief)))
      (when belief-state (fill-belief belief-state sim))
      (make-instance 'sim-robot :sim sim :belief belief-state :owns-belief owned
                                :wrench-fluent wrench-fluent :gripper-object gripper-object))))

(defun destroy-sim-robot (robot)
  "Free ROBOT's simulation and the belief state it owns (idempotent)."
  (destroy-sim (sim-robot-sim robot))
  (when (and (slot-value robot 'owns-belief) (sim-robot-belief robot))
    (belief:destroy-belief-state (sim-robot-belief robot)))
  nil)

(defun call-with-sim-robot (function &rest make-sim-robot-args)
  "Call FUNCTION with a fresh SIM-ROBOT (MAKE-SIM-ROBOT-ARGS) bound to
*ROBOT*, its belief (when it has one) bound to *BELIEF*, and the robot
running as process module; free the robot afterwards, however FUNCTION
exits."
  (let ((robot (apply #'make-sim-robot make-sim-robot-args)))
    (unwind-protect
         (let ((platform:*robot* robot)
               (belief:*belief* (or (sim-robot-belief robot) belief:*belief*)))
           (desig:with-process-modules-running (robot)
             (funcall function robot)))
      (destroy-sim-robot robot))))

(defmacro with-sim-robot ((var &rest make-sim-robot-args) &body body)
  "Run BODY with VAR bound to a fresh simulated robot (MAKE-SIM-ROBOT-ARGS),
which is also *ROBOT* and the active process module; its belief is
*BELIEF*.  The robot is freed when BODY exits."
  `(call-with-sim-robot (lambda (,var) (declare (ignorable ,var)) ,@body)
                        ,@make-sim-robot-args))

;;; The platform generics

(defmethod platform:measured-gripper-pose ((robot sim-robot))
  (measured-tool-pose (sim-robot-sim robot)))

(defmethod platform:commanded-gripper-pose ((robot sim-robot))
  (sim-commanded-pose (sim-robot-sim robot)))

(defmethod platform:sensor-frame-pose ((robot sim-robot))
  (sensor-pose (sim-robot-sim robot)))

(defmethod platform:held-object ((robot sim-robot))
  (let ((held (sim-held (sim-robot-sim robot))))
    (and held (truth-object-name held))))

(defmethod platform:robot-time ((robot sim-robot))
  (sim-time (sim-robot-sim robot)))

(defmethod platform:robot-sleep ((robot sim-robot) seconds)
  (sim-idle (sim-robot-sim robot) seconds))

(defparameter *zeroing-settle* 0.2d0
  "Simulated seconds ZERO-WRENCH-SENSOR holds still before taring (the hand
of the compliant wrist settles in about 0.15 s).")

(defmethod platform:zero-wrench-sensor ((robot sim-robot))
  "Tare in software: hold still *ZEROING-SETTLE* s, average 10 frames, and
wait for the next frame, so that the wrench fluent holds a compensated
reading when this returns."
  (let ((sim (sim-robot-sim robot)))
    (prog1 (sim-zero-sensor sim :frames 10 :settle *zeroing-settle*)
      (sim-idle sim (sensor-period (sim-sensor-config sim))))))

(defmethod platform:robot-wrench-fluent ((robot sim-robot))
  (sim-robot-wrench-fluent robot))
