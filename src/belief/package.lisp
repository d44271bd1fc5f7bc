;;;; The belief state: a Bullet world of named objects with holders and
;;;; attachments, world copies and snapshots, and contact-point estimation
;;;; for touches (thesis §3.3).

(defpackage #:assembly.belief
  (:use #:cl)
  (:import-from #:assembly.core
                #:assembly-error #:plan-failure #:invalid-argument
                #:non-finite-value #:check-finite)
  (:import-from #:assembly.designators #:object-type)
  (:local-nicknames (#:tf #:assembly.transforms)
                    (#:bullet #:assembly.bullet)
                    (#:prolog #:assembly.prolog)
                    (#:desig #:assembly.designators))
  (:documentation "The robot's belief about the world: named objects (name,
type, pose, shape given as data, holder) living in a Bullet world, rigid and
loose attachment chains, independent world copies, snapshots, and the two
contact-point estimators a touch uses (the thesis' pseudo ray cast and an
exact margin-free method).")
  (:export
   ;; conditions
   #:belief-error #:belief-state-destroyed #:belief-state-destroyed-belief
   #:unknown-object #:unknown-object-name
   #:duplicate-object #:duplicate-object-name
   #:invalid-shape #:invalid-shape-shape #:invalid-shape-reason
   #:attachment-cycle #:attachment-cycle-object #:attachment-cycle-parent
   #:offset-too-big #:offset-too-big-moving #:offset-too-big-target
   #:offset-too-big-direction #:offset-too-big-reason
   ;; shapes
   #:*shape-margin* #:shape-spec-p #:check-shape-spec
   ;; belief states and objects
   #:*belief* #:belief-state #:belief-state-p #:belief-state-alive-p
   #:make-belief-state #:destroy-belief-state #:with-belief-state
   #:add-object #:remove-object #:object-exists-p
   #:object-pose #:object-type #:object-shape #:object-holder
   #:object-attachment-kind #:object-children
   #:object-aabb #:object-names #:objects-of-type
   ;; attachments
   #:move-object #:attach-object #:detach-object #:attached-objects
   ;; copies and snapshots
   #:copy-world #:save-world-state #:restore-world-state #:world-state
   ;; contact points
   #:pseudo-raycast-contact-point #:exact-contact-point
   #:*contact-retract* #:*contact-range* #:*contact-step* #:*exact-standoff*))
