;;;; A platform ROBOT over the bare simulation of assembly.sim, for the
;;;; experiments and tests of this layer.
;;;;
;;;; Stopgap: the sim layer's own platform wrapper (MAKE-SIM-ROBOT) was not
;;;; written when these procedures were; when it lands, MAKE-TRIAL-ROBOT
;;;; should return it instead.  Differences that matter here: every robot
;;;; publishes to a fluent of its own (ROBOT-WRENCH-FLUENT), so trials can
;;;; run in parallel threads of one process without sharing a sensor.

(in-package #:assembly.plans)

(defvar *in-guarded-motion* nil
  "True in the thread running a guarded pushing motion of a SIM-ADAPTER-ROBOT.")

(defclass sim-adapter-robot (assembly.platform:robot)
  ((sim :initarg :sim :reader adapter-sim)
   (fluent :initarg :fluent :reader adapter-fluent))
  (:default-initargs :name :sim)
  (:documentation "A ROBOT executing the motion vocabulary on an
ASSEMBLY.SIM simulation.  Make with MAKE-TRIAL-ROBOT, free with
DESTROY-TRIAL-ROBOT."))

(defun make-trial-robot (&rest make-sim-args)
  "A fresh simulated robot: MAKE-SIM-ARGS go to ASSEMBLY.SIM:MAKE-SIM
(:SENSOR :SEED :SCENE :GRIPPER-POSE :MAX-SPEED :REACH …).  Its wrenches go
to a fluent of its own."
  (let* ((fluent (make-fluent :name :trial-wrench
                              :value (assembly.platform:make-wrench)))
         (sink (lambda (stamp v)
                 (setf (value fluent)
                       (assembly.platform:make-wrench
                        :force (make-3d-vector (aref v 0) (aref v 1) (aref v 2))
                        :torque (make-3d-vector (aref v 3) (aref v 4) (aref v 5))
                        :stamp stamp))
                 ;; a guarded motion stops in the physics step whose frame
                 ;; makes the guard true
                 (when *in-guarded-motion*
                   (let ((guard *motion-guard*))
                     (when (and guard (value guard))
                       (throw 'guard-stop :guard))))))
         (sim (apply #'assembly.sim:make-sim :sink sink make-sim-args)))
    (make-instance 'sim-adapter-robot :sim sim :fluent fluent)))

(defun destroy-trial-robot (robot)
  "Free ROBOT's simulation."
  (assembly.sim:destroy-sim (adapter-sim robot)))

(defmethod robot-wrench-fluent ((r sim-adapter-robot)) (adapter-fluent r))
(defmethod measured-gripper-pose ((r sim-adapter-robot))
  (assembly.sim:measured-tool-pose (adapter-sim r)))
(defmethod assembly.platform:commanded-gripper-pose ((r sim-adapter-robot))
  (assembly.sim::sim-commanded-pose (adapter-sim r)))
(defmethod sensor-frame-pose ((r sim-adapter-robot))
  (assembly.sim:sensor-pose (adapter-sim r)))
(defmethod held-object ((r sim-adapter-robot))
  (let ((h (assembly.sim::sim-held (adapter-sim r))))
    (and h (assembly.sim::truth-object-name h))))
(defmethod robot-time ((r sim-adapter-robot)) (assembly.sim:sim-time (adapter-sim r)))
(defmethod robot-sleep ((r sim-adapter-robot) seconds)
  (assembly.sim:sim-idle (adapter-sim r) seconds))
(defmethod zero-wrench-sensor ((r sim-adapter-robot))
  (assembly.sim:sim-zero-sensor (adapter-sim r)))

(defmethod assembly.designators:pm-execute ((r sim-adapter-robot) motion)
  (let ((sim (adapter-sim r))
        (type (assembly.designators:desig-prop-value motion :type)))
    (flet ((prop (k) (assembly.designators:desig-prop-value motion k)))
      (ecase type
        ((:reaching :retracting)
         (assembly.sim:sim-move-gripper sim (prop :poses) :motion type))
        (:pushing
         (if (and *motion-guard* (not (value *motion-guard*)))
             (when (eq :guard
                       (catch 'guard-stop
                         (let ((*in-guarded-motion* t))
                           (assembly.sim:sim-move-gripper sim (prop :poses) :motion type
                                                                            :watch-sensor t))))
               ;; stopped on the guard: the plan's watcher sees the same
               ;; fluent true and preempts this branch; wait for it
               (wait-for (fl-not *motion-guard*) :timeout 5d0)
               :guard-stop)
             (assembly.sim:sim-move-gripper sim (prop :poses) :motion type :watch-sensor t)))
        (:closing-gripper (assembly.sim:sim-set-opening sim 0d0))
        (:opening-gripper (assembly.sim:sim-set-opening sim 0.08d0))
        (:grasping (assembly.sim:sim-grasp sim (prop :object) :tolerance 1d0))
        (:releasing (assembly.sim:sim-release sim))
        (:detecting (assembly.sim:sim-detect sim (prop :object)))))))

(defun call-with-trial-robot (thunk &rest make-sim-args)
  "Call THUNK with a fresh trial robot (MAKE-SIM-ARGS as for
MAKE-TRIAL-ROBOT) bound to *ROBOT* and active as process module; free it
afterwards."
  (let ((robot (apply #'make-trial-robot make-sim-args)))
    (unwind-protect
         (let ((*robot* robot))
           (assembly.designators:with-process-modules-running (robot)
             (funcall thunk robot)))
      (destroy-trial-robot robot))))
