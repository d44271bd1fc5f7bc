;;;; Resolution through rules (thesis 2.8.2): action designators are grounded
;;;; into (FUNCTION ARG…), motion designators completed with the defaults of
;;;; their type, object designators answered from the belief-state predicate
;;;; interface, location designators turned into poses (lazily, possibly
;;;; many).  Every rule predicate here is declared, so other layers extend it
;;;; with fact groups of their own.
;;;;
;;;; The belief-state interface (implemented by src/belief with clauses):
;;;;   (object-type ?name ?type)        every known object, with its type
;;;;   (object-name-pose ?name ?pose)   its believed pose (a pose in :map)
;;;;   (object-approach-distance ?type ?metres)  optional touch stand-off

(in-package #:assembly.designators)

;;; Lisp-computed predicates.

(def-prolog-handler desig-prop (?desig ?property)
  ;; (desig-prop D (KEY VALUE)): each property of the designator D.
  (when (designator-p ?desig)
    (mapcar (lambda (p) (list ?desig p)) (desig-properties ?desig))))

(def-prolog-handler desig-kind-is (?desig ?kind)
  (when (designator-p ?desig)
    (list (list ?desig (desig-kind ?desig)))))

;;; The in-memory world: a belief-state stand-in for tests and examples.

(define-task-variable *memory-world* nil
  "NIL or a hash table name → (TYPE POSE) that the OBJECT-TYPE and
OBJECT-NAME-POSE predicates answer from (see MAKE-MEMORY-WORLD).  Inherited
by child tasks.")

(defun make-memory-world (objects)
  "A memory world from OBJECTS, a list of (NAME TYPE POSE) (NAME and TYPE
keywords, POSE a pose or NIL).  Order is kept for enumeration."
  (let ((table (make-hash-table :test 'eq)))
    (setf (gethash '%order table) (mapcar #'first objects))
    (dolist (o objects table)
      (destructuring-bind (name type pose) o
        (setf (gethash name table) (list type pose))))))

(defmacro with-memory-world ((objects) &body body)
  "Run BODY with *MEMORY-WORLD* bound to (MAKE-MEMORY-WORLD OBJECTS)."
  `(let ((*memory-world* (make-memory-world ,objects))) ,@body))

(def-prolog-handler memory-object (?name ?type ?pose)
  ;; (memory-object NAME TYPE POSE): the objects of *MEMORY-WORLD*.
  (let ((world *memory-world*))
    (when world
      (if (unbound-var-p ?name)
          (loop for n in (gethash '%order world)
                for (type pose) = (gethash n world)
                collect (list n type pose))
          (let ((entry (gethash ?name world)))
            (when entry (list (list ?name (first entry) (second entry)))))))))

(def-fact-group belief-interface (object-type object-name-pose object-approach-distance)
  (<- (object-type ?name ?type) (memory-object ?name ?type ?_))
  (<- (object-name-pose ?name ?pose) (memory-object ?name ?_ ?pose) (lisp-pred identity ?pose)))

(def-fact-group designator-helpers (prop-or-default)
  ;; (prop-or-default D KEY DEFAULT VALUE): D's KEY property, else DEFAULT.
  (<- (prop-or-default ?d ?key ?_ ?value) (desig-prop ?d (?key ?value)) !)
  (<- (prop-or-default ?_ ?_ ?value ?value)))

;;; Objects.

(def-fact-group object-designators (object-grounding)
  (<- (name-matches ?d ?name) (desig-prop ?d (:name ?name)) !)
  (<- (name-matches ?_ ?_))
  (<- (type-matches ?d ?type) (desig-prop ?d (:type ?type)) !)
  (<- (type-matches ?_ ?_))
  (<- (pose-or-nil ?name ?pose) (object-name-pose ?name ?pose) !)
  (<- (pose-or-nil ?_ nil))
  (<- (object-grounding ?d ?name ?type ?pose)
      (name-matches ?d ?name) (type-matches ?d ?type)
      (object-type ?name ?type) (pose-or-nil ?name ?pose)))

(defmethod resolve-designator ((d object-designator))
  (lazy-mapcar (lambda (b) (list :name (var-value '?name b) :type (var-value '?type b)
                                 :pose (var-value '?pose b)))
               (prolog '(object-grounding ?d ?name ?type ?pose) `((?d . ,d)))))

(defun object-name (thing)
  "The name of THING: an object designator (its REFERENCE's :NAME) or a name."
  (if (typep thing 'object-designator) (getf (reference thing) :name) thing))

;;; Locations.

(defun direction-vector (direction)
  "The unit 3d-vector of DIRECTION: one of :+X :-X :+Y :-Y :+Z :-Z, or a
3d-vector (normalised).  Signals INVALID-ARGUMENT otherwise."
  (if (typep direction 'assembly.transforms:3d-vector)
      (v-normalize direction)
      (case direction
        (:+x (make-3d-vector 1 0 0)) (:-x (make-3d-vector -1 0 0))
        (:+y (make-3d-vector 0 1 0)) (:-y (make-3d-vector 0 -1 0))
        (:+z (make-3d-vector 0 0 1)) (:-z (make-3d-vector 0 0 -1))
        (t (error 'invalid-argument :name 'direction :value direction
                                    :expected "one of :+x :-x :+y :-y :+z :-z or a 3d-vector")))))

(defun tool-orientation-towards (v)
  "The orientation whose z axis (the tool's approach axis) points along the
non-zero 3d-vector V."
  (let* ((d (v-normalize v))
         (zz (make-3d-vector 0 0 1))
         (c (v-dot zz d)))
    (cond ((> c (- 1 1d-12)) (make-identity-rotation))
          ((< c (- 1d-12 1)) (axis-angle->quaternion (make-3d-vector 1 0 0) pi))
          (t (axis-angle->quaternion (v-cross zz d) (acos (max -1d0 (min 1d0 c))))))))

(defun ring-pose (center radius degrees)
  "The pose RADIUS metres from CENTER's origin at DEGREES about the z axis,
facing CENTER (tool z pointing at it)."
  (let* ((a (* degrees (/ pi 180)))
         (offset (make-3d-vector (* radius (cos a)) (* radius (sin a)) 0)))
    (make-pose (v+ (origin center) offset)
               (tool-orientation-towards (v* offset -1)))))

(def-fact-group location-designators (location-pose)
  (<- (location-pose ?d ?pose) (desig-prop ?d (:pose ?pose)))
  (<- (location-pose ?d ?pose) (desig-prop ?d (:poses ?poses)) (member ?pose ?poses))
  (<- (location-pose ?d ?pose)
      (desig-prop ?d (:near ?object)) (lisp-fun object-name ?object ?name)
      (object-name-pose ?name ?center)
      (prop-or-default ?d :distance 0.1d0 ?r)
      (member ?angle (0 45 90 135 180 225 270 315))
      (lisp-fun ring-pose ?center ?r ?angle ?pose))
  (<- (location-pose ?d ?pose)
      (desig-prop ?d (:on ?object)) (lisp-fun object-name ?object ?name)
      (object-name-pose ?name ?pose)))

(defmethod resolve-designator ((d location-designator))
  (lazy-mapcar (lambda (b) (var-value '?pose b))
               (prolog '(location-pose ?d ?pose) `((?d . ,d)))))

;;; Motions.

(defun ground-value (value)
  "A property value as a process module wants it: object designators become
object names, location designators poses."
  (typecase value
    (object-designator (object-name value))
    (location-designator (reference value))
    (t value)))

(def-fact-group motion-designators (motion-grounding motion-default motion-requires)
  (<- (motion-grounding ?d ?key ?value)
      (desig-prop ?d (?key ?given)) (lisp-fun ground-value ?given ?value))
  (<- (motion-grounding ?d ?key ?value)
      (desig-prop ?d (:type ?type)) (motion-default ?type ?key ?value)
      (not (desig-prop ?d (?key ?_))))
  (<- (motion-grounding ?d :poses (?pose))
      (desig-prop ?d (:type ?type)) (motion-requires ?type :poses)
      (not (desig-prop ?d (:poses ?_))) (desig-prop ?d (:pose ?given))
      (lisp-fun ground-value ?given ?pose))
  ;; The motion vocabulary of docs/interfaces.md and its defaults.
  (<- (motion-default :reaching :collision-mode :avoid-all))
  (<- (motion-default :reaching :constraints (:base :torso)))
  (<- (motion-default :pushing :collision-mode :allow-all))
  (<- (motion-default :pushing :constraints (:base)))
  (<- (motion-default :retracting :collision-mode :avoid-all))
  (<- (motion-default :retracting :constraints ()))
  (<- (motion-requires :reaching :poses))
  (<- (motion-requires :pushing :poses))
  (<- (motion-requires :retracting :poses))
  (<- (motion-requires :going :pose))
  (<- (motion-requires :grasping :object))
  (<- (motion-requires :releasing :object))
  (<- (motion-requires :detecting :object)))

(defun complete-motion (d)
  "The complete motion designator for D (defaults filled in, object and
location designators grounded), or NIL when a required property is missing."
  (let* ((props '())
         (type (desig-prop-value d :type)))
    (dolist (b (force-ll (prolog '(motion-grounding ?d ?key ?value) `((?d . ,d)))))
      (let ((key (var-value '?key b)))
        (unless (assoc key props)
          (push (list key (var-value '?value b)) props))))
    (setf props (nreverse props))
    (when (and type
               (every (lambda (b) (assoc (var-value '?key b) props))
                      (force-ll (prolog `(motion-requires ,type ?key)))))
      (let ((m (make-instance 'motion-designator :properties props)))
        (setf (slot-value m 'solutions) (list m) (slot-value m 'resolved) t)
        m))))

(defmethod resolve-designator ((d motion-designator))
  (let ((m (complete-motion d)))
    (and m (list m))))
