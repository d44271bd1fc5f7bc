;;;; Packages of the Bullet layer.
;;;;
;;;; ASSEMBLY.%BULLET is the raw binding: one DEFCFUN per C function of
;;;; src/bullet-ffi/c/assembly_bullet.h, named like the C function without
;;;; its ab_ prefix.  Nothing there checks anything; use ASSEMBLY.BULLET.

(defpackage #:assembly.%bullet
  (:use #:cl)
  (:documentation "Raw CFFI bindings of the assembly Bullet shim (unchecked).")
  (:export
   #:+ok+ #:+e-argument+ #:+e-state+ #:+e-bullet+ #:+e-memory+ #:+point-doubles+
   #:+shape-box+ #:+shape-sphere+ #:+shape-cylinder+ #:+shape-capsule+
   #:+shape-hull+ #:+shape-compound+ #:+shape-trimesh+
   #:+body-static+ #:+body-kinematic+ #:+body-dynamic+
   #:+geometry-bullet+ #:+geometry-exact+
   #:last-error #:version
   #:world-create #:world-destroy #:world-set-gravity #:world-get-gravity
   #:world-step #:world-counts
   #:shape-box #:shape-sphere #:shape-cylinder #:shape-capsule #:shape-convex-hull
   #:shape-compound #:compound-add-child #:compound-child-count #:compound-child
   #:shape-triangle-mesh #:shape-hacd #:shape-destroy #:shape-kind
   #:shape-set-margin #:shape-get-margin #:shape-dimensions
   #:shape-hull-point-count #:shape-hull-points #:shape-local-aabb
   #:body-create #:body-destroy #:body-id #:body-set-pose #:body-get-pose #:body-teleport
   #:body-set-velocity #:body-get-velocity #:body-set-material #:body-get-material
   #:body-mass #:body-aabb #:body-set-filter #:body-get-filter
   #:body-set-pair-collision #:body-apply-force #:body-clear-forces #:body-set-sleeping
   #:body-set-contact-stiffness
   #:constraint-fixed #:constraint-spring6 #:spring6-set-limit #:spring6-set-spring
   #:spring6-set-equilibrium #:constraint-destroy #:constraint-feedback
   #:contact-pair #:contact-world #:closest-points #:convex-distance
   #:convex-sweep #:ray-test))

(defpackage #:assembly.bullet
  (:use #:cl)
  (:import-from #:assembly.core
                #:assembly-error #:invalid-argument #:non-finite-value #:check-finite)
  (:import-from #:assembly.transforms
                #:make-3d-vector #:make-quaternion #:make-pose #:make-identity-pose
                #:origin #:orientation #:pose #:3d-vector)
  (:documentation "Bullet physics worlds, shapes, bodies, constraints and
collision queries as Lisp objects.  Every handle is owned by its world;
DESTROY-WORLD frees and invalidates all of them.  A world is used by one
thread at a time.")
  (:export
   ;; conditions
   #:bullet-error #:bullet-error-operation #:bullet-error-status #:bullet-error-message
   #:destroyed-handle #:destroyed-handle-object #:destroyed-handle-operation
   #:mesh-error #:mesh-error-file #:mesh-error-reason
   #:shim-unavailable
   ;; library
   #:load-shim #:shim-version
   ;; handles and worlds
   #:handle #:alive-p #:world #:make-world #:destroy-world #:with-world #:call-with-world
   #:world-gravity #:step-world #:world-bodies #:world-shapes #:world-constraints
   #:find-body #:world-object-counts #:free-orphaned-worlds
   ;; shapes
   #:shape #:shape-world #:shape-kind #:shape-margin #:shape-dimensions
   #:make-box-shape #:make-sphere-shape #:make-cylinder-shape #:make-capsule-shape
   #:make-convex-hull-shape #:make-compound-shape #:make-triangle-mesh-shape
   #:make-hacd-shape #:destroy-shape #:shape-hull-points #:shape-hull-point-count
   #:compound-children #:add-compound-child #:shape-local-aabb #:convex-shape-p
   ;; bodies
   #:body #:body-world #:body-shape #:body-kind #:body-id #:body-user-data
   #:make-body #:destroy-body #:body-pose #:body-pose-values #:set-body-pose-values
   #:body-pose-into #:teleport-body #:body-linear-velocity #:body-angular-velocity
   #:body-mass #:body-friction #:body-restitution #:body-damping #:set-body-material
   #:body-aabb #:body-collision-filter #:set-body-collision-filter
   #:set-pair-collision #:apply-force #:clear-forces #:set-body-sleeping
   #:set-body-contact-stiffness
   ;; constraints
   #:constraint #:constraint-world #:constraint-body-a #:constraint-body-b
   #:constraint-kind #:make-fixed-constraint #:make-spring-constraint
   #:set-spring-axis #:set-spring-limit #:set-spring-equilibrium
   #:constraint-feedback #:constraint-feedback-into #:destroy-constraint
   ;; queries
   #:contact-point #:contact-point-p #:contact-distance #:contact-normal
   #:contact-point-a #:contact-point-b #:contact-body-b
   #:contact-test #:world-contact-test #:closest-points #:convex-distance
   #:convex-sweep #:ray-test
   ;; meshes
   #:mesh #:mesh-vertices #:mesh-triangles #:mesh-file #:mesh-vertex-count
   #:mesh-triangle-count #:read-mesh #:read-stl #:read-obj #:make-mesh-shape
   #:mesh-bounds #:simplify-mesh))
