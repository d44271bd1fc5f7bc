;;;; Attachments and attachment chains.
;;;;
;;;; Every object has at most one parent.  A child keeps its pose relative to
;;;; its parent: moving the parent (the board) moves the children (holders)
;;;; and their children (parts on the holders), transitively.  Moving a child
;;;; directly depends on the kind of its attachment:
;;;;   :rigid  the attachment stays, with the new relative pose (a holder
;;;;           screwed to the board whose believed pose a touch corrects);
;;;;   :loose  the attachment breaks (a part lifted off its holder).
;;;; An object attached to the gripper object moves with the gripper.

(in-package #:assembly.belief)

(defun %relative (parent-pose child-pose)
  (tf:transform* (tf:transform-inv parent-pose) child-pose))

(defun %attach (belief object parent kind)
  (unless (member kind '(:rigid :loose))
    (error 'invalid-argument :name 'kind :value kind :expected ":RIGID or :LOOSE"))
  ;; refuse cycles: PARENT must not be OBJECT or attached below it
  (loop for p = parent then (and (obj-parent p) (%object belief (obj-parent p)))
        while p
        when (eq p object)
          do (error 'attachment-cycle :object (obj-name object) :parent (obj-name parent)))
  (%detach belief object)
  (setf (obj-parent object) (obj-name parent)
        (obj-kind object) kind
        (obj-relative object) (%relative (obj-pose parent) (obj-pose object)))
  (push (obj-name object) (obj-children parent))
  object)

(defun %detach (belief object)
  (let ((parent (obj-parent object)))
    (when parent
      (let ((p (%object belief parent)))
        (setf (obj-children p) (remove (obj-name object) (obj-children p))))
      (setf (obj-parent object) nil (obj-kind object) nil (obj-relative object) nil)))
  object)

(defun %place (belief object pose)
  "Put OBJECT at POSE and its descendants at their relative poses."
  (%body-set-pose (obj-body object) pose)
  (setf (obj-pose object) pose)
  (dolist (child-name (obj-children object))
    (let ((child (%object belief child-name)))
      (%place belief child (tf:transform->pose
                            (tf:transform* pose (obj-relative child)))))))

(defun %move-directly (belief object pose)
  "OBJECT moved on its own (not through its parent)."
  (case (obj-kind object)
    (:loose (%detach belief object))
    (:rigid (setf (obj-relative object)
                  (%relative (obj-pose (%object belief (obj-parent object))) pose))))
  (%place belief object pose))

(defun move-object (name motion &key (belief *belief*))
  "Move the object NAME together with its attachment chain.  MOTION is a
3d-vector (a translation in :map) or a TRANSFORM applied in :map (new pose =
MOTION ∘ old pose).  Attachment rules as for (SETF OBJECT-POSE): a loose
attachment of NAME to its holder breaks, a rigid one is kept.  Returns the
new pose."
  (with-belief-lock (belief)
    (let* ((object (%object belief name))
           (old (obj-pose object))
           (new (typecase motion
                  (tf:3d-vector (tf:make-pose (tf:v+ (tf:origin old) motion)
                                              (tf:orientation old)))
                  (tf:transform (tf:transform-pose motion old))
                  (t (error 'invalid-argument :name 'motion :value motion
                                              :expected "a 3d-vector or a transform")))))
      (%move-directly belief object new)
      new)))

(defun attach-object (name parent &key (kind :rigid) (belief *belief*))
  "Attach the object NAME to the object PARENT with KIND (:RIGID, the
default, or :LOOSE): from now on NAME follows PARENT at its current relative
pose.  An object attached elsewhere is re-attached (it has one parent).
Signals ATTACHMENT-CYCLE when PARENT hangs below NAME.  Returns NAME."
  (with-belief-lock (belief)
    (%attach belief (%object belief name) (%object belief parent) kind)
    name))

(defun detach-object (name &key (belief *belief*))
  "Detach the object NAME from its holder/parent (nothing moves).  Objects
attached to NAME stay attached to it.  Returns NAME."
  (with-belief-lock (belief)
    (%detach belief (%object belief name))
    name))

(defun attached-objects (name &key (belief *belief*))
  "Every object that moves when NAME moves: NAME's descendants in the
attachment tree, depth first, NAME excluded."
  (with-belief-lock (belief)
    (labels ((walk (n)
               (loop for c in (reverse (obj-children (%object belief n)))
                     append (cons c (walk c)))))
      (walk name))))
