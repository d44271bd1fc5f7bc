;;;; Conditions of the belief layer.  Misuse and bad input are BELIEF-ERRORs
;;;; (ASSEMBLY-ERRORs); a touch whose contact lies outside the search window is
;;;; OFFSET-TOO-BIG, a PLAN-FAILURE the touch plan recovers from.

(in-package #:assembly.belief)

(define-condition belief-error (assembly-error) ()
  (:documentation "Root of the belief layer's errors (misuse and bad input)."))

(define-condition belief-state-destroyed (belief-error)
  ((belief :initarg :belief :reader belief-state-destroyed-belief))
  (:report (lambda (c s)
             (format s "The belief state ~A was destroyed; it cannot be used any more."
                     (belief-state-destroyed-belief c))))
  (:documentation "Signalled by every operation on a belief state after
DESTROY-BELIEF-STATE.  BELIEF is the dead state."))

(define-condition unknown-object (belief-error)
  ((name :initarg :name :reader unknown-object-name)
   (belief :initarg :belief :initform nil :reader unknown-object-belief))
  (:report (lambda (c s)
             (format s "No object named ~S in the belief state~@[ ~A~]."
                     (unknown-object-name c) (unknown-object-belief c))))
  (:documentation "An object NAME that the belief state does not hold."))

(define-condition duplicate-object (belief-error)
  ((name :initarg :name :reader duplicate-object-name))
  (:report (lambda (c s)
             (format s "An object named ~S already exists in the belief state."
                     (duplicate-object-name c))))
  (:documentation "ADD-OBJECT with a NAME that is already taken."))

(define-condition invalid-shape (belief-error)
  ((shape :initarg :shape :reader invalid-shape-shape)
   (reason :initarg :reason :reader invalid-shape-reason))
  (:report (lambda (c s)
             (format s "Invalid shape description ~S: ~A"
                     (invalid-shape-shape c) (invalid-shape-reason c))))
  (:documentation "A shape description (data such as (:box 0.1 0.2 0.3)) that
is malformed.  SHAPE is the offending (sub)description, REASON a string."))

(define-condition attachment-cycle (belief-error)
  ((object :initarg :object :reader attachment-cycle-object)
   (parent :initarg :parent :reader attachment-cycle-parent))
  (:report (lambda (c s)
             (format s "Attaching ~S to ~S would close a cycle of attachments."
                     (attachment-cycle-object c) (attachment-cycle-parent c))))
  (:documentation "ATTACH-OBJECT would make OBJECT (transitively) its own parent."))

(define-condition offset-too-big (plan-failure)
  ((moving :initarg :moving :initform nil :reader offset-too-big-moving)
   (target :initarg :target :initform nil :reader offset-too-big-target)
   (direction :initarg :direction :initform nil :reader offset-too-big-direction)
   (reason :initarg :reason :initform :no-contact :reader offset-too-big-reason))
  (:report (lambda (c s)
             (format s "No contact between ~S and ~S along ~S within the search ~
                        window (~(~A~)): the believed offset is too big."
                     (offset-too-big-moving c) (offset-too-big-target c)
                     (offset-too-big-direction c) (offset-too-big-reason c))))
  (:documentation "Contact estimation found no first contact of MOVING with
TARGET along DIRECTION inside the window (thesis §3.3.1, 'OffsetTooBigError').
REASON is :NO-CONTACT, or :OVERLAPPING-AT-START when the shapes already
overlap at the start of the window.  A PLAN-FAILURE: the touch plan recovers."))
