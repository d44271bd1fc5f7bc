;;;; Docstrings of the readers DEFSTRUCT, DEFCLASS and DEFINE-CONDITION make
;;;; for the exported structures of the sim (they cannot carry their own).

(in-package #:assembly.sim)

(macrolet ((document (&rest pairs)
             `(progn
                ,@(loop for (name doc) on pairs by #'cddr
                        collect `(setf (documentation ',name 'function) ,doc)))))
  (document
   ;; the simulation
   sim-sensor "The SENSOR-MODEL of SIM (its state: filter, delay line, counters)."
   sim-sensor-config "The SENSOR-CONFIG SIM's sensor was made with."
   sim-wrist-config "The WRIST-CONFIG of SIM's hand (stiffnesses, damping ratio, mode)."
   sim-errors "The SCENE-ERRORS between SIM's truth and the belief built from it."
   sim-held "The held TRUTH-OBJECT of SIM, or NIL (see TRUTH-OBJECT-NAME)."
   sim-steps "The number of physics steps SIM has taken."
   sim-commanded-pose "The tool pose SIM's arm was last commanded to (the current segment's end)."
   sim-sensor-timeout "Sensor periods without a valid frame after which a watched motion fails."
   sim-hand-inertia "The diagonal inertia (3d-vector, kg·m²) of SIM's hand body."
   sim-hand-mass "The mass (kg) of SIM's bare hand."
   sim-last-frame-time "Simulated time of the last valid frame SIM's sensor published."
   sim-contact-stiffness "Per-contact-point stiffness (N/m) of SIM's dynamic bodies, or NIL (rigid)."
   sim-grasp-slip-force "The force (N) beyond which SIM's grasp slips, or NIL (a rigid grasp)."
   sim-grasp-slip-torque "The torque (N·m) about the closing axis beyond which SIM's grasp turns, or NIL."
   sim-grasp-slipped "Metres plus radians the held part has slipped in SIM's hand since the grasp."
   truth-object-name "The name (keyword) of a TRUTH-OBJECT of the true world."
   ;; the platform robot
   sim-robot-sim "The SIM a SIM-ROBOT drives."
   sim-robot-belief "The belief state a SIM-ROBOT built (or was given), or NIL."
   sim-robot-wrench-fluent "The fluent a SIM-ROBOT sets to a WRENCH on every valid frame."
   sim-robot-gripper-object "The name of the gripper object in the SIM-ROBOT's belief (:GRIPPER)."
   ;; sensor configuration and model
   sensor-config-rate-hz "Publishing rate (Hz) of a SENSOR-CONFIG."
   sensor-config-force-noise "Gaussian force noise (N, sd per frame) of a SENSOR-CONFIG."
   sensor-config-torque-noise "Gaussian torque noise (N·m, sd per frame) of a SENSOR-CONFIG."
   sensor-config-force-drift "Force bias random-walk intensity (N/√s) of a SENSOR-CONFIG."
   sensor-config-torque-drift "Torque bias random-walk intensity (N·m/√s) of a SENSOR-CONFIG."
   sensor-config-lowpass-hz "First-order low-pass cut-off (Hz) of a SENSOR-CONFIG, or NIL."
   sensor-config-latency "Seconds between the physics and a published frame, of a SENSOR-CONFIG."
   sensor-config-stutter-probability "Chance a frame starts a dropout, of a SENSOR-CONFIG."
   sensor-config-stutter-frames "Mean dropout length (frames) of a SENSOR-CONFIG."
   sensor-config-nan-probability "Chance a frame is NaN, of a SENSOR-CONFIG."
   sensor-config-nan-times "Simulated times whose next frame is NaN, of a SENSOR-CONFIG."
   sensor-config-death-time "Simulated time from which a SENSOR-CONFIG's sensor is silent, or NIL."
   sensor-model-config "The SENSOR-CONFIG of a SENSOR-MODEL."
   sensor-model-frames "Valid frames a SENSOR-MODEL has published."
   sensor-model-dropped "Frames a SENSOR-MODEL dropped (stutter)."
   sensor-model-nan-frames "NaN frames a SENSOR-MODEL published."
   ;; wrist configuration
   wrist-config-mode "How the hand hangs on the wrist: :SPRING, :TRANSLATIONAL or :RIGID."
   wrist-config-linear-stiffness "Linear wrist stiffness (N/m) of a WRIST-CONFIG."
   wrist-config-angular-stiffness "Rotational wrist stiffness (N·m/rad) of a WRIST-CONFIG."
   wrist-config-damping-ratio "Fraction of critical damping of a WRIST-CONFIG."
   ;; scene errors
   scene-errors-localisation "The localisation error (x y yaw) of a SCENE-ERRORS."
   scene-errors-object-offsets "Per-object offsets (alist name → (dx dy dyaw)) of a SCENE-ERRORS."
   scene-errors-grasp-offset "The grasp offset (x y z, tool frame) of a SCENE-ERRORS."
   ;; condition readers
   gripper-motion-failure-motion "The motion (a keyword) that failed."
   gripper-motion-failure-reason "Why the motion failed (a string or NIL)."
   unreachable-gripper-goal-goal "The goal that was refused, as given."
   wrench-sensor-silent-last-frame "Simulated time of the last valid frame before the sensor fell silent."
   wrench-sensor-silent-at "Simulated time at which the motion was stopped."
   grasp-failed-object "The name of the object that could not be grasped."
   invalid-wrench-frame-values "A copy of the rejected 6-vector."
   invalid-wrench-frame-stamp "Simulated time of the rejected frame."
   unknown-sim-object-name "The name the true world lacks."))

(setf (documentation 'wrench-vector 'type)
      "A (SIMPLE-ARRAY DOUBLE-FLOAT (6)): Fx Fy Fz Tx Ty Tz in the sensor frame.")
