;;;; Conditions signalled by the fluent layer.  Misuse is an ASSEMBLY-ERROR;
;;;; a dead sensor (FLUENT-INACTIVE) is a PLAN-FAILURE a plan can recover from.

(in-package #:assembly.fluents)

(define-condition fluent-error (assembly-error)
  ((fluent :initarg :fluent :initform nil :reader fluent-error-fluent))
  (:report (lambda (c s) (format s "Fluent error on ~S" (fluent-error-fluent c))))
  (:documentation "Root of the fluent layer's misuse errors.  FLUENT-ERROR-FLUENT
is the fluent concerned (or NIL)."))

(define-condition not-a-fluent (invalid-argument)
  ()
  (:default-initargs :name 'fluent :expected "a fluent (see MAKE-FLUENT)")
  (:report (lambda (c s)
             (format s "~S is not a fluent (argument ~A expects a fluent made by ~
                        MAKE-FLUENT or a fluent network operator)"
                     (assembly.core:invalid-argument-value c)
                     (assembly.core:invalid-argument-name c))))
  (:documentation "Something that is not a fluent was given where a fluent is
required (WAIT-FOR, PULSE, PULSED, ...)."))

(define-condition invalid-timeout (invalid-argument)
  ()
  (:default-initargs :name 'timeout :expected "NIL or a non-negative finite real (seconds)")
  (:report (lambda (c s)
             (format s "Invalid ~A ~S: expected NIL (wait forever) or a ~
                        non-negative finite number of seconds"
                     (assembly.core:invalid-argument-name c)
                     (assembly.core:invalid-argument-value c))))
  (:documentation "A timeout or duration that is negative, non-numeric or not finite."))

(define-condition fluent-not-settable (fluent-error)
  ()
  (:report (lambda (c s)
             (format s "Fluent ~S is derived from other fluents and cannot be set; ~
                        set one of its sources instead" (fluent-error-fluent c))))
  (:documentation "(SETF VALUE) on a derived fluent (FL-FUNCALL, PULSED, ...)."))

(define-condition fluent-recursive-update (fluent-error)
  ((callback-of :initarg :callback-of :initform nil
                :reader fluent-recursive-update-callback-of))
  (:report (lambda (c s)
             (format s "Cannot set, pulse or wait for fluent ~S from inside ~
                        the update function of derived fluent ~S: functions of ~
                        derived fluents run while the network is being updated ~
                        and must neither change fluents nor block"
                     (fluent-error-fluent c) (fluent-recursive-update-callback-of c))))
  (:documentation "A fluent was set, pulsed or waited for from inside the
function of a derived fluent (one of the network's update callbacks).
Nothing was changed by the offending call."))

(define-condition fluent-function-error (fluent-error)
  ((original :initarg :original :reader fluent-function-error-original))
  (:report (lambda (c s)
             (format s "The function of derived fluent ~S signalled ~S: ~A~%~
                        The derived fluent keeps its previous value."
                     (fluent-error-fluent c)
                     (type-of (fluent-function-error-original c))
                     (fluent-function-error-original c))))
  (:documentation "The function of a derived fluent signalled a condition
while computing a value.  ORIGINAL is that condition.  The derived fluent
keeps its previous value; the source that was set keeps its new value; all
other dependents were updated normally."))

(define-condition fluent-inactive (plan-failure)
  ((fluent :initarg :fluent :reader fluent-inactive-fluent)
   (within :initarg :within :reader fluent-inactive-within))
  (:report (lambda (c s)
             (format s "Fluent ~S is inactive: no pulse within ~,3F s (sensor dead?)"
                     (fluent-inactive-fluent c) (fluent-inactive-within c))))
  (:documentation "Signalled by FL-GATE when a fluent (typically a sensor
fluent) has not been pulsed within the allowed time.  A PLAN-FAILURE."))

(setf (documentation 'fluent-error-fluent 'function)
      "The fluent a FLUENT-ERROR is about (or NIL)."
      (documentation 'fluent-recursive-update-callback-of 'function)
      "The derived fluent whose function made the refused call."
      (documentation 'fluent-function-error-original 'function)
      "The condition the derived fluent's function signalled."
      (documentation 'fluent-inactive-fluent 'function)
      "The fluent FL-GATE found inactive."
      (documentation 'fluent-inactive-within 'function)
      "The window, in seconds, in which FL-GATE expected a pulse.")
