;;;; ROS backend tests (suite ASSEMBLY.TESTS:ROS, run by `scripts/run-tests ros').
;;;;
;;;; Pure parts (TF buffer, motion protocol) run without ROS.  Integration
;;;; tests start their own master on a free port (own ROS_HOME / ROS_LOG_DIR
;;;; under a temp dir) and their own sim-node processes, and stop every one
;;;; by its pid in an UNWIND-PROTECT, also when a check fails.  This
;;;; process's roslisp node (one per image) is started once and reconnects
;;;; to each test's fresh master on the same port — the reconnect path the
;;;; backend needs after a master restart anyway.

(defpackage #:assembly.tests.ros
  (:use #:cl #:fiveam #:assembly.core #:assembly.transforms #:assembly.ros)
  (:import-from #:assembly.tests #:with-timeout-and-leak-check #:approx=)
  (:import-from #:assembly.fluents #:value #:make-fluent #:fluent-pulse-count #:wait-for)
  (:import-from #:assembly.platform #:make-wrench #:wrench-force #:*wrench-state-fluent*
                #:measured-gripper-pose #:zero-wrench-sensor))

(in-package #:assembly.tests.ros)

(in-suite assembly.tests:ros)

(defun v (x y z) (make-3d-vector x y z))
(defun tf (x y z &optional (q (make-identity-rotation))) (make-transform (v x y z) q))
(defun yaw (a) (axis-angle->quaternion (v 0 0 1) a))

;;; The TF buffer (no ROS).

(test tf.interpolates-translation-and-slerps-rotation
  (let ((b (make-tf-buffer)))
    (tf-buffer-set b "map" "base" (tf 0 0 0) 10d0)
    (tf-buffer-set b "map" "base" (tf 1 2 0 (yaw 1d0)) 11d0)
    (let ((mid (lookup-transform b "map" "base" :time 10.25d0)))
      (is (approx= 0.25d0 (x (translation mid)) 1d-12))
      (is (approx= 0.5d0 (y (translation mid)) 1d-12))
      (is (approx= 0.25d0 (angle-between-quaternions (rotation mid) (make-identity-rotation)) 1d-9)))
    ;; the newest sample when no time is given
    (is (approx= 1d0 (x (translation (lookup-transform b "map" "base"))) 1d-12))))

(test tf.chains-through-common-ancestor
  (let ((b (make-tf-buffer)))
    ;; map -> base (x +1, yaw 90°) -> tool (x +0.5 in base); map -> table (y +2)
    (tf-buffer-set b "/map" "base" (tf 1 0 0 (yaw (/ pi 2))) 1d0)
    (tf-buffer-set b "base" "tool" (tf 0.5 0 0) 0d0 :static t)
    (tf-buffer-set b "map" "table" (tf 0 2 0) 1d0)
    (let ((tool-in-map (lookup-transform b "map" "tool")))
      (is (approx= 1d0 (x (translation tool-in-map)) 1d-9))
      (is (approx= 0.5d0 (y (translation tool-in-map)) 1d-9)))
    (let ((tool-in-table (lookup-transform b "table" "tool" :time 1d0)))
      (is (approx= 1d0 (x (translation tool-in-table)) 1d-9))
      (is (approx= -1.5d0 (y (translation tool-in-table)) 1d-9)))
    ;; and back: table in tool is the inverse
    (let ((p (transform-point (lookup-transform b "tool" "table")
                              (transform-point (lookup-transform b "table" "tool") (v 0.1d0 0.2d0 0.3d0)))))
      (is (approx= 0.1d0 (x p) 1d-9)) (is (approx= 0.3d0 (z p) 1d-9)))
    (is (equal '("base" "map" "table" "tool") (tf-buffer-frames b)))))

(test tf.refuses-unknown-disconnected-and-out-of-range
  (let ((b (make-tf-buffer :cache-time 1d0)))
    (tf-buffer-set b "map" "base" (tf 0 0 0) 10d0)
    (tf-buffer-set b "odom" "wheel" (tf 0 0 0) 10d0)
    (signals transform-unavailable (lookup-transform b "map" "nowhere"))
    (signals transform-unavailable (lookup-transform b "map" "wheel"))
    (signals transform-unavailable (lookup-transform b "map" "base" :time 9d0))
    (signals transform-unavailable (lookup-transform b "map" "base" :time 10.5d0))
    (is (can-transform-p b "map" "base" :time 10.05d0 :max-extrapolation 0.1d0))
    ;; history older than the cache time is dropped
    (tf-buffer-set b "map" "base" (tf 1 0 0) 12d0)
    (is (not (can-transform-p b "map" "base" :time 10d0)))
    ;; an out-of-order sample lands in order
    (tf-buffer-set b "map" "base" (tf 0.5 0 0) 11.5d0)
    (is (approx= 0.75d0 (x (translation (lookup-transform b "map" "base" :time 11.75d0))) 1d-12))))

;;; The motion protocol (no ROS).

(test motion-protocol.round-trips-goals-and-results
  (let* ((p (make-pose (v 0.1 -0.2 0.85) (yaw 0.3d0)))
         (g (make-motion-goal :client "/plan" :id 7 :motion :pushing :poses (list p p)
                              :constraints '(:base :torso) :collision-mode :allow-all
                              :object :holder :max-velocity 0.02d0))
         (g2 (decode-motion-goal (encode-motion-goal g))))
    (is (eq :pushing (motion-goal-motion g2)))
    (is (= 7 (motion-goal-id g2)))
    (is (equal '(:base :torso) (motion-goal-constraints g2)))
    (is (eq :allow-all (motion-goal-collision-mode g2)))
    (is (eq :holder (motion-goal-object g2)))
    (is (= 2 (length (motion-goal-poses g2))))
    (is (approx= 0d0 (pose-distance p (first (motion-goal-poses g2))) 1d-12))
    (is (approx= 0.02d0 (motion-goal-max-velocity g2) 1d-15))
    (let ((r (decode-motion-result
              (encode-motion-result (make-motion-result :client "/plan" :id 7 :status :preempted
                                                        :reason "cancelled" :pose p :held :wing)))))
      (is (eq :preempted (motion-result-status r)))
      (is (equal "cancelled" (motion-result-reason r)))
      (is (eq :wing (motion-result-held r)))
      (is (approx= 0d0 (pose-distance p (motion-result-pose r)) 1d-12)))))

(test motion-protocol.rejects-malformed-messages
  (signals bad-motion-message (decode-motion-goal "not json"))
  (signals bad-motion-message (decode-motion-goal "{\"protocol\":2,\"id\":1,\"motion\":\"reaching\"}"))
  (signals bad-motion-message (decode-motion-goal "{\"protocol\":1,\"id\":1,\"motion\":\"flying\"}"))
  (signals bad-motion-message
    (decode-motion-goal "{\"protocol\":1,\"id\":1,\"motion\":\"reaching\",\"poses\":[{\"position\":[1,2]}]}"))
  (signals bad-motion-message
    (decode-motion-result "{\"protocol\":1,\"id\":1,\"status\":\"fine\"}")))

(test config.rejects-unknown-keys
  (signals invalid-argument (make-ros-config :wrench-topik "/x"))
  (is (equal "/ft/wrench" (config-value (make-ros-config) :wrench-topic)))
  (is (equal "/my/ft" (config-value (make-ros-config :wrench-topic "/my/ft") :wrench-topic))))

;;; Integration: a master per test, one node in this process.

(defvar *port* nil "The master port of this test run (fixed so the node reconnects).")
(defvar *master* nil "The master CHILD-PROCESS of the running test.")

(defun %uri () (master-uri-for-port *port*))

(defun %config (&rest overrides)
  ;; a lost result fails the test in 15 s instead of hanging it
  (apply #'make-ros-config :master-uri (%uri) :node-name "assembly_test"
         :sensor-period 0.01d0 :motion-timeout 15d0 overrides))

(defun %poll-until (fn timeout)
  "Poll FN (a cross-process condition: nothing to synchronise on) until true
or TIMEOUT seconds; its value or NIL."
  (let ((deadline (+ (monotonic-seconds) timeout)))
    (loop (let ((v (funcall fn))) (when v (return v)))
          (when (> (monotonic-seconds) deadline) (return nil))
          (sleep 0.02))))

(defun %sim-node-path ()
  (namestring (asdf:system-relative-pathname "assembly" "scripts/sim-node")))

(defun %start-sim-node (&rest args)
  "Start scripts/sim-node against this test's master with ARGS."
  (start-child-process (%sim-node-path)
                       (list* "--master-uri" (%uri) args)
                       :name (format nil "sim-node ~{~A~^ ~}" args)
                       :log (merge-pathnames (format nil "sim-node-~D.log" (random 100000))
                                             (or *ros-scratch-directory* #p"/tmp/"))))

(defun %wait-for-driver (robot &key (timeout 30))
  "Wait until the sim node behind ROBOT is up: its motion server is
connected both ways and fresh wrench readings arrive (polled: the node is
another process)."
  (let ((start (fluent-pulse-count *wrench-state-fluent*)))
    (and (%poll-until (lambda ()
                        (or (notevery #'child-process-alive-p *children*) ; died: give up
                            (and (motion-client-connected-p (ros-robot-motion-client robot))
                                 (> (fluent-pulse-count *wrench-state-fluent*) (+ start 3)))))
                      timeout)
         (every #'child-process-alive-p *children*))))

(defvar *children* '() "The sim-node processes of the running test.")

(defun call-with-ros-world (thunk)
  (unless *port* (setf *port* (free-port)))
  (let ((children '()) (before (live-children)))
    (unwind-protect
         (progn
           (setf *master* (start-master :port *port*))
           (if (ros-running-p)
               (is (reconnect-now) "the node did not re-register with the new master")
               (start-ros :config (%config)))
           ;; A PLAN-FAILURE is not an ERROR, so FiveAM would not catch it.
           (handler-case
               (funcall thunk (lambda (&rest args)
                                (let ((c (apply #'%start-sim-node args)))
                                  (push c children)
                                  (setf *children* children)
                                  c)))
             (plan-failure (c) (fail "unexpected ~S: ~A" (type-of c) c))))
      (setf *children* '())
      (dolist (c children) (stop-child-process c))
      (when *master* (stop-master *master*) (setf *master* nil))
      ;; anything else this test started (say, a master a timeout interrupted
      ;; before the test could record it)
      (dolist (c (set-difference (live-children) before)) (stop-child-process c))
      ;; the masters' ROS_HOME / log folders and the sim nodes' logs
      (remove-ros-scratch-directory)
      (label-roslisp-threads))))

(defmacro with-ros-world ((spawn) &body body)
  "Run BODY with a fresh master on the run's port and this process's node
registered with it; SPAWN names a function starting a sim node with the
given command-line strings (stopped by pid afterwards)."
  `(call-with-ros-world (lambda (,spawn) (declare (ignorable ,spawn)) ,@body)))

