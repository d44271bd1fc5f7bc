;;;; RViz: the belief state as visualization_msgs/MarkerArray and goal poses
;;;; as arrow markers (the thesis watched both in RViz, section 2.6).

(in-package #:assembly.ros)

(defconstant +marker-arrow+ 0)
(defconstant +marker-cube+ 1)
(defconstant +marker-sphere+ 2)
(defconstant +marker-cylinder+ 3)
(defconstant +marker-text+ 9)
(defconstant +marker-mesh+ 10)
(defconstant +marker-delete-all+ 3)

(defun %color (rgba)
  (destructuring-bind (r g b &optional (a 1d0)) rgba
    (roslisp:make-message "std_msgs/ColorRGBA" :r (float r 1f0) :g (float g 1f0)
                                               :b (float b 1f0) :a (float a 1f0))))

(defun %marker (&key (frame "map") (ns "belief") id type pose (scale '(1 1 1))
                  (color '(0.6 0.6 0.8 0.8)) (text "") (mesh "") (stamp (ros-time-now))
                  (action 0))
  (roslisp:make-message "visualization_msgs/Marker"
                        (:frame_id :header) frame (:stamp :header) stamp
                        :ns ns :id id :type type :action action
                        :pose (pose->msg (or pose (make-identity-pose)))
                        (:x :scale) (ensure-double (first scale))
                        (:y :scale) (ensure-double (second scale))
                        (:z :scale) (ensure-double (third scale))
                        :color (%color color) :text text :mesh_resource mesh))

(defun %shape-marker (spec id frame stamp)
  "One marker for SPEC, a plist (:NAME :POSE :SHAPE :COLOR) where SHAPE is
(:BOX sx sy sz), (:SPHERE radius), (:CYLINDER radius height) or (:MESH uri
&optional scale)."
  (destructuring-bind (&key name pose shape (color '(0.6 0.6 0.8 0.8))) spec
    (declare (ignore name))
    (destructuring-bind (kind &rest args) (or shape '(:box 0.05 0.05 0.05))
      (multiple-value-bind (type scale mesh)
          (ecase kind
            (:box (values +marker-cube+ args ""))
            (:sphere (let ((d (* 2 (first args)))) (values +marker-sphere+ (list d d d) "")))
            (:cylinder (let ((d (* 2 (first args))))
                         (values +marker-cylinder+ (list d d (second args)) "")))
            (:mesh (let ((s (or (second args) 1)))
                     (values +marker-mesh+ (list s s s) (first args)))))
        (%marker :frame frame :ns "belief" :id id :type type :pose pose :scale scale
                 :color color :mesh mesh :stamp stamp)))))

(defun belief-marker-array (specs &key (frame "map") (stamp (ros-time-now)) (labels t))
  "A visualization_msgs/MarkerArray showing SPECS, a list of plists
(:NAME :POSE :SHAPE :COLOR) — see %SHAPE-MARKER for SHAPE — in FRAME.  The
array starts with a DELETEALL so objects that vanished from the belief
disappear in RViz; with LABELS each object also gets a text label."
  (let ((markers (list (%marker :frame frame :ns "belief" :id 0 :type +marker-cube+
                                :action +marker-delete-all+ :stamp stamp))))
    (loop for spec in specs for i from 1
          do (push (%shape-marker spec i frame stamp) markers)
             (when labels
               (push (%marker :frame frame :ns "belief-labels" :id i :type +marker-text+
                              :pose (translate-pose (getf spec :pose) :z 0.08d0)
                              :scale '(0.03 0.03 0.03) :color '(1 1 1 1)
                              :text (string-downcase (princ-to-string (getf spec :name)))
                              :stamp stamp)
                     markers)))
    (roslisp:make-message "visualization_msgs/MarkerArray"
                          :markers (coerce (nreverse markers) 'vector))))

(defun goal-pose-markers (poses &key (frame "map") (ns "goals") (stamp (ros-time-now))
                                  (color '(0.1 0.9 0.2 1)))
  "A MarkerArray of arrows along the z axis of each pose in POSES (the tool
frame's approach direction), numbered in order."
  (let ((down (axis-angle->quaternion (make-3d-vector 0 1 0) (/ pi -2))))
    (roslisp:make-message
     "visualization_msgs/MarkerArray"
     :markers (coerce
               (cons (%marker :frame frame :ns ns :id 0 :type +marker-arrow+
                              :action +marker-delete-all+ :stamp stamp)
                     (loop for p in poses for i from 1
                           ;; An RViz arrow points along its x axis: turn x onto z.
                           collect (%marker :frame frame :ns ns :id i :type +marker-arrow+
                                            :pose (make-pose (origin p) (q* (orientation p) down))
                                            :scale '(0.05 0.005 0.005) :color color
                                            :stamp stamp)))
               'vector))))

(defclass marker-publisher ()
  ((belief-pub :initarg :belief-pub :reader %belief-pub)
   (goal-pub :initarg :goal-pub :reader %goal-marker-pub)
   (frame :initarg :frame :reader marker-publisher-frame))
  (:documentation "Publishes belief and goal markers."))

(defun make-marker-publisher (&key (config *active-config*))
  "Advertise the belief and goal marker topics of CONFIG (latched, so RViz
started later still sees the last state).  Needs a running node."
  (make-instance 'marker-publisher
                 :belief-pub (roslisp:advertise (config-value config :belief-marker-topic)
                                                "visualization_msgs/MarkerArray" :latch t)
                 :goal-pub (roslisp:advertise (config-value config :goal-marker-topic)
                                              "visualization_msgs/MarkerArray" :latch t)
                 :frame (config-value config :map-frame)))

(defun publish-belief (publisher specs)
  "Publish SPECS (see BELIEF-MARKER-ARRAY) as the belief markers."
  (%publish (%belief-pub publisher)
                   (belief-marker-array specs :frame (marker-publisher-frame publisher))))

(defun publish-goal-poses (publisher poses)
  "Publish POSES as goal arrows."
  (%publish (%goal-marker-pub publisher)
                   (goal-pose-markers poses :frame (marker-publisher-frame publisher))))

;;; The belief state as marker specs.

(defun belief-marker-specs (&key (belief assembly.belief:*belief*))
  "Marker specs (see BELIEF-MARKER-ARRAY) for every object of BELIEF: boxes,
spheres and cylinders as themselves, other shapes (hulls, compounds,
meshes) as their world-aligned bounding box."
  (loop for name in (assembly.belief:object-names :belief belief)
        collect (let ((shape (assembly.belief:object-shape name :belief belief))
                      (pose (assembly.belief:object-pose name :belief belief)))
                  (if (and (consp shape) (member (first shape) '(:box :sphere :cylinder))
                           (every #'realp (rest shape)))
                      (list :name name :pose pose :shape shape)
                      (multiple-value-bind (lo hi) (assembly.belief:object-aabb name :belief belief)
                        (list :name name
                              :pose (make-pose (v* (v+ lo hi) 0.5d0) (make-identity-rotation))
                              :shape (list :box (- (x hi) (x lo)) (- (y hi) (y lo))
                                           (- (z hi) (z lo)))
                              :color '(0.8 0.6 0.3 0.6)))))))

(defun publish-belief-state (publisher &key (belief assembly.belief:*belief*))
  "Publish every object of BELIEF on PUBLISHER's belief marker topic."
  (publish-belief publisher (belief-marker-specs :belief belief)))
