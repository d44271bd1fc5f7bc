;;;; Handles, the conditions of the layer, and the boundary discipline.
;;;;
;;;; A HANDLE wraps one C object.  Its POINTER slot becomes NIL when the
;;;; object is destroyed (explicitly or with its world); every operation reads
;;;; the pointer through %PTR, which signals DESTROYED-HANDLE instead of
;;;; passing a dangling pointer to C.  Every call into C goes through %CALL:
;;;; float traps masked, status checked, failure turned into BULLET-ERROR.

(in-package #:assembly.bullet)

(define-condition bullet-error (assembly-error)
  ((operation :initarg :operation :reader bullet-error-operation)
   (status :initarg :status :reader bullet-error-status)
   (message :initarg :message :reader bullet-error-message))
  (:report (lambda (c s)
             (format s "Bullet ~(~A~) failed (status ~D): ~A"
                     (bullet-error-operation c) (bullet-error-status c)
                     (bullet-error-message c))))
  (:documentation "A call into the Bullet shim failed.  OPERATION names the
Lisp operation, STATUS is the shim's negative status code (-1 bad argument,
-2 object in use, -3 Bullet/C++ failure, -4 out of memory) and MESSAGE the
shim's explanation.  The world is unchanged by the failed call."))

(define-condition destroyed-handle (assembly-error)
  ((object :initarg :object :reader destroyed-handle-object)
   (operation :initarg :operation :reader destroyed-handle-operation))
  (:report (lambda (c s)
             (format s "~(~A~) on ~A, which was destroyed (or its world was)"
                     (destroyed-handle-operation c)
                     (type-of (destroyed-handle-object c)))))
  (:documentation "An operation was applied to a world, shape, body or
constraint after it (or its world) was destroyed."))

(defclass handle ()
  ((pointer :initarg :pointer :initform nil
            :documentation "The C object, or NIL once destroyed."))
  (:documentation "Base class of the objects that stand for a C object of the
shim: WORLD, SHAPE, BODY and CONSTRAINT."))

(defgeneric alive-p (handle)
  (:documentation "True while HANDLE's C object exists (it was neither
destroyed nor freed with its world).  Any thread may ask.")
  (:method ((h handle)) (and (slot-value h 'pointer) t)))

(declaim (inline %ptr))
(defun %ptr (handle operation)
  "The live foreign pointer of HANDLE, or signal DESTROYED-HANDLE."
  (or (slot-value handle 'pointer)
      (error 'destroyed-handle :object handle :operation operation)))

(defun %invalidate (handle)
  (setf (slot-value handle 'pointer) nil))

(defmacro %masked (&body body)
  "Run BODY with every IEEE float trap masked (Bullet computes with NaN and
infinities internally; SBCL would trap on them) and with interrupts
deferred: an evaporation (SB-THREAD:INTERRUPT-THREAD from PURSUE) must never
unwind through C++ frames, which leaves Bullet's state half-updated and
crashes a later call.  The interrupt is delivered when the call returns."
  `(sb-sys:without-interrupts
     (sb-int:with-float-traps-masked (:overflow :invalid :divide-by-zero :inexact :underflow)
       ,@body)))

(defun %signal-failure (operation status)
  (error 'bullet-error :operation operation :status status
                       :message (assembly.%bullet:last-error)))

(defmacro %call (operation form)
  "Evaluate FORM, a call of a raw shim function, with float traps masked;
signal BULLET-ERROR naming OPERATION when it returns a non-zero status."
  (let ((status (gensym "STATUS")))
    `(let ((,status (%masked ,form)))
       (declare (type fixnum ,status))
       (unless (zerop ,status) (%signal-failure ,operation ,status))
       (values))))

;;; Numbers and poses at the boundary.

(defun %non-finite (value name where)
  (error 'non-finite-value :name name :value value :where where))

(declaim (inline %d))
(defun %d (value name where)
  "VALUE as a finite DOUBLE-FLOAT, or signal NON-FINITE-VALUE (NaN, infinity)
or INVALID-ARGUMENT (not a real).  Never compares a NaN (that would trap)."
  (typecase value
    (double-float
     (if (or (sb-ext:float-nan-p value) (sb-ext:float-infinity-p value))
         (%non-finite value name where)
         value))
    (float
     (if (or (sb-ext:float-nan-p value) (sb-ext:float-infinity-p value))
         (%non-finite value name where)
         (coerce value 'double-float)))
    (t (check-finite value name where))))

(defun %check-pose (pose name)
  (unless (typep pose 'pose)
    (error 'invalid-argument :name name :value pose :expected "an assembly.transforms pose")))

(declaim (inline %pose->buffer))
(defun %pose->buffer (pose ptr)
  "Write POSE (a pose; finite by construction) as x y z qx qy qz qw at PTR."
  (let ((o (origin pose)) (q (orientation pose)))
    (setf (cffi:mem-aref ptr :double 0) (assembly.transforms:x o)
          (cffi:mem-aref ptr :double 1) (assembly.transforms:y o)
          (cffi:mem-aref ptr :double 2) (assembly.transforms:z o)
          (cffi:mem-aref ptr :double 3) (assembly.transforms:x q)
          (cffi:mem-aref ptr :double 4) (assembly.transforms:y q)
          (cffi:mem-aref ptr :double 5) (assembly.transforms:z q)
          (cffi:mem-aref ptr :double 6) (assembly.transforms:w q))
    ptr))

(defun %buffer->pose (ptr &optional (offset 0))
  (flet ((r (i) (cffi:mem-aref ptr :double (+ offset i))))
    (make-pose (make-3d-vector (r 0) (r 1) (r 2))
               (make-quaternion (r 3) (r 4) (r 5) (r 6)))))

(defun %buffer->vector (ptr &optional (offset 0))
  (make-3d-vector (cffi:mem-aref ptr :double offset)
                  (cffi:mem-aref ptr :double (+ offset 1))
                  (cffi:mem-aref ptr :double (+ offset 2))))

(defun %vector3 (v name where)
  "Three finite doubles from V: a 3D-VECTOR, or a list or vector of 3 reals."
  (cond ((typep v '3d-vector)
         (values (assembly.transforms:x v) (assembly.transforms:y v) (assembly.transforms:z v)))
        ((and (typep v 'sequence) (= (length v) 3))
         (values (%d (elt v 0) name where) (%d (elt v 1) name where) (%d (elt v 2) name where)))
        (t (error 'invalid-argument :name name :value v
                                    :expected "a 3d-vector or a sequence of 3 reals"))))

(defmacro %with-doubles ((var count) &body body)
  "Bind VAR to a stack-allocated foreign array of COUNT doubles."
  `(cffi:with-foreign-object (,var :double ,count) ,@body))

(defmacro %with-out ((&rest bindings) &body body)
  "Each binding is (VAR TYPE): a foreign out-parameter cell of TYPE."
  (if (null bindings)
      `(progn ,@body)
      `(cffi:with-foreign-object (,(first (first bindings)) ,(second (first bindings)))
         (%with-out ,(rest bindings) ,@body))))

(defun shim-version ()
  "The version of the loaded shim and of Bullet: (values major minor
bullet-version), e.g. 1 0 324."
  (%with-out ((major :int) (minor :int) (bullet :int))
    (%call 'shim-version (assembly.%bullet:version major minor bullet))
    (values (cffi:mem-ref major :int) (cffi:mem-ref minor :int) (cffi:mem-ref bullet :int))))

(setf (documentation 'bullet-error-operation 'function) "The operation whose shim call failed."
      (documentation 'bullet-error-status 'function) "The shim's negative status code."
      (documentation 'bullet-error-message 'function) "The shim's explanation (a string)."
      (documentation 'destroyed-handle-object 'function) "The destroyed handle that was used."
      (documentation 'destroyed-handle-operation 'function) "The operation that was attempted.")
