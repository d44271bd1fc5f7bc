;;;; The belief-state predicates of the designator layer's interface
;;;; (src/designators/resolution.lisp): OBJECT-TYPE and OBJECT-NAME-POSE
;;;; answered from *BELIEF*, so (an object (name :holder)) resolves through
;;;; the belief state.  Both clauses add to the predicates the designator
;;;; layer declares; its in-memory world keeps working beside them.

(in-package #:assembly.belief)

(prolog:def-prolog-handler belief-object (?name ?type ?pose)
  ;; (belief-object NAME TYPE POSE): each object of the live *BELIEF*, or
  ;; just NAME's when NAME is bound.  No solutions without a live belief.
  (let ((belief *belief*))
    (when (belief-state-alive-p belief)
      (handler-case
          (with-belief-lock (belief)
            (let ((table (%belief-objects belief)))
              (if (prolog:unbound-var-p ?name)
                  (loop for n in (reverse (%belief-order belief))
                        for o = (gethash n table)
                        collect (list n (obj-type o) (obj-pose o)))
                  (let ((o (and (symbolp ?name) (gethash ?name table))))
                    (when o (list (list ?name (obj-type o) (obj-pose o))))))))
        (belief-state-destroyed () nil)))))

(prolog:def-fact-group belief-state-objects (desig:object-type desig:object-name-pose)
  (prolog:<- (desig:object-type ?name ?type) (belief-object ?name ?type ?_))
  (prolog:<- (desig:object-name-pose ?name ?pose) (belief-object ?name ?_ ?pose)))
