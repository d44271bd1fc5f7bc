;;;; Named configurations of the simulated robot: the sensor, the wrist
;;;; coupling between the commanded (kinematic) wrist and the dynamic hand,
;;;; friction and the grasp.  Scripts offer them as --sensor ideal|realistic.

(in-package #:assembly.sim)

(defstruct (wrist-config (:constructor %make-wrist-config))
  "How the dynamic hand hangs on the kinematic wrist.  MODE :SPRING (a 6-DOF
spring/damper), :TRANSLATIONAL (linear springs, rotations locked: the
torque is carried rigidly, as by the thesis' Gazebo fixed joint) or :RIGID.  Stiffness in N/m and N·m/rad; DAMPING-RATIO the
fraction of critical damping for the hand's mass and inertia."
  (mode :spring :type (member :spring :translational :rigid))
  (linear-stiffness 1500d0 :type double-float)
  (angular-stiffness 200d0 :type double-float)
  (damping-ratio 0.7d0 :type double-float))

(defun make-wrist-config (&key (mode :spring) (linear-stiffness 1500)
                            (angular-stiffness 200) (damping-ratio 0.7))
  "A WRIST-CONFIG, arguments checked (positive stiffnesses, damping ratio ≥ 0)."
  (unless (member mode '(:spring :translational :rigid))
    (error 'invalid-argument :name 'mode :value mode
                             :expected ":SPRING, :TRANSLATIONAL or :RIGID"))
  (flet ((pos (v n) (let ((d (check-finite v n 'make-wrist-config)))
                      (unless (plusp d)
                        (error 'invalid-argument :name n :value v :expected "a positive real"))
                      d)))
    (%make-wrist-config :mode mode
                        :linear-stiffness (pos linear-stiffness 'linear-stiffness)
                        :angular-stiffness (pos angular-stiffness 'angular-stiffness)
                        :damping-ratio (let ((z (check-finite damping-ratio 'damping-ratio)))
                                         (when (minusp z)
                                           (error 'invalid-argument :name 'damping-ratio
                                                                    :value damping-ratio
                                                                    :expected "≥ 0"))
                                         z))))

(defparameter +sensor-presets+
  '(:ideal
    (:sensor (:rate-hz 500)
     :wrist (:mode :translational :linear-stiffness 20000 :angular-stiffness 1000
             :damping-ratio 0.9)
     :friction 0.5 :grasp-slip-force nil :grasp-slip-torque nil
     :contact-stiffness 1d5 :contact-damping 300)
    :realistic
    (:sensor (:rate-hz 125 :lowpass-hz 5 :force-noise 0.05 :torque-noise 0.002
              :force-drift 0.01 :torque-drift 0.0005 :latency 0.01)
     :wrist (:mode :spring :linear-stiffness 1500 :angular-stiffness 200
             :damping-ratio 0.7)
     :friction 0.5 :grasp-slip-force 15 :grasp-slip-torque 0.3
     :contact-stiffness 1d5 :contact-damping 300))
  "The named configurations, as data (keyword → plist of initargs):

 | preset     | rate   | low-pass | noise F / T     | bias drift              | latency | wrist k lin / k rot / ζ          | friction | contacts (per point)    | grasp                      |
 |------------|--------|----------|-----------------|-------------------------|---------|----------------------------------|----------|-------------------------|----------------------------|
 | :ideal     | 500 Hz | none     | 0 / 0           | 0                       | 0       | 20000 N/m / locked / 0.9         | 0.5      | 1e5 N/m, 300 N·s/m      | rigid                      |
 | :realistic | 125 Hz | 5 Hz     | 0.05 N / 2 mN·m | 0.01 N/√s, 0.5 mN·m/√s  | 10 ms   | 1500 N/m / 200 N·m/rad / 0.7     | 0.5      | 1e5 N/m, 300 N·s/m      | slips above 15 N / 0.3 N·m |

Stutter, NaN frames and death are off in both; inject them with
SENSOR-OPTIONS (:stutter-probability, :nan-times, :death-time …).  Both
presets run the physics at 1 kHz; the arm moves at 5 cm/s and 0.5 rad/s,
accelerating at 0.5 m/s² and 5 rad/s² (MAKE-SIM :MAX-SPEED).

Rotational stiffness is capped at I/(4·dt²) per axis (I the hand's inertia
about that axis, dt the physics step) because Bullet's spring rows are
explicit; with the default hand that is about 250 N·m/rad at 1 kHz.

Contacts are soft (btCollisionObject contact stiffness/damping on every
dynamic body): a flat partial face contact then spreads its load over the
touching area, as Gazebo/ODE's soft contacts do in the thesis' §3.2.1
simulation, so an offset gives the torque signs of Fig. 3.3.  Four points
of a face contact make it 4e5 N/m, in series with the wrist (≈2 % softer
than the :ideal wrist alone).

The :realistic grasp holds the part on a joint of its own that slides along
the finger pads (tool y, z) and turns about the closing axis (tool x) when
it carries more than 15 N or 0.3 N·m (see grasp.lisp); the :ideal grasp is
rigid.

The :realistic wrist is the Cartesian stiffness the thesis' LWR-4+ joint
impedance (§4.3.1: 500…200 per joint) gives at the gripper, roughly.")

(defun %preset (name)
  (or (getf +sensor-presets+ name)
      (error 'invalid-argument :name 'sensor :value name
                               :expected (format nil "one of ~{~S~^, ~}"
                                                 (loop for (k) on +sensor-presets+ by #'cddr
                                                       collect k)))))

(defun sensor-preset (name &rest overrides)
  "The SENSOR-CONFIG of the preset NAME (:IDEAL or :REALISTIC), with the
initargs of MAKE-SENSOR-CONFIG in OVERRIDES replacing the preset's (e.g.
:DEATH-TIME 1.5).  Signals INVALID-ARGUMENT for an unknown NAME."
  (apply #'make-sensor-config (append overrides (getf (%preset name) :sensor))))

(defun wrist-preset (name &rest overrides)
  "The WRIST-CONFIG of the preset NAME, with MAKE-WRIST-CONFIG initargs in
OVERRIDES replacing the preset's."
  (apply #'make-wrist-config (append overrides (getf (%preset name) :wrist))))

(defun preset-value (name key)
  "The preset NAME's value for KEY (:FRICTION, :GRASP-SLIP-FORCE,
:GRASP-SLIP-TORQUE, :CONTACT-STIFFNESS, :CONTACT-DAMPING)."
  (getf (%preset name) key))
