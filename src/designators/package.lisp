;;;; Designators: symbolic descriptions of actions, motions, objects and
;;;; locations, resolved through rules of the Prolog engine; PERFORM; and the
;;;; process-module machinery robot backends plug into.

(defpackage #:assembly.designators
  (:use #:cl #:assembly.core #:assembly.prolog)
  (:shadowing-import-from #:assembly.prolog #:fail)
  (:import-from #:assembly.language #:define-task-variable)
  (:import-from #:assembly.transforms
                #:make-3d-vector #:make-pose #:origin #:orientation #:pose #:pose-p
                #:v+ #:v- #:v* #:v-norm #:v-normalize #:v-cross #:v-dot
                #:axis-angle->quaternion #:make-identity-rotation #:x #:y #:z)
  (:export
   ;; designators
   #:designator #:action-designator #:motion-designator #:object-designator
   #:location-designator #:an #:a #:make-designator #:designator-p
   #:desig-kind #:desig-properties #:desig-prop-value #:reference #:next-solution
   #:copy-designator #:designator-solutions #:resolve-designator
   ;; rule predicates (extend them with fact groups)
   #:desig-prop #:desig-kind-is #:action-grounding #:motion-grounding
   #:motion-default #:motion-requires #:matching-process-module
   #:active-process-module #:location-pose #:object-grounding
   #:object-name-pose #:object-type #:object-approach-distance #:prop-or-default
   #:object-name #:complete-motion #:touch-direction #:touch-distance
   ;; the in-memory world for tests
   #:*memory-world* #:make-memory-world #:with-memory-world #:memory-object
   ;; perform and process modules
   #:perform #:process-module #:process-module-name #:pm-execute #:pm-can-execute-p
   #:pm-start #:pm-stop #:*process-modules* #:with-process-modules-running
   #:logging-process-module #:pm-received #:pm-aborted
   #:touch-motions #:perform-motions #:direction-vector
   ;; conditions
   #:designator-error #:designator-error-designator #:no-solution
   #:malformed-designator #:malformed-designator-form
   #:no-process-module #:no-process-module-motion
   #:motion-failure #:motion-failure-motion #:motion-failure-reason
   #:unreachable-goal #:unreachable-goal-goal))
