;;;; assembly.asd — force-sensitive, self-recovering robot assembly plans.
;;;;
;;;; One system per layer so each can be loaded (and worked on) alone; the
;;;; umbrella system `assembly' loads all but ROS.  Dependencies point one
;;;; way: core <- transforms <- fluents <- language <- designators <-
;;;; bullet/belief <- platform <- sim <- plans; ros depends on sim.

(defsystem "assembly/core"
  :description "Condition root, small utilities, logging."
  :license "MIT"
  :depends-on ("alexandria" "bordeaux-threads")
  :pathname "src/core/"
  :serial t
  :components ((:file "package")
               (:file "conditions")
               (:file "utils")))

(defsystem "assembly/transforms"
  :description "3d vectors, quaternions, poses and transforms in double precision."
  :depends-on ("assembly/core")
  :pathname "src/transforms/"
  :serial t
  :components ((:file "package")
               (:file "vectors")
               (:file "quaternions")
               (:file "rotations")
               (:file "poses")))

(defsystem "assembly/fluents"
  :description "Event-driven fluents and fluent networks."
  :depends-on ("assembly/core" "trivial-garbage")
  :pathname "src/fluents/"
  :serial t
  :components ((:file "package")
               (:file "conditions")
               (:file "fluent")
               (:file "network")
               (:file "pulse")
               (:file "heartbeat")))

(defsystem "assembly/language"
  :description "Tasks, pursue/par, failure handling and retries."
  :depends-on ("assembly/fluents")
  :pathname "src/language/"
  :serial t
  :components ((:file "package")
               (:file "failures")
               (:file "tasks")
               (:file "combinators")
               (:file "failure-handling")))

(defsystem "assembly/designators"
  :description "A Prolog-lite engine, designators, perform and process modules."
  :depends-on ("assembly/language" "assembly/transforms")
  :pathname "src/designators/"
  :serial t
  :components ((:file "prolog-package")
               (:file "unify")
               (:file "engine")
               (:file "builtins")
               (:file "package")
               (:file "designator")
               (:file "resolution")
               (:file "process-modules")
               (:file "actions")))

(defsystem "assembly/bullet"
  :description "Bullet 3 physics through a C shim and CFFI."
  :depends-on ("assembly/transforms" "cffi" "trivial-garbage")
  :pathname "src/bullet-ffi/"
  :serial t
  :components ((:file "package")
               (:file "library")
               (:file "raw")
               (:file "handles")
               (:file "world")
               (:file "shapes")
               (:file "bodies")
               (:file "constraints")
               (:file "queries")
               (:file "meshes")))

(defsystem "assembly/belief"
  :description "The belief state: named objects, attachments, copies, contact points."
  :depends-on ("assembly/bullet" "assembly/designators")
  :pathname "src/belief/"
  :serial t
  :components ((:file "package")
               (:file "conditions")
               (:file "shapes")
               (:file "bullet-glue")
               (:file "objects")
               (:file "attachments")
               (:file "copies")
               (:file "contact")
               (:file "predicates")))

(defsystem "assembly/platform"
  :description "The process-module protocol every robot backend implements."
  :depends-on ("assembly/designators")
  :pathname "src/platform/"
  :serial t
  :components ((:file "package")
               (:file "wrench")
               (:file "protocol")
               (:file "logging")))

(defsystem "assembly/sim"
  :description "The embedded simulated robot with a wrench sensor model."
  :depends-on ("assembly/platform" "assembly/belief")
  :pathname "src/sim/"
  :serial t
  :components ((:file "package")
               (:file "rng")
               (:file "clock")
               (:file "sensor-model")
               (:file "presets")
               (:file "physics")
               (:file "conditions")
               (:file "core")
               (:file "world")
               (:file "gripper")
               (:file "motion")
               (:file "scene")
               (:file "grasp")
               (:file "robot")
               (:file "process-module")
               (:file "readers")))

(defsystem "assembly/plans"
  :description "Touch, push-adjust, classifiers, trajectories and the airplane."
  :depends-on ("assembly/sim" "lparallel" "yason")
  :pathname "src/plans/"
  :serial t
  :components ((:file "package")
               (:file "trajectories")
               (:file "classifiers")
               (:file "probe-classifier")
               (:file "voting")
               (:file "cop-search")
               (:file "motions")
               (:file "touch")
               (:file "push-adjust")
               (:file "airplane")
               (:file "figures")
               (:file "rigs")
               (:file "experiments")
               (:file "classifier-experiment")
               (:file "touch-experiment")
               (:file "assemble")
               (:file "batch")))

(defsystem "assembly"
  :description "Force-sensitive, self-recovering robot assembly plans (CRAM style)."
  :author "The assembly developers"
  :license "MIT"
  :version "0.1.0"
  :depends-on ("assembly/plans")
  :pathname "src/"
  :components ((:file "package"))
  :in-order-to ((test-op (test-op "assembly/tests"))))

(defsystem "assembly/tests"
  :description "FiveAM suites for every layer."
  :depends-on ("assembly" "fiveam")
  :pathname "tests/"
  :components ((:file "suite")
               ;; one file per layer; each helper edits only its own lines
               (:file "transforms" :depends-on ("suite"))
               (:file "fluents" :depends-on ("suite"))
               (:file "language" :depends-on ("suite"))
               (:file "prolog" :depends-on ("suite"))
               (:file "designators" :depends-on ("suite"))
               (:file "bullet" :depends-on ("suite"))
               (:file "belief" :depends-on ("suite"))
               (:file "sim" :depends-on ("suite"))
               (:file "plans" :depends-on ("suite"))
               (:file "plans-push" :depends-on ("suite"))
               (:file "plans-touch" :depends-on ("suite"))
               (:file "plans-classifier" :depends-on ("suite")))
  :perform (test-op (o c)
             (unless (uiop:symbol-call :assembly.tests :run-all)
               (error "assembly tests failed"))))

(defsystem "assembly/ros"
  :description "ROS 1 backend over roslisp."
  :depends-on ("assembly/sim" "roslisp" "geometry_msgs-msg" "std_srvs-srv"
               "std_msgs-msg" "tf2_msgs-msg" "visualization_msgs-msg" "yason")
  :pathname "src/ros/"
  :serial t
  :components ((:file "package")
               (:file "conditions")
               (:file "roslisp-fixes")
               (:file "processes")
               (:file "config")
               (:file "node")
               (:file "convert")
               (:file "tf-buffer")
               (:file "tf-ros")
               (:file "wrench")
               (:file "zeroing")
               (:file "motion-protocol")
               (:file "motion-ros")
               (:file "markers")
               (:file "robot")
               (:file "scenes")
               (:file "sim-node")
               (:file "documentation")))

(defsystem "assembly/ros-tests"
  :description "ROS integration tests (start their own roscore)."
  :depends-on ("assembly/ros" "assembly/tests")
  :pathname "tests/"
  :components ((:file "ros"))
  :perform (test-op (o c)
             (unless (uiop:symbol-call :assembly.tests :run-all :suite :ros)
               (error "assembly ROS tests failed"))))
