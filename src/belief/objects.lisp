;;;; The belief state and its named objects.
;;;;
;;;; A BELIEF-STATE owns one Bullet world.  Each object has a name (keyword),
;;;; a type (keyword), a pose (ASSEMBLY.TRANSFORMS:POSE in :map), a shape
;;;; description (data, see shapes.lisp) and at most one parent it is attached
;;;; to (its holder).  The Lisp records are the truth; the Bullet bodies follow
;;;; them.  Every operation takes the state's lock, so tasks of one plan may
;;;; share a belief state; Bullet is only ever called under that lock.

(in-package #:assembly.belief)

(defstruct (belief-object (:conc-name obj-) (:copier nil) (:predicate nil))
  (name nil :type keyword)
  (type nil :type symbol)
  (shape nil :type list)            ; normalised shape description
  (pose nil :type tf:pose)
  (body nil)                        ; Bullet body (glue layer's handle)
  (parent nil :type symbol)         ; name of the object it is attached to
  (kind nil :type (member nil :rigid :loose))
  (relative nil)                    ; TRANSFORM parent frame -> this object
  (children '() :type list))        ; names of objects attached to this one

(defclass belief-state ()
  ((name :initarg :name :initform nil :reader belief-state-name)
   (world :initarg :world :initform nil :accessor %belief-world)
   (objects :initform (make-hash-table :test 'eq) :reader %belief-objects)
   (order :initform '() :accessor %belief-order)     ; names, newest first
   (shapes :initform (make-hash-table :test 'equal) :reader %belief-shapes)
   (pieces :initform (make-hash-table :test 'equal) :reader %belief-pieces)
   (lock :initform (bt:make-recursive-lock "belief state") :reader %belief-lock))
  (:documentation "The robot's belief about the world: one Bullet world with
named objects, their holders and attachments.  Make one with
MAKE-BELIEF-STATE, free it with DESTROY-BELIEF-STATE (or WITH-BELIEF-STATE).
Operations lock the state, so several threads may use it; a destroyed state
signals BELIEF-STATE-DESTROYED."))

(defmethod print-object ((b belief-state) stream)
  (print-unreadable-object (b stream :type t :identity t)
    (format stream "~@[~A ~]~:[destroyed~;~D object~:P~]" (belief-state-name b)
            (%belief-world b) (hash-table-count (%belief-objects b)))))

(assembly.language:define-task-variable *belief* nil
  "The current belief state (a BELIEF-STATE) that the functions of this layer
use when no :BELIEF is given.  Bind it around a plan; child tasks of the plan
language inherit the binding (a task variable).")

(defun belief-state-p (x)
  "True when X is a BELIEF-STATE (alive or destroyed)."
  (typep x 'belief-state))

(defun belief-state-alive-p (belief)
  "True when BELIEF is a BELIEF-STATE that has not been destroyed."
  (and (belief-state-p belief) (%belief-world belief) t))

(defun %check-belief (belief)
  (unless (belief-state-p belief)
    (error 'invalid-argument :name 'belief :value belief :expected "a belief-state"))
  (unless (%belief-world belief)
    (error 'belief-state-destroyed :belief belief))
  belief)

(defmacro with-belief-lock ((belief) &body body)
  "Run BODY holding BELIEF's lock after checking it is alive."
  (let ((b (gensym "BELIEF")))
    `(let ((,b (%check-belief ,belief)))
       (bt:with-recursive-lock-held ((%belief-lock ,b))
         (%check-belief ,b)
         ,@body))))

(defun make-belief-state (&key name)
  "A new, empty BELIEF-STATE with its own Bullet world.  NAME is only for
printing.  The caller owns it and frees it with DESTROY-BELIEF-STATE."
  (make-instance 'belief-state :name name :world (%world-create)))

(defun destroy-belief-state (belief)
  "Free BELIEF's Bullet world with every body and shape in it.  Afterwards
every operation on BELIEF signals BELIEF-STATE-DESTROYED; destroying twice is
harmless.  Returns NIL."
  (unless (belief-state-p belief)
    (error 'invalid-argument :name 'belief :value belief :expected "a belief-state"))
  (bt:with-recursive-lock-held ((%belief-lock belief))
    (let ((world (%belief-world belief)))
      (when world
        (setf (%belief-world belief) nil)
        (clrhash (%belief-shapes belief))
        (clrhash (%belief-pieces belief))
        (maphash (lambda (k o) (declare (ignore k)) (setf (obj-body o) nil))
                 (%belief-objects belief))
        (%world-destroy world))))
  nil)

(defun call-with-belief-state (thunk &rest args)
  (let ((belief (apply #'make-belief-state args)))
    (unwind-protect (let ((*belief* belief)) (funcall thunk belief))
      (destroy-belief-state belief))))

(defmacro with-belief-state ((var &rest args &key name) &body body)
  "Run BODY with VAR and *BELIEF* bound to a fresh belief state (ARGS as for
MAKE-BELIEF-STATE); destroy it when BODY exits, normally or not."
  (declare (ignore name))
  `(call-with-belief-state (lambda (,var) (declare (ignorable ,var)) ,@body) ,@args))

;;; Lookup.

(defun %object (belief name)
  (or (gethash name (%belief-objects belief))
      (error 'unknown-object :name name :belief belief)))

(defun %check-name (name)
  (unless (keywordp name)
    (error 'invalid-argument :name 'name :value name :expected "a keyword"))
  name)

(defun %check-pose (pose)
  (unless (typep pose 'tf:pose)
    (error 'invalid-argument :name 'pose :value pose :expected "an assembly.transforms pose"))
  pose)

(defun object-exists-p (name &key (belief *belief*))
  "True when BELIEF holds an object named NAME."
  (with-belief-lock (belief)
    (and (gethash name (%belief-objects belief)) t)))

;;; Shapes per world: built once per distinct description, owned by the world.

(defun %world-shape (belief shape)
  (let ((table (%belief-shapes belief)))
    (or (gethash shape table)
        (setf (gethash shape table) (%shape-build (%belief-world belief) shape)))))

;;; Adding and removing.

(defun add-object (name type shape pose &key holder (attachment :loose) (belief *belief*))
  "Add an object NAME (a keyword) of TYPE (a keyword) with the shape
description SHAPE (see CHECK-SHAPE-SPEC) at POSE (in :map) to BELIEF, and
return NAME.  When HOLDER names an object, the new object sits on it:
it is attached to HOLDER with ATTACHMENT (:LOOSE, the default, or :RIGID),
see ATTACH-OBJECT.  Signals DUPLICATE-OBJECT, INVALID-SHAPE, UNKNOWN-OBJECT
(holder), or the mesh loader's errors; on error BELIEF is unchanged."
  (%check-name name)
  (unless (and type (symbolp type))
    (error 'invalid-argument :name 'type :value type :expected "a keyword"))
  (%check-pose pose)
  (let ((shape (check-shape-spec shape)))
    (with-belief-lock (belief)
      (when (gethash name (%belief-objects belief))
        (error 'duplicate-object :name name))
      (when holder (%object belief holder))
      (let* ((bshape (%world-shape belief shape))
             (body (%body-create (%belief-world belief) bshape pose))
             (object (make-belief-object :name name :type type :shape shape
                                         :pose pose :body body)))
        (setf (gethash name (%belief-objects belief)) object)
        (push name (%belief-order belief))
        (when holder
          (%attach belief object (%object belief holder) attachment))
        name))))

(defun remove-object (name &key (belief *belief*))
  "Remove the object NAME from BELIEF.  Objects attached to it stay where they
are, detached.  Returns NAME; signals UNKNOWN-OBJECT when there is none."
  (with-belief-lock (belief)
    (let ((object (%object belief name)))
      (dolist (child (obj-children object))
        (%detach belief (%object belief child)))
      (%detach belief object)
      (%body-destroy (obj-body object))
      (remhash name (%belief-objects belief))
      (setf (%belief-order belief) (remove name (%belief-order belief)))
      name)))

;;; Readers.

(defun object-pose (name &key (belief *belief*))
  "The believed POSE (in :map) of the object NAME in BELIEF."
  (with-belief-lock (belief) (obj-pose (%object belief name))))

(defun (setf object-pose) (pose name &key (belief *belief*))
  "Put the object NAME at POSE and carry everything attached to it (its
attachment chain) along.  When NAME is loosely attached to a holder, moving it
detaches it (a part picked from its holder); a rigid attachment is kept with
the new relative pose.  Returns POSE."
  (%check-pose pose)
  (with-belief-lock (belief)
    (%move-directly belief (%object belief name) pose))
  pose)

(defun object-type (name &key (belief *belief*))
  "The type keyword of the object NAME."
  (with-belief-lock (belief) (obj-type (%object belief name))))

(defun object-shape (name &key (belief *belief*))
  "The normalised shape description of the object NAME."
  (with-belief-lock (belief) (obj-shape (%object belief name))))

(defun object-holder (name &key (belief *belief*))
  "The name of the object NAME is attached to (its holder), or NIL."
  (with-belief-lock (belief) (obj-parent (%object belief name))))

(defun object-attachment-kind (name &key (belief *belief*))
  "How NAME is attached to its holder: :RIGID, :LOOSE, or NIL when free."
  (with-belief-lock (belief) (obj-kind (%object belief name))))

(defun object-children (name &key (belief *belief*))
  "Names of the objects directly attached to NAME."
  (with-belief-lock (belief) (copy-list (obj-children (%object belief name)))))

(defun object-aabb (name &key (belief *belief*))
  "The axis-aligned bounding box of NAME in :map as (values MIN MAX), two
3d-vectors, as Bullet computes it (collision margins included)."
  (with-belief-lock (belief) (%body-aabb (obj-body (%object belief name)))))

(defun object-names (&key (belief *belief*))
  "Names of all objects of BELIEF, in the order they were added."
  (with-belief-lock (belief) (reverse (%belief-order belief))))

(defun objects-of-type (type &key (belief *belief*))
  "Names of the objects of BELIEF whose type is TYPE, in the order added."
  (with-belief-lock (belief)
    (remove-if-not (lambda (n) (eq (obj-type (%object belief n)) type))
                   (reverse (%belief-order belief)))))
