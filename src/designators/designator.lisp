;;;; Designator objects, the AN / A macros, properties, printing, and the
;;;; solution protocol (REFERENCE, NEXT-SOLUTION).  Thesis section 2.8.2.
;;;;
;;;; A designator holds its kind (:action :motion :object :location) and its
;;;; properties, a list of (KEY VALUE) with KEY a keyword.  Its solutions are
;;;; a lazy list computed on first use by RESOLVE-DESIGNATOR; REFERENCE is the
;;;; first, NEXT-SOLUTION a new designator standing for the rest.

(in-package #:assembly.designators)

;;; Conditions.

(define-condition designator-error (plan-failure)
  ((designator :initarg :designator :initform nil :reader designator-error-designator))
  (:report (lambda (c s)
             (format s "Designator failure for ~S" (designator-error-designator c))))
  (:documentation "A designator could not be used as asked.  A PLAN-FAILURE:
plans recover, e.g. by trying another designator.  DESIGNATOR is the one."))

(define-condition no-solution (designator-error) ()
  (:report (lambda (c s)
             (format s "No solution for designator ~S" (designator-error-designator c))))
  (:documentation "REFERENCE found no solution for DESIGNATOR (the rules and
the belief state describe nothing that fits)."))

(define-condition malformed-designator (assembly-error)
  ((form :initarg :form :reader malformed-designator-form)
   (reason :initarg :reason :initform nil :reader malformed-designator-reason))
  (:report (lambda (c s)
             (format s "Malformed designator ~S~@[: ~A~]"
                     (malformed-designator-form c) (malformed-designator-reason c))))
  (:documentation "A designator description that is not (KIND (KEY VALUE)…)
with KIND one of action, motion, object, location."))

;;; Classes.

(defclass designator ()
  ((properties :initarg :properties :reader desig-properties)
   (solutions :initform nil)
   (resolved :initform nil)
   (lock :initform (bt:make-lock "designator") :reader %desig-lock))
  (:documentation "A symbolic description.  DESIG-PROPERTIES: a list of
(KEY VALUE), KEY a keyword.  Solutions are computed lazily, once; a
designator may be resolved from any thread (resolution is serialised)."))

(defclass action-designator (designator) ()
  (:documentation "Describes an action; its solutions are groundings
(FUNCTION ARG…) that PERFORM applies."))
(defclass motion-designator (designator) ()
  (:documentation "Describes a motion of the robot; its solutions are
complete motion designators (defaults filled in) a process module executes."))
(defclass object-designator (designator) ()
  (:documentation "Describes an object; its solutions are plists
(:NAME n :TYPE type :POSE pose) from the belief-state predicates."))
(defclass location-designator (designator) ()
  (:documentation "Describes a location; its solutions are poses, possibly
many, produced lazily."))

(defun designator-p (x)
  "True when X is a designator."
  (typep x 'designator))

(defgeneric desig-kind (designator)
  (:documentation "The kind of DESIGNATOR: :ACTION, :MOTION, :OBJECT or :LOCATION.")
  (:method ((d action-designator)) :action)
  (:method ((d motion-designator)) :motion)
  (:method ((d object-designator)) :object)
  (:method ((d location-designator)) :location))

(defun %kind-class (kind form)
  (case (and (symbolp kind) (intern (symbol-name kind) :keyword))
    (:action 'action-designator) (:motion 'motion-designator)
    (:object 'object-designator) (:location 'location-designator)
    (t (error 'malformed-designator :form form
                                    :reason "the kind must be action, motion, object or location"))))

(defun normalize-value (value)
  "VALUE with symbols (except NIL and T) made keywords, through lists."
  (cond ((or (null value) (eq value t) (keywordp value)) value)
        ((symbolp value) (intern (symbol-name value) :keyword))
        ((consp value) (let ((a (normalize-value (car value)))
                             (d (normalize-value (cdr value))))
                         (if (and (eq a (car value)) (eq d (cdr value))) value (cons a d))))
        (t value)))

(defun make-designator (kind properties)
  "A new designator of KIND (action, motion, object or location, as symbol
or keyword) with PROPERTIES, a list of (KEY VALUE) (or (KEY . VALUE) conses
are not accepted: use two-element lists).  Keys and symbol values are
normalised to keywords.  Signals MALFORMED-DESIGNATOR."
  (let ((class (%kind-class kind (list kind properties))))
    (make-instance
     class
     :properties
     (mapcar (lambda (p)
               (unless (and (consp p) (symbolp (car p)) (car p)
                            (consp (cdr p)) (null (cddr p)))
                 (error 'malformed-designator :form (list kind properties)
                                              :reason (format nil "property ~S is not (KEY VALUE)" p)))
               (list (intern (symbol-name (car p)) :keyword) (normalize-value (second p))))
             properties))))

(defun %value-form (value)
  "The form that computes a property VALUE written in an AN / A form."
  (cond ((variable-symbol-p value) value)
        ((or (null value) (eq value t) (keywordp value)) value)
        ((symbolp value) (intern (symbol-name value) :keyword))
        ((and (consp value) (symbolp (car value))
              (member (symbol-name (car value)) '("AN" "A") :test #'string=)
              (consp (cdr value)) (symbolp (second value))
              (member (symbol-name (second value)) '("ACTION" "MOTION" "OBJECT" "LOCATION")
                      :test #'string=))
         value)
        ((and (consp value) (eq (car value) 'quote)) value)
        ((and (consp value) (null (cdr (last value))))
         (if (every (lambda (v) (not (or (variable-symbol-p v) (consp v)))) value)
             `',(normalize-value value)
             `(list ,@(mapcar #'%value-form value))))
        ((consp value) `',value)
        (t value)))

(defun %designator-form (kind properties whole)
  (%kind-class kind whole)
  (dolist (p properties)
    (unless (and (consp p) (symbolp (car p)) (car p) (consp (cdr p)) (null (cddr p)))
      (error 'malformed-designator :form whole
                                   :reason (format nil "property ~S is not (KEY VALUE)" p))))
  `(make-designator ,(intern (symbol-name kind) :keyword)
                    (list ,@(mapcar (lambda (p)
                                      `(list ,(intern (symbol-name (car p)) :keyword)
                                             ,(%value-form (second p))))
                                    properties))))

(defmacro an (&whole whole kind &body properties)
  "Make a designator of KIND (action, motion, object, location) from
PROPERTIES written (KEY VALUE).  KEY and symbol VALUEs become keywords; a
?symbol VALUE takes the value of the Lisp variable of that name in scope; a
nested (an …) / (a …) is a designator; lists are built element by element
with the same rules.  Example:
  (an action (type touching) (object (an object (name holder))) (pose ?p))"
  (%designator-form kind properties whole))

(defmacro a (&whole whole kind &body properties)
  "Same as AN (for \"a motion\", \"a location\")."
  (%designator-form kind properties whole))

(defun desig-prop-value (designator key)
  "The value of the property KEY (a symbol, compared by name) of DESIGNATOR,
or NIL; second value true when the property is present."
  (let* ((key (if (keywordp key) key (intern (symbol-name key) :keyword)))
         (p (assoc key (desig-properties designator))))
    (values (second p) (and p t))))

(defun copy-designator (designator &key (new-properties '()))
  "A fresh, unresolved designator of the same kind as DESIGNATOR with its
properties; NEW-PROPERTIES (a list of (KEY VALUE)) replace or add to them."
  (let* ((new (mapcar (lambda (p) (list (intern (symbol-name (car p)) :keyword)
                                        (normalize-value (second p))))
                      new-properties))
         (props (append new (remove-if (lambda (p) (assoc (car p) new))
                                       (desig-properties designator)))))
    (make-instance (class-of designator) :properties props)))

(defmethod print-object ((d designator) s)
  (if *print-readably*
      (call-next-method)
      (print-unreadable-object (d s)
        (format s "~:@(~A~)~{ ~S~}" (desig-kind d) (desig-properties d)))))

;;; Solutions.

(defgeneric resolve-designator (designator)
  (:documentation "The solutions of DESIGNATOR as a lazy list (computed by
the rules of its kind).  Called once per designator by DESIGNATOR-SOLUTIONS;
define methods for new designator classes."))

(defun designator-solutions (designator)
  "The lazy list of DESIGNATOR's solutions (resolving it on first use)."
  (bt:with-lock-held ((%desig-lock designator))
    (with-slots (solutions resolved) designator
      (unless resolved
        (setf solutions (resolve-designator designator) resolved t))
      solutions)))

(defun reference (designator)
  "The first solution of DESIGNATOR: a grounding (FUNCTION ARG…) for an
action, a complete motion designator for a motion, a plist (:NAME :TYPE
:POSE) for an object, a pose for a location.  Signals NO-SOLUTION (a plan
failure naming DESIGNATOR) when there is none."
  (let ((solutions (designator-solutions designator)))
    (if solutions
        (lazy-car solutions)
        (error 'no-solution :designator designator))))

(defun next-solution (designator)
  "A new designator with DESIGNATOR's properties whose REFERENCE is the next
solution of DESIGNATOR, or NIL when there is none.  Computes only up to that
solution."
  (let* ((solutions (designator-solutions designator))
         (rest (bt:with-lock-held ((%desig-lock designator)) (lazy-cdr solutions))))
    (when rest
      (let ((next (copy-designator designator)))
        ;; The chain shares one lock: its designators share stream cells.
        (setf (slot-value next 'solutions) rest
              (slot-value next 'resolved) t
              (slot-value next 'lock) (%desig-lock designator))
        next))))
