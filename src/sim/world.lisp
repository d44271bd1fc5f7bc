;;;; The true world: its own Bullet world holding the true poses of the
;;;; scene, built from the same list of object specs as the robot's belief.
;;;; The belief differs from it only by the seeded errors of SCENE-ERRORS.
;;;;
;;;; An object spec is a plist
;;;;   (:name KEYWORD :type KEYWORD :shape SHAPE-DESCRIPTION :pose POSE
;;;;    [:holder NAME] [:mass KG] [:friction MU])
;;;; with shapes as the belief's descriptions ((:box sx sy sz) …).  Objects
;;;; are static unless given a :MASS.

(in-package #:assembly.sim)

(defstruct (truth-object (:constructor %make-truth-object))
  name type shape spec body pose (mass 0d0) (friction 0.5d0))

(defun %check-object-spec (spec)
  (unless (and (listp spec) (evenp (length spec)) (keywordp (getf spec :name)))
    (error 'invalid-argument :name 'object-spec :value spec
                             :expected "a plist with :name :type :shape :pose"))
  (unless (typep (getf spec :pose) 'tf:pose)
    (error 'invalid-argument :name 'object-pose :value (getf spec :pose) :expected "a pose"))
  (unless (and (consp (getf spec :shape)) (keywordp (first (getf spec :shape))))
    (error 'invalid-argument :name 'object-shape :value (getf spec :shape)
                             :expected "a shape description such as (:box 0.1 0.1 0.1)"))
  spec)

(defun %normal-shape (shape)
  "SHAPE with every number a double (the physics door expects doubles)."
  (labels ((walk (x) (cond ((realp x) (coerce x 'double-float))
                           ((consp x) (mapcar #'walk x))
                           (t x))))
    (walk shape)))

(defun truth-add-object (sim spec)
  "Add the object SPEC to SIM's true world (at the spec's true pose)."
  (%check-object-spec spec)
  (let* ((world (sim-physics-world sim))
         (shape (phys-shape world (%normal-shape (getf spec :shape))))
         (mass (coerce (or (getf spec :mass) 0) 'double-float))
         (friction (coerce (or (getf spec :friction) (sim-friction sim)) 'double-float))
         (body (phys-body world shape (if (plusp mass) :dynamic :static) (getf spec :pose)
                          :mass mass :friction friction))
         (object (%make-truth-object :name (getf spec :name) :type (getf spec :type)
                                     :shape (getf spec :shape) :spec spec :body body
                                     :pose (getf spec :pose) :mass mass :friction friction)))
    (when (plusp mass)
      (phys-set-contact-stiffness body (sim-contact-stiffness sim) (sim-contact-damping sim)))
    (setf (gethash (getf spec :name) (sim-objects sim)) object)
    object))

(defun %truth-object (sim name)
  (or (gethash name (sim-objects sim))
      (error 'unknown-sim-object :name name)))

(defun true-object-pose (sim name)
  "The true pose of the object NAME in SIM (what the world really is; for
the held object, where it sits in the hand).  Signals UNKNOWN-SIM-OBJECT."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (let ((o (%truth-object sim name)))
      (cond ((eq o (sim-held sim)) (held-true-pose sim))
            ((truth-object-body o) (phys-pose (truth-object-body o)))
            (t (truth-object-pose o))))))

(defun true-object-names (sim)
  "The names of the objects of SIM's true world."
  (bt:with-recursive-lock-held ((sim-lock sim))
    (loop for k being the hash-keys of (sim-objects sim) collect k)))

;;; Errors between truth and belief

(defstruct (scene-errors (:constructor %make-scene-errors))
  "The seeded differences between the true world and the belief: a
localisation error LOCALISATION (x y yaw) applied to every object, per-object
offsets OBJECT-OFFSETS (an alist name → (dx dy dyaw)), and GRASP-OFFSET (dx dy
dz in the tool frame) by which a grasped object sits differently in the
hand than believed."
  (localisation '(0d0 0d0 0d0))
  (object-offsets '())
  (grasp-offset '(0d0 0d0 0d0)))

(defun %error-triple (value rng sd-xy sd-angle name)
  "VALUE: NIL (no error), a list of 3 reals, or :RANDOM (drawn from RNG)."
  (cond ((null value) (list 0d0 0d0 0d0))
        ((eq value :random) (list (rng-gaussian rng 0d0 sd-xy) (rng-gaussian rng 0d0 sd-xy)
                                  (rng-gaussian rng 0d0 sd-angle)))
        ((and (listp value) (= 3 (length value)) (every #'realp value))
         (mapcar (lambda (v) (check-finite v name 'make-sim-robot)) value))
        (t (error 'invalid-argument :name name :value value
                                    :expected "NIL, :RANDOM or a list of three reals"))))

(defun make-scene-errors (specs &key (seed 0) localisation-error object-offsets grasp-offset
                                  (random-sd 0.005d0) (random-yaw-sd 0.01d0))
  "Draw the errors for the object SPECS.  LOCALISATION-ERROR and GRASP-OFFSET
are NIL, :RANDOM or (a b c) (metres, radians; the grasp offset is x y z in
the tool frame); OBJECT-OFFSETS is NIL, :RANDOM (every object) or an alist
name → (dx dy dyaw).  Random draws use RANDOM-SD metres and RANDOM-YAW-SD
radians and come from SEED (a stream of their own), so the same seed gives
the same errors."
  (let ((rng (make-rng seed 2)))
    (%make-scene-errors
     :localisation (%error-triple localisation-error rng random-sd random-yaw-sd
                                  'localisation-error)
     :object-offsets (cond ((null object-offsets) '())
                           ((eq object-offsets :random)
                            (loop for s in specs
                                  collect (cons (getf s :name)
                                                (%error-triple :random rng random-sd
                                                               random-yaw-sd 'object-offsets))))
                           ((listp object-offsets)
                            (loop for (name . triple) in object-offsets
                                  collect (cons name (%error-triple triple rng 0 0
                                                                    'object-offsets))))
                           (t (error 'invalid-argument :name 'object-offsets
                                                       :value object-offsets
                                                       :expected "NIL, :RANDOM or an alist")))
     :grasp-offset (%error-triple grasp-offset rng random-sd random-sd 'grasp-offset))))

(defun %planar-transform (triple)
  (destructuring-bind (dx dy dyaw) triple
    (tf:make-transform (tf:make-3d-vector dx dy 0)
                       (tf:axis-angle->quaternion (tf:make-3d-vector 0 0 1) dyaw))))

(defun believed-pose (errors name true-pose)
  "The pose the belief holds for the object NAME whose true pose is
TRUE-POSE: the localisation error applied in :map about the origin, then the
object's own offset (about the object's origin, in :map axes)."
  (let* ((local (tf:transform-pose (%planar-transform (scene-errors-localisation errors))
                                   true-pose))
         (offset (cdr (assoc name (scene-errors-object-offsets errors)))))
    (if offset
        (destructuring-bind (dx dy dyaw) offset
          (let ((o (tf:origin local)))
            (tf:make-pose (tf:v+ o (tf:make-3d-vector dx dy 0))
                          (tf:q* (tf:axis-angle->quaternion (tf:make-3d-vector 0 0 1) dyaw)
                                 (tf:orientation local)))))
        local)))