;; after WITH-ROS-WORLD: a macro must be defined before a test that uses it is compiled
(test ros.private-parameters-override-the-configuration
  (with-timeout-and-leak-check (30)
    (with-ros-world (spawn)
      (roslisp:set-param "~wrench_topic" "/robot/ft/wrench")
      (roslisp:set-param "~zeroing_timeout" 3)
      (unwind-protect
           (let ((c (config-from-parameters (%config))))
             (is (equal "/robot/ft/wrench" (config-value c :wrench-topic)))
             (is (eql 3d0 (config-value c :zeroing-timeout)))
             (is (equal "tool_frame" (config-value c :tool-frame))))
        (roslisp:delete-param "~wrench_topic")
        (roslisp:delete-param "~zeroing_timeout")))))

(test ros.master-absent-is-a-typed-error-naming-the-uri
  (let* ((port (free-port))
         (uri (master-uri-for-port port))
         (c (handler-case (progn (start-ros :config (make-ros-config :master-uri uri)) nil)
              (master-unreachable (e) e))))
    (is (typep c 'master-unreachable))
    (is (equal uri (and c (master-unreachable-uri c))))
    (is (search uri (princ-to-string c)))))

(test ros.wrench-topic-to-fluent-drops-stale-and-non-finite
  (with-timeout-and-leak-check (30)
    (with-ros-world (spawn)
      (let* ((fluent (make-fluent :name :test-wrench))
             (sub (start-wrench-subscriber :topic "/test/wrench" :fluent fluent :max-age 0.5d0))
             (pub (roslisp:advertise "/test/wrench" "geometry_msgs/WrenchStamped")))
        (unwind-protect
             (progn
               (is (%poll-until (lambda () (plusp (roslisp:num-subscribers pub))) 5))
               (let ((before (fluent-pulse-count fluent)))
                 (dotimes (i 10)
                   (roslisp:publish pub (wrench->msg (make-wrench :force (v 1 2 3) :stamp (ros-time-now))
                                                     :seq i)))
                 ;; one stale reading, published last
                 (roslisp:publish pub (wrench->msg (make-wrench :force (v 9 9 9)
                                                                :stamp (- (ros-time-now) 5))))
                 (is (%poll-until (lambda () (= 1 (wrench-dropped-stale sub))) 5))
                 (is (= 10 (wrench-received sub)))
                 (is (= 10 (- (fluent-pulse-count fluent) before)))
                 (is (approx= 2d0 (y (wrench-force (value fluent))) 1d-12)))
               ;; roslisp cannot serialise a NaN, so hand the callback a decoded message
               (assembly.ros::%on-wrench
                sub (roslisp:make-message "geometry_msgs/WrenchStamped"
                                          (:stamp :header) (ros-time-now)
                                          (:x :force :wrench) (sb-kernel:make-double-float -524288 0)))
               (is (= 1 (wrench-dropped-non-finite sub)))
               (is (= 10 (wrench-received sub))))
          (stop-wrench-subscriber sub)
          (roslisp:unadvertise "/test/wrench"))))))

(test ros.zeroing-falls-back-to-software-when-service-absent
  (with-timeout-and-leak-check (30)
    (with-ros-world (spawn)
      (let* ((fluent (make-fluent :name :test-wrench))
             (sub (start-wrench-subscriber :topic "/test/wrench2" :fluent fluent :max-age 1d0))
             (pub (roslisp:advertise "/test/wrench2" "geometry_msgs/WrenchStamped")))
        (unwind-protect
             (progn
               (is (%poll-until (lambda () (plusp (roslisp:num-subscribers pub))) 5))
               (roslisp:publish pub (wrench->msg (make-wrench :force (v 0 0 -4) :stamp (ros-time-now))))
               (is (%poll-until (lambda () (wrench-raw sub)) 5))
               (let ((t0 (monotonic-seconds)))
                 (is (eq :software (zero-over-ros sub :service "/no/such/update_offset"
                                                      :service-type "std_srvs/Trigger"
                                                      :timeout 0.3d0)))
                 (is (< (- (monotonic-seconds) t0) 2d0)))
               (is (approx= 0d0 (z (wrench-force (value fluent))) 1d-12))
               ;; the offset applies to later readings
               (roslisp:publish pub (wrench->msg (make-wrench :force (v 0 0 -5) :stamp (ros-time-now))))
               (is (%poll-until (lambda () (= 2 (wrench-received sub))) 5))
               (is (approx= -1d0 (z (wrench-force (value fluent))) 1d-12)))
          (stop-wrench-subscriber sub)
          (roslisp:unadvertise "/test/wrench2"))))))

(test ros.logging-robot-node-serves-motions-tf-and-zeroing
  ;; A logging robot (no physics) in another process: its motions jump to
  ;; the last pose, which TF must report here; its zeroing service works,
  ;; and a hanging one times out into software zeroing.
  (with-timeout-and-leak-check (60)
    (with-ros-world (spawn)
      (funcall spawn "--robot" "logging" "--fake-wrench-hz" "125" "--node-name" "sim_a")
      (funcall spawn "--robot" "logging" "--node-name" "sim_hang" "--zeroing" "hang"
               "--zeroing-service" "/hang/update_offset" "--wrench-topic" "/hang/wrench")
      (let ((robot (make-ros-robot :config (%config))))
        (unwind-protect
             (progn
               (is (%wait-for-driver robot) "the sim node did not come up")
               (let* ((goal (make-pose (v 0.4 0.1 0.9) (yaw 0.5d0)))
                      (motion (assembly.designators:make-designator
                               :motion `((:type :reaching) (:poses (,goal))
                                         (:collision-mode :avoid-all) (:constraints (:base))))))
                 (assembly.designators:pm-execute robot motion)
                 (is (%poll-until (lambda ()
                                    (ignore-errors
                                     (< (pose-distance goal (measured-gripper-pose robot)) 1d-6)))
                                  5)
                     "TF does not show the gripper at the goal")
                 (is (eq :hardware (zero-wrench-sensor robot))))
               (let ((t0 (monotonic-seconds)))
                 (is (roslisp:wait-for-service "/hang/update_offset" 20))
                 (is (eq :software (zero-over-ros (ros-robot-wrench robot)
                                                  :service "/hang/update_offset"
                                                  :service-type "std_srvs/Trigger"
                                                  :timeout 0.5d0)))
                 (is (< (- (monotonic-seconds) t0) 3d0))))
          (close-ros-robot robot))))))

(test ros.master-restart-fails-gated-step-and-reconnects
  (with-timeout-and-leak-check (60)
    (with-ros-world (spawn)
      (funcall spawn "--robot" "logging" "--fake-wrench-hz" "125" "--node-name" "sim_b")
      (let ((robot (make-ros-robot :config (%config))))
        (unwind-protect
             (progn
               (is (%wait-for-driver robot) "the sim node did not come up")
               (is (value *master-connected-fluent*))
               (let ((reconnects (reconnect-count)))
                 ;; kill the master (by pid) and start another on the same port
                 (kill-child-process *master*)
                 (setf *master* nil)
                 (is (wait-for (assembly.fluents:fl-not *master-connected-fluent*) :timeout 5))
                 ;; a plan step gated on the master fails while it is gone
                 (signals ros-connection-lost
                   (assembly.designators:pm-execute
                    robot (assembly.designators:make-designator
                           :motion `((:type :reaching) (:poses (,(make-identity-pose)))))))
                 (setf *master* (start-master :port *port*))
                 (is (wait-for *master-connected-fluent* :timeout 10) "no reconnect")
                 (is (> (reconnect-count) reconnects))
                 ;; the sim node's registrations are gone with the old master, but
                 ;; the peer-to-peer connections survive: motions still work
                 (let ((goal (make-pose (v 0.3 0 1) (make-identity-rotation))))
                   (assembly.designators:pm-execute
                    robot (assembly.designators:make-designator
                           :motion `((:type :reaching) (:poses (,goal)))))
                   (is (%poll-until (lambda ()
                                      (ignore-errors
                                       (< (pose-distance goal (measured-gripper-pose robot)) 1d-6)))
                                    5)))))
          (close-ros-robot robot))))))

(defun %cube-marker (array)
  (find-if (lambda (m) (and (= 1 (visualization_msgs-msg:type m))
                            (= 0 (visualization_msgs-msg:action m))))
           (visualization_msgs-msg:markers array)))

(defun %ours-p (array belief)
  "True when the belief MarkerArray ARRAY shows the block where BELIEF has it."
  (let ((cube (%cube-marker array)))
    (and cube (< (pose-distance (msg->pose (visualization_msgs-msg:pose cube))
                                (assembly.belief:object-pose :block :belief belief))
                 1d-9))))

(test ros.belief-and-goal-markers-reach-rviz-topics
  (with-timeout-and-leak-check (30)
    (with-ros-world (spawn)
      (let* ((belief (make-scene-belief :touch-block))
             (markers (make-marker-publisher :config (%config)))
             (got (make-fluent :name :markers :value '()))
             (subs (list (assembly.ros::%subscribe "/assembly/belief_markers"
                                                   "visualization_msgs/MarkerArray"
                                                   (lambda (m) (setf (value got) (cons (cons :belief m) (value got)))))
                         (assembly.ros::%subscribe "/assembly/goal_markers"
                                                   "visualization_msgs/MarkerArray"
                                                   (lambda (m) (setf (value got) (cons (cons :goals m) (value got))))))))
        (unwind-protect
             (progn
               ;; Latched topics: a subscriber gets the last array on connecting
               ;; (which may be an earlier test's), then ours.  The subscriber's
               ;; connection to our new publication is set up asynchronously
               ;; (master -> publisherUpdate -> connect), so publish again each
               ;; half second until both arrays have arrived (a re-publish of a
               ;; latched array is idempotent), for at most 10 s.
               (flet ((ours-p (l)
                        (and (find-if (lambda (e) (and (eq (car e) :goals)
                                                       (= 3 (length (visualization_msgs-msg:markers (cdr e))))))
                                      l)
                             (find-if (lambda (e) (and (eq (car e) :belief) (%ours-p (cdr e) belief)))
                                      l))))
                 (is (loop repeat 20
                           do (publish-belief-state markers :belief belief)
                              (publish-goal-poses markers (list (make-pose (v 0.5d0 0 0.1d0) (make-identity-rotation))
                                                                (make-pose (v 0.6d0 0 0.1d0) (make-identity-rotation))))
                           thereis (wait-for (assembly.fluents:fl-funcall #'ours-p got) :timeout 0.5d0))))
               (let* ((b (cdr (find-if (lambda (e) (and (eq (car e) :belief) (%ours-p (cdr e) belief)))
                                       (value got))))
                      (g (cdr (find-if (lambda (e) (and (eq (car e) :goals)
                                                        (= 3 (length (visualization_msgs-msg:markers (cdr e))))))
                                       (value got))))
                      (bm (and b (coerce (visualization_msgs-msg:markers b) 'list)))
                      (cube (find-if (lambda (m) (and (= 1 (visualization_msgs-msg:type m))
                                                      (= 0 (visualization_msgs-msg:action m))))
                                     bm)))
                 (when (and b g)          ; otherwise the wait above has failed already
                 ;; DELETEALL, the block's cube, its label
                 (is (= 3 (length bm)))
                 (is (not (null cube)) "no cube marker in ~S" bm)
                 (is (= 3 (visualization_msgs-msg:action (first bm))))
                 (when cube
                   (is (approx= 0.06d0 (geometry_msgs-msg:x (visualization_msgs-msg:scale cube)) 1d-9))
                   (is (approx= 0d0 (pose-distance (msg->pose (visualization_msgs-msg:pose cube))
                                                   (assembly.belief:object-pose :block :belief belief))
                                1d-9)))
                 (is (find "block" bm :key #'visualization_msgs-msg:text :test #'equal))
                 (is (= 3 (length (visualization_msgs-msg:markers g)))))))
          (dolist (s subs) (assembly.ros::%unsubscribe s))
          (assembly.belief:destroy-belief-state belief))))))

;;; End to end against the simulated robot in another process.

(defun %pose-now (robot)
  "The measured gripper pose, or NIL while TF has none (TRANSFORM-UNAVAILABLE
is a plan failure, which IGNORE-ERRORS would let through)."
  (handler-case (measured-gripper-pose robot) (serious-condition () nil)))

(defun %wait-tf-messages (robot n &key (timeout 5))
  "Wait until N more TF messages reached ROBOT's listener (polled)."
  (let* ((l (ros-robot-tf robot))
         (start (tf-listener-received l)))
    (%poll-until (lambda () (>= (tf-listener-received l) (+ start n))) timeout)))

(test ros.touch-over-ros-corrects-the-belief
  ;; The plans' touch procedure in this process drives the simulated robot
  ;; in the sim node through the master; the believed block is 1 cm off
  ;; along x, and touching it along +x must pull the belief to the truth.
  (with-timeout-and-leak-check (120)
    (with-ros-world (spawn)
      ;; simulated time runs twice as fast as the wall clock: a faster test
      (funcall spawn "--scene" "touch-block" "--tf-rate" "100" "--real-time-factor" "2"
               "--node-name" "sim_touch")
      (let ((robot (make-ros-robot :config (%config)))
            (belief (make-scene-belief :touch-block))
            (true-x (x (origin (getf (first (getf (scene-definition :touch-block) :scene))
                                     :pose)))))
        (unwind-protect
             (progn
               (is (%wait-for-driver robot :timeout 60) "the sim node did not come up")
               (let ((before (x (origin (assembly.belief:object-pose :block :belief belief)))))
                 (is (approx= 0.01d0 (- true-x before) 1d-9) "the scene's belief error changed")
                 (let ((assembly.belief:*belief* belief)
                       (assembly.platform:*robot* robot))
                   (assembly.designators:with-process-modules-running (robot)
                     (assembly.plans:touch :block :+x))
                   (publish-belief-state (ros-robot-markers robot)))
                 (let ((after (x (origin (assembly.belief:object-pose :block :belief belief)))))
                   (format t "~&    [touch over ROS: belief x error ~,2F mm -> ~,2F mm]~%"
                           (* 1000 (- before true-x)) (* 1000 (- after true-x)))
                   (is (< (abs (- after true-x)) 0.003d0)
                       "belief x ~,4F, truth ~,4F (was ~,4F)" after true-x before)
                   (is (< (abs (- after true-x)) (abs (- before true-x))))))
               ;; detecting over ROS returns the perceived pose (sim noise ~1 mm)
               (let ((seen (assembly.designators:pm-execute
                            robot (assembly.designators:make-designator
                                   :motion '((:type :detecting) (:object :block))))))
                 (is (typep seen 'pose))
                 (is (< (abs (- (x (origin seen)) true-x)) 0.005d0))))
          (close-ros-robot robot)
          (assembly.belief:destroy-belief-state belief))))))

(test ros.wrench-publisher-killed-mid-push-fails-the-push-and-stops-the-gripper
  ;; The wrench comes through a separate force-torque driver process; it is
  ;; killed (SIGKILL) while a long push runs.
  (with-timeout-and-leak-check (120)
    (with-ros-world (spawn)
      (funcall spawn "--robot" "sim" "--wrench-topic" "/sim/ft_raw" "--zeroing" "absent"
               "--tf-rate" "100" "--node-name" "sim_push")
      (let* ((driver (funcall spawn "--ft-driver" "--in-topic" "/sim/ft_raw"
                              "--node-name" "ft_driver"))
             (robot (make-ros-robot :config (%config)))
             (period (config-value (ros-robot-config robot) :sensor-period))
             (outcome nil) (t-fail nil))
        (unwind-protect
             (progn
               (is (%wait-for-driver robot :timeout 60) "sim node or ft driver did not come up")
               (let* ((start (measured-gripper-pose robot))
                      (goal (translate-pose start :x 0.2d0)) ; 4 s at 5 cm/s, in free space
                      (worker (bt:make-thread
                               (lambda ()
                                 (handler-case
                                     (progn (assembly.designators:pm-execute
                                             robot (assembly.designators:make-designator
                                                    :motion `((:type :pushing) (:poses (,goal))
                                                              (:collision-mode :allow-all))))
                                            (setf outcome :finished))
                                   (serious-condition (c) (setf outcome c)))
                                 (setf t-fail (monotonic-seconds)))
                               :name "push worker")))
                 ;; kill the driver once the gripper is moving
                 (is (%poll-until (lambda () (let ((p (%pose-now robot)))
                                               (and p (> (pose-distance start p) 0.01d0))))
                                  10)
                     "the push did not start")
                 (let ((t-kill (monotonic-seconds)))
                   (kill-child-process driver)
                   (bt:join-thread worker)
                   (let* ((sub (ros-robot-wrench robot))
                          (closed (wrench-last-closed sub))
                          (total (- t-fail t-kill))
                          (reaction (and closed (- t-fail closed))))
                     (format t "~&    [push failed ~,1F ms after the driver was killed (connection seen closed after ~,1F ms, push failed ~,1F ms later); two periods ~,1F ms]~%"
                             (* 1000 total) (* 1000 (- (or closed t-fail) t-kill))
                             (* 1000 (or reaction -1)) (* 2000 period))
                     (is (typep outcome 'wrench-stream-lost) "the push ended with ~S" outcome)
                     (is (typep outcome 'assembly.fluents:fluent-inactive))
                     ;; detected by the closed connection, not by the silence fallback
                     (is (and (typep outcome 'wrench-stream-lost)
                              (search "disconnected" (ros-connection-lost-what outcome))))
                     (is (and closed (>= closed t-kill)) "no closed connection recorded")
                     ;; ours: from the closed connection to the failed push (wake-up,
                     ;; unwind, cancel) within one sensor period
                     (is (and reaction (<= reaction period))
                         "the push failed ~,1F ms after the connection closed" (* 1000 (or reaction -1)))
                     ;; the kernel's and the scheduler's: the dead process's socket
                     ;; closing.  Typically 5-20 ms; 72 ms seen at a load of 6 on 2
                     ;; cores; always well inside the silence limit's cap.
                     (is (<= total 0.1d0) "failed ~,1F ms after the kill" (* 1000 total))))
                 ;; the gripper stops: still after the cancel, far from the goal
                 (is (%wait-tf-messages robot 10))
                 (let ((p1 (%pose-now robot)))
                   (is (%wait-tf-messages robot 20))
                   (let ((p2 (%pose-now robot)))
                     (is (< (pose-distance p1 p2) 0.0005d0)
                         "still moving: ~,2F mm in 0.2 s" (* 1000 (pose-distance p1 p2)))
                     (is (> (pose-distance p2 goal) 0.1d0))))))
          (close-ros-robot robot))))))

(defun %push-motion (goal)
  (assembly.designators:make-designator
   :motion `((:type :pushing) (:poses (,goal)) (:collision-mode :allow-all))))

(defun %start-wrench-thread (topic hz)
  "Publish a zero wrench on TOPIC at HZ from a new thread until the returned
stop function is called; that function joins the thread and returns the
MONOTONIC-SECONDS of the last publish."
  (let* ((pub (roslisp:advertise topic "geometry_msgs/WrenchStamped"))
         (stop nil) (last nil)
         (th (bt:make-thread
              (lambda ()
                (let ((next (monotonic-seconds)) (period (/ 1d0 hz)))
                  (loop until stop
                        do (assembly.ros::%publish
                            pub (wrench->msg (make-wrench :stamp (ros-time-now))))
                           (setf last (monotonic-seconds))
                           (incf next period)
                           ;; pacing a sensor, not waiting for another thread
                           (let ((wait (- next (monotonic-seconds))))
                             (when (plusp wait) (sleep wait))))))
              :name "test wrench publisher")))
    (lambda () (setf stop t) (bt:join-thread th) last)))

(test ros.silent-sensor-fails-the-push-within-the-jitter-sized-limit
  ;; The driver (sim node) stays up and so does the wrench publisher's
  ;; connection (a thread here), but the sensor falls silent mid-push: the
  ;; push fails once SILENCE-LIMIT (gate + slack from the observed
  ;; inter-arrival jitter) is over, not after the fixed gate + 0.1 s.  A
  ;; short push before it, with the sensor alive, must succeed.
  (with-timeout-and-leak-check (90)
    (with-ros-world (spawn)
      (funcall spawn "--robot" "sim" "--wrench-topic" "/sim/ft_raw" "--zeroing" "absent"
               "--tf-rate" "100" "--node-name" "sim_silent")
      (let* ((topic "/test/silent/wrench")
             (stop-sensor nil)
             (robot (make-ros-robot :config (%config :wrench-topic topic)))
             (sub (ros-robot-wrench robot))
             (outcome nil) (t-fail nil) (limit nil) (t-last nil))
        (unwind-protect
             (progn
               ;; the node is up when its motion server and TF reach us
               (is (%poll-until (lambda () (and (motion-client-connected-p
                                                 (ros-robot-motion-client robot))
                                                (%pose-now robot)))
                                60)
                   "the sim node did not come up")
               (setf stop-sensor (%start-wrench-thread topic 100))
               ;; enough readings for a jitter estimate (+JITTER-MIN-READINGS+)
               (is (%poll-until (lambda () (> (wrench-received sub) 300)) 15))
               (let ((start (measured-gripper-pose robot)))
                 ;; a normal push (2 cm, 0.4 s) with the sensor alive succeeds
                 (is (eq :finished
                         (handler-case (progn (assembly.designators:pm-execute
                                               robot (%push-motion (translate-pose start :x 0.02d0)))
                                              :finished)
                           (serious-condition (c) c))))
                 (let* ((goal (translate-pose (measured-gripper-pose robot) :x 0.2d0))
                        (worker (bt:make-thread
                                 (lambda ()
                                   (handler-case
                                       (progn (assembly.designators:pm-execute robot (%push-motion goal))
                                              (setf outcome :finished))
                                     (serious-condition (c) (setf outcome c)))
                                   (setf t-fail (monotonic-seconds)))
                                 :name "push worker")))
                   (is (%poll-until (lambda () (let ((p (%pose-now robot)))
                                                 (and p (> (pose-distance start p) 0.03d0))))
                                    10)
                       "the push did not start")
                   (setf limit (silence-limit robot)
                         t-last (funcall stop-sensor)
                         stop-sensor nil)
                   (bt:join-thread worker)
                   (let ((silence (- t-fail t-last))
                         (old (+ (* 2 (config-value (ros-robot-config robot) :sensor-period))
                                 (config-value (ros-robot-config robot) :silence-slack))))
                     (format t "~&    [silent sensor: push failed ~,1F ms after the last reading; limit ~,1F ms (max gap ~,1F ms); fixed bound was ~,1F ms]~%"
                             (* 1000 silence) (* 1000 limit)
                             (* 1000 (or (wrench-max-recent-gap sub) 0)) (* 1000 old))
                     (is (typep outcome 'wrench-stream-lost) "the push ended with ~S" outcome)
                     (is (wrench-publisher-connected-p sub) "the publisher should still be connected")
                     (is (>= silence (* 0.9d0 limit)) "failed ~,1F ms into a ~,1F ms limit"
                         (* 1000 silence) (* 1000 limit))
                     ;; limit + the watchdog's wake-up and the cancel, on a shared machine
                     (is (<= silence (+ limit 0.02d0)) "failed only ~,1F ms after the last reading (limit ~,1F ms)"
                         (* 1000 silence) (* 1000 limit))
                     (is (<= limit old)))
                   ;; the gripper stops
                   (is (%wait-tf-messages robot 10))
                   (let ((p1 (%pose-now robot)))
                     (is (%wait-tf-messages robot 20))
                     (is (< (pose-distance p1 (%pose-now robot)) 0.0005d0) "still moving")))))
          (when stop-sensor (funcall stop-sensor))
          (close-ros-robot robot)
          (ignore-errors (roslisp:unadvertise topic)))))))

(test ros.grasp-and-release-over-ros
  ;; The motion protocol's grasping and releasing against the simulated
  ;; robot in another process: reach next to the block, grasp it, lift it
  ;; (the detected block moves with the gripper), release it; a grasp out
  ;; of reach and a release of the wrong object are failures the driver
  ;; reports (ABORTED), not silence.
  (with-timeout-and-leak-check (90)
    (with-ros-world (spawn)
      (funcall spawn "--scene" "touch-block" "--tf-rate" "100" "--real-time-factor" "2"
               "--node-name" "sim_grasp")
      (let ((robot (make-ros-robot :config (%config))))
        (flet ((motion (&rest props) (assembly.designators:make-designator :motion props))
               (detect () (assembly.designators:pm-execute
                           robot (assembly.designators:make-designator
                                  :motion '((:type :detecting) (:object :block))))))
          (unwind-protect
               (progn
                 (is (%wait-for-driver robot :timeout 60) "the sim node did not come up")
                 (let* ((block0 (detect))
                        (down (axis-angle->quaternion (v 1 0 0) pi)) ; tool z down
                        (above (make-pose (v (x (origin block0)) (y (origin block0)) 0.08d0) down))
                        (lifted (translate-pose above :z 0.1d0))
                        (z1 nil))
                   (is (typep block0 'pose))
                   ;; out of reach: the driver aborts the grasp
                   (signals motion-goal-failed
                     (assembly.designators:pm-execute robot (motion '(:type :grasping) '(:object :block))))
                   (is (null (assembly.platform:held-object robot)))
                   (assembly.designators:pm-execute robot (motion '(:type :opening-gripper)))
                   (assembly.designators:pm-execute
                    robot (motion '(:type :reaching) `(:poses (,above)) '(:collision-mode :allow-all)))
                   (assembly.designators:pm-execute robot (motion '(:type :grasping) '(:object :block)))
                   (is (eq :block (assembly.platform:held-object robot)) "held ~S" (assembly.platform:held-object robot))
                   (assembly.designators:pm-execute
                    robot (motion '(:type :reaching) `(:poses (,lifted)) '(:collision-mode :allow-all)))
                   (let ((block1 (detect)))
                     (format t "~&    [grasp over ROS: block z ~,1F mm -> ~,1F mm after a 100 mm lift]~%"
                             (* 1000 (z (origin block0))) (* 1000 (z (origin block1))))
                     (setf z1 (z (origin block1)))
                     (is (approx= 0.1d0 (- z1 (z (origin block0))) 0.01d0)))
                   ;; releasing another object than the held one is refused
                   (signals motion-goal-failed
                     (assembly.designators:pm-execute robot (motion '(:type :releasing) '(:object :wing))))
                   (is (eq :block (assembly.platform:held-object robot)))
                   (assembly.designators:pm-execute robot (motion '(:type :releasing) '(:object :block)))
                   (is (null (assembly.platform:held-object robot)))
                   ;; let go: the gripper moves away, the block does not follow
                   (assembly.designators:pm-execute
                    robot (motion '(:type :reaching) `(:poses (,(translate-pose lifted :z 0.1d0)))
                                  '(:collision-mode :allow-all)))
                   (let ((block2 (detect)))
                     (is (< (z (origin block2)) (+ z1 0.05d0))))))
            (close-ros-robot robot)))))))

(test ros.tests-leave-no-scratch-folders
  ;; Every integration test removes its masters' ROS_HOME / log folder.
  (with-ros-world (spawn)
    (is (probe-file *ros-scratch-directory*)))
  (is (null *ros-scratch-directory*))
  (is (null (directory (format nil "~Aassembly-ros-~D-*/"
                               (or (sb-ext:posix-getenv "TMPDIR") "/tmp/")
                               (sb-posix:getpid))))))
