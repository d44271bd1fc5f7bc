;;;; Worlds: lifecycle, gravity, stepping, and the finalizer safety net.
;;;;
;;;; A world owns its shapes, bodies and constraints (C side and Lisp side).
;;;; DESTROY-WORLD frees them all and invalidates their handles.  A world that
;;;; becomes garbage without DESTROY-WORLD is not freed by the finalizer
;;;; thread (which must never call Bullet): its finalizer only queues the C
;;;; pointer, and FREE-ORPHANED-WORLDS (called by MAKE-WORLD and
;;;; DESTROY-WORLD, or by hand) frees the queue from a Lisp thread.

(in-package #:assembly.bullet)

(defclass world (handle)
  ((bodies :initform (make-hash-table) :reader %world-bodies
           :documentation "Body id → BODY.")
   (shapes :initform (make-hash-table :test 'eq) :reader %world-shapes)
   (constraints :initform (make-hash-table :test 'eq) :reader %world-constraints))
  (:documentation "A Bullet dynamics world (btDiscreteDynamicsWorld).  Create
with MAKE-WORLD, free with DESTROY-WORLD.  Use from one thread at a time."))

(defmethod print-object ((w world) stream)
  (print-unreadable-object (w stream :type t :identity t)
    (if (alive-p w)
        (format stream "~D bodies" (hash-table-count (%world-bodies w)))
        (write-string "destroyed" stream))))

(defvar *orphans* '() "C world pointers whose Lisp world was collected.")
(defvar *orphans-lock* (bt:make-lock "bullet orphans"))

(defun %enqueue-orphan (pointer)
  ;; Runs in the finalizer thread: no Bullet call here.
  (bt:with-lock-held (*orphans-lock*) (push pointer *orphans*)))

(defun free-orphaned-worlds ()
  "Free the C worlds whose Lisp WORLD objects were garbage-collected without
DESTROY-WORLD (queued by their finalizers).  Call from any Lisp thread but
not from a finalizer.  Returns the number freed."
  (let ((pointers (bt:with-lock-held (*orphans-lock*)
                    (shiftf *orphans* '()))))
    (dolist (p pointers)
      (%masked (assembly.%bullet:world-destroy p)))
    (length pointers)))

(defun make-world (&key (gravity '(0d0 0d0 -9.81d0)))
  "A new empty world with GRAVITY (a 3D-VECTOR or a sequence of three reals,
m/s²; default 9.81 down the z axis).  The caller frees it with DESTROY-WORLD
(a finalizer frees a forgotten world later, see FREE-ORPHANED-WORLDS).  Any
thread may create worlds."
  (free-orphaned-worlds)
  (multiple-value-bind (gx gy gz) (%vector3 gravity 'gravity 'make-world)
    (let ((world (make-instance 'world)))
      (%with-out ((out :pointer))
        (%call 'make-world (assembly.%bullet:world-create out))
        (let ((ptr (cffi:mem-ref out :pointer)))
          (setf (slot-value world 'pointer) ptr)
          (tg:finalize world (lambda () (%enqueue-orphan ptr)))))
      (%call 'make-world (assembly.%bullet:world-set-gravity (%ptr world 'make-world) gx gy gz))
      world)))

(defun destroy-world (world)
  "Free WORLD and everything it owns; every shape, body and constraint of it
becomes invalid (operations on them signal DESTROYED-HANDLE).  Destroying a
destroyed world does nothing.  Returns NIL."
  (let ((ptr (slot-value world 'pointer)))
    (when ptr
      (tg:cancel-finalization world)
      (%call 'destroy-world (assembly.%bullet:world-destroy ptr))
      (%invalidate world)
      (loop for b being the hash-values of (%world-bodies world) do (%invalidate b))
      (loop for s being the hash-keys of (%world-shapes world) do (%invalidate s))
      (loop for c being the hash-keys of (%world-constraints world) do (%invalidate c))
      (clrhash (%world-bodies world))
      (clrhash (%world-shapes world))
      (clrhash (%world-constraints world))))
  (free-orphaned-worlds)
  nil)

(defun call-with-world (function &rest make-world-args)
  "Call FUNCTION with a new world made with MAKE-WORLD-ARGS and destroy the
world afterwards, however FUNCTION exits."
  (let ((world (apply #'make-world make-world-args)))
    (unwind-protect (funcall function world)
      (destroy-world world))))

(defmacro with-world ((var &rest make-world-args) &body body)
  "Bind VAR to a new world (MAKE-WORLD-ARGS as for MAKE-WORLD) during BODY,
then destroy it."
  `(call-with-world (lambda (,var) ,@body) ,@make-world-args))

(defun world-gravity (world)
  "The gravity of WORLD as a 3D-VECTOR."
  (%with-doubles (g 3)
    (%call 'world-gravity (assembly.%bullet:world-get-gravity (%ptr world 'world-gravity) g))
    (%buffer->vector g)))

(defun (setf world-gravity) (gravity world)
  "Set the gravity of WORLD (3D-VECTOR or three reals); applies to existing
dynamic bodies too."
  (multiple-value-bind (gx gy gz) (%vector3 gravity 'gravity '(setf world-gravity))
    (%call '(setf world-gravity)
           (assembly.%bullet:world-set-gravity (%ptr world '(setf world-gravity)) gx gy gz)))
  gravity)

(defun step-world (world dt &key (substeps 1))
  "Advance the dynamics of WORLD by DT seconds in exactly SUBSTEPS internal
steps of DT/SUBSTEPS each (no interpolation, no accumulator: the number of
internal steps never varies).  Joint feedback afterwards reflects the last
internal step.  Blocks for the computation; the caller's thread only."
  (let ((dt (%d dt 'dt 'step-world)))
    (unless (and (> dt 0) (typep substeps '(integer 1 100000)))
      (error 'invalid-argument :name (if (> dt 0) 'substeps 'dt)
                               :value (if (> dt 0) substeps dt)
                               :expected "dt > 0 and 1 <= substeps <= 100000"))
    (%call 'step-world (assembly.%bullet:world-step (%ptr world 'step-world) dt substeps))))

(defun world-bodies (world)
  "A fresh list of the live bodies of WORLD."
  (%ptr world 'world-bodies)
  (loop for b being the hash-values of (%world-bodies world) collect b))

(defun world-shapes (world)
  "A fresh list of the live shapes of WORLD."
  (%ptr world 'world-shapes)
  (loop for s being the hash-keys of (%world-shapes world) collect s))

(defun world-constraints (world)
  "A fresh list of the live constraints of WORLD."
  (%ptr world 'world-constraints)
  (loop for c being the hash-keys of (%world-constraints world) collect c))

(defun find-body (world id)
  "The body of WORLD whose BODY-ID is ID, or NIL."
  (gethash id (%world-bodies world)))

(defun world-object-counts (world)
  "(values shapes bodies constraints) as the C side counts them (for tests
and leak checks)."
  (%with-out ((s :int) (b :int) (c :int))
    (%call 'world-object-counts
           (assembly.%bullet:world-counts (%ptr world 'world-object-counts) s b c))
    (values (cffi:mem-ref s :int) (cffi:mem-ref b :int) (cffi:mem-ref c :int))))
