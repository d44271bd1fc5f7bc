;;;; The Cartesian motion-goal protocol (docs/interfaces.md, "assembly.ros"):
;;;; JSON documents in std_msgs/String on three topics under a namespace,
;;;; so any driver (a Giskard adapter in Python, the sim node here) can
;;;; implement it with standard messages only.
;;;;
;;;;   <ns>/goal    client → driver   {"protocol":1,"client":…,"id":…,"motion":…,…}
;;;;   <ns>/cancel  client → driver   {"protocol":1,"client":…,"id":…}
;;;;   <ns>/result  driver → clients  {"protocol":1,"client":…,"id":…,"status":…,…}  (latched)

(in-package #:assembly.ros)

(defconstant +motion-protocol-version+ 1)

(defparameter +motion-types+
  '(:reaching :pushing :retracting :opening-gripper :closing-gripper
    :grasping :releasing :going :detecting)
  "The motion vocabulary of docs/interfaces.md.")

(defparameter +result-statuses+ '(:succeeded :preempted :aborted :rejected))

(defstruct (motion-goal (:constructor make-motion-goal
                            (&key client id motion (frame "map") poses constraints
                               (collision-mode :avoid-all) object target pose
                               max-velocity)))
  "One motion request.  CLIENT (string) and ID (integer) identify it; MOTION
is a keyword of +MOTION-TYPES+; POSES a list of tool-frame POSEs in FRAME;
CONSTRAINTS the joint groups that must not move (keywords like :BASE
:TORSO); COLLISION-MODE :AVOID-ALL or :ALLOW-ALL; OBJECT and TARGET object
names (keywords) for grasping/releasing/detecting; POSE the base goal for
:GOING; MAX-VELOCITY m/s or NIL for the driver's default."
  client id motion frame poses constraints collision-mode object target pose max-velocity)

(defstruct (motion-result (:constructor make-motion-result
                              (&key client id status (reason "") pose detected-pose held)))
  "A driver's answer to the goal CLIENT/ID: STATUS one of :SUCCEEDED
:PREEMPTED (cancelled or replaced) :ABORTED (failed while moving) :REJECTED
(never started: bad or unreachable goal); REASON a string; POSE the measured
tool pose when the motion ended; DETECTED-POSE for :DETECTING; HELD the
object in the gripper afterwards (a keyword or NIL)."
  client id status reason pose detected-pose held)

;;; JSON helpers.

(defun %obj (&rest kv)
  (let ((h (make-hash-table :test #'equal)))
    (loop for (k v) on kv by #'cddr unless (null v) do (setf (gethash k h) v))
    h))

(defun %kw->json (k) (and k (substitute #\_ #\- (string-downcase (symbol-name k)))))

(defun %json->kw (s)
  (and s (intern (substitute #\- #\_ (string-upcase s)) :keyword)))

(defun %pose->json (pose)
  (and pose
       (let ((o (origin pose)) (q (orientation pose)))
         (%obj "position" (list (x o) (y o) (z o))
               "orientation" (list (x q) (y q) (z q) (w q))))))

(defun %bad (text reason) (error 'bad-motion-message :text text :reason reason))

(defun %json->pose (h text)
  (and h
       (let ((p (and (hash-table-p h) (gethash "position" h)))
             (q (and (hash-table-p h) (gethash "orientation" h))))
         (unless (and (= 3 (length p)) (= 4 (length q)) (every #'realp p) (every #'realp q))
           (%bad text "a pose needs position [x,y,z] and orientation [x,y,z,w]"))
         (handler-case (make-pose (apply #'make-3d-vector (mapcar #'ensure-double p))
                                  (apply #'make-quaternion (mapcar #'ensure-double q)))
           (assembly-error (e) (%bad text (princ-to-string e)))))))

(defun %encode (h)
  (with-output-to-string (s) (yason:encode h s)))

(defun %parse (text)
  (let ((*read-default-float-format* 'double-float) (*read-eval* nil))
    (let ((h (handler-case (yason:parse text)
               (error (e) (%bad text (format nil "not JSON: ~A" e))))))
      (unless (hash-table-p h) (%bad text "not a JSON object"))
      (unless (eql (gethash "protocol" h) +motion-protocol-version+)
        (%bad text (format nil "protocol must be ~D" +motion-protocol-version+)))
      h)))

(defun %name->json (n) (and n (if (symbolp n) (%kw->json n) (princ-to-string n))))

;;; Goals.

(defun encode-motion-goal (goal)
  "The JSON text of the MOTION-GOAL GOAL."
  (%encode (%obj "protocol" +motion-protocol-version+
                 "client" (motion-goal-client goal) "id" (motion-goal-id goal)
                 "motion" (%kw->json (motion-goal-motion goal))
                 "frame" (motion-goal-frame goal)
                 "poses" (mapcar #'%pose->json (motion-goal-poses goal))
                 "constraints" (mapcar #'%kw->json (motion-goal-constraints goal))
                 "collision_mode" (%kw->json (motion-goal-collision-mode goal))
                 "object" (%name->json (motion-goal-object goal))
                 "target" (%name->json (motion-goal-target goal))
                 "pose" (%pose->json (motion-goal-pose goal))
                 "max_velocity" (motion-goal-max-velocity goal))))

(defun decode-motion-goal (text)
  "The MOTION-GOAL in the JSON TEXT.  Signals BAD-MOTION-MESSAGE."
  (let* ((h (%parse text))
         (motion (%json->kw (gethash "motion" h)))
         (id (gethash "id" h)))
    (unless (member motion +motion-types+)
      (%bad text (format nil "motion must be one of ~{~A~^, ~}" (mapcar #'%kw->json +motion-types+))))
    (unless (integerp id) (%bad text "id must be an integer"))
    (let ((mode (%json->kw (or (gethash "collision_mode" h) "avoid_all"))))
      (unless (member mode '(:avoid-all :allow-all))
        (%bad text "collision_mode must be avoid_all or allow_all"))
      (make-motion-goal :client (gethash "client" h) :id id :motion motion
                        :frame (or (gethash "frame" h) "map")
                        :poses (mapcar (lambda (p) (%json->pose p text)) (gethash "poses" h))
                        :constraints (mapcar #'%json->kw (gethash "constraints" h))
                        :collision-mode mode
                        :object (%json->kw (gethash "object" h))
                        :target (%json->kw (gethash "target" h))
                        :pose (%json->pose (gethash "pose" h) text)
                        :max-velocity (let ((v (gethash "max_velocity" h)))
                                        (and v (check-finite v 'max_velocity 'motion-goal)))))))

;;; Results.

(defun encode-motion-result (result)
  "The JSON text of the MOTION-RESULT RESULT."
  (%encode (%obj "protocol" +motion-protocol-version+
                 "client" (motion-result-client result) "id" (motion-result-id result)
                 "status" (%kw->json (motion-result-status result))
                 "reason" (motion-result-reason result)
                 "pose" (%pose->json (motion-result-pose result))
                 "detected_pose" (%pose->json (motion-result-detected-pose result))
                 "held" (%name->json (motion-result-held result)))))

(defun decode-motion-result (text)
  "The MOTION-RESULT in the JSON TEXT.  Signals BAD-MOTION-MESSAGE."
  (let* ((h (%parse text))
         (status (%json->kw (gethash "status" h))))
    (unless (member status +result-statuses+)
      (%bad text "status must be succeeded, preempted, aborted or rejected"))
    (make-motion-result :client (gethash "client" h) :id (gethash "id" h) :status status
                        :reason (or (gethash "reason" h) "")
                        :pose (%json->pose (gethash "pose" h) text)
                        :detected-pose (%json->pose (gethash "detected_pose" h) text)
                        :held (%json->kw (gethash "held" h)))))

(defun encode-motion-cancel (client id)
  (%encode (%obj "protocol" +motion-protocol-version+ "client" client "id" id)))

(defun decode-motion-cancel (text)
  (let ((h (%parse text))) (values (gethash "client" h) (gethash "id" h))))
