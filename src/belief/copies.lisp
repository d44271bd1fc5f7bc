;;;; World copies and snapshots.
;;;;
;;;; COPY-WORLD builds an independent belief state: a new Bullet world whose
;;;; shapes are rebuilt from the shape descriptions, with the same objects,
;;;; poses and attachments.  Nothing is shared, so changing or destroying
;;;; either leaves the other untouched.  SAVE-WORLD-STATE takes a snapshot of
;;;; the Lisp records (objects, poses, attachments) that RESTORE-WORLD-STATE
;;;; puts back, re-creating removed objects and removing added ones.

(in-package #:assembly.belief)

(defun %clone-record (o &optional body)
  (make-belief-object :name (obj-name o) :type (obj-type o) :shape (obj-shape o)
                      :pose (obj-pose o) :body body :parent (obj-parent o)
                      :kind (obj-kind o) :relative (obj-relative o)
                      :children (copy-list (obj-children o))))

(defun copy-world (&key (belief *belief*) name)
  "An independent deep copy of BELIEF: a new BELIEF-STATE (named NAME) with
its own Bullet world and the same objects, shapes, poses, holders and
attachments.  The caller owns the copy and frees it with
DESTROY-BELIEF-STATE.  Blocks BELIEF for the duration of the copy."
  (with-belief-lock (belief)
    (let ((copy (make-belief-state :name (or name (format nil "copy of ~A"
                                                          (or (belief-state-name belief) "belief")))))
          (ok nil))
      (unwind-protect
           (progn
             (dolist (n (reverse (%belief-order belief)))
               (let* ((o (%object belief n))
                      (body (%body-create (%belief-world copy)
                                          (%world-shape copy (obj-shape o)) (obj-pose o))))
                 (setf (gethash n (%belief-objects copy)) (%clone-record o body))))
             (setf (%belief-order copy) (copy-list (%belief-order belief))
                   ok t)
             copy)
        (unless ok (destroy-belief-state copy))))))

(defstruct (world-state (:constructor %make-world-state (records order))
                        (:copier nil))
  "A snapshot of a belief state's objects, poses and attachments, made by
SAVE-WORLD-STATE.  Immutable; it holds no Bullet resources."
  (records '() :type list :read-only t)
  (order '() :type list :read-only t))

(defun save-world-state (&key (belief *belief*))
  "A WORLD-STATE snapshot of BELIEF: every object with its type, shape, pose,
holder and attachment.  Cheap (no Bullet call); restore it with
RESTORE-WORLD-STATE."
  (with-belief-lock (belief)
    (%make-world-state (mapcar (lambda (n) (%clone-record (%object belief n)))
                               (%belief-order belief))
                       (copy-list (%belief-order belief)))))

(defun restore-world-state (state &key (belief *belief*))
  "Make BELIEF match the snapshot STATE (from SAVE-WORLD-STATE of BELIEF or
of a copy of it): objects added since are removed, removed ones re-created,
every pose and attachment put back.  Returns BELIEF."
  (unless (typep state 'world-state)
    (error 'invalid-argument :name 'state :value state :expected "a world-state"))
  (with-belief-lock (belief)
    (let ((table (%belief-objects belief))
          (wanted (world-state-order state)))
      ;; drop objects the snapshot does not know
      (dolist (n (%belief-order belief))
        (unless (member n wanted)
          (%body-destroy (obj-body (gethash n table)))
          (remhash n table)))
      (dolist (r (world-state-records state))
        (let* ((old (gethash (obj-name r) table))
               (body (if (and old (equal (obj-shape old) (obj-shape r)))
                         (obj-body old)
                         (progn (when old (%body-destroy (obj-body old)))
                                (%body-create (%belief-world belief)
                                              (%world-shape belief (obj-shape r))
                                              (obj-pose r))))))
          (%body-set-pose body (obj-pose r))
          (setf (gethash (obj-name r) table) (%clone-record r body))))
      (setf (%belief-order belief) (copy-list wanted))
      belief)))
