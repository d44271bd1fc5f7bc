;;;; One DEFCFUN per C function of c/assembly_bullet.h (same order).
;;;;
;;;; Every function returns the C status (0 = ok, negative = failure; the
;;;; message is then LAST-ERROR, per thread).  Pointers are unchecked: call
;;;; these only through ASSEMBLY.BULLET, which keeps handles valid, rejects
;;;; non-finite numbers and masks float traps.

(in-package #:assembly.%bullet)

(defconstant +ok+ 0)
(defconstant +e-argument+ -1)
(defconstant +e-state+ -2)
(defconstant +e-bullet+ -3)
(defconstant +e-memory+ -4)
(defconstant +point-doubles+ 10)
(defconstant +shape-box+ 1)
(defconstant +shape-sphere+ 2)
(defconstant +shape-cylinder+ 3)
(defconstant +shape-capsule+ 4)
(defconstant +shape-hull+ 5)
(defconstant +shape-compound+ 6)
(defconstant +shape-trimesh+ 7)
(defconstant +body-static+ 0)
(defconstant +body-kinematic+ 1)
(defconstant +body-dynamic+ 2)
(defconstant +geometry-bullet+ 0)
(defconstant +geometry-exact+ 1)

(cffi:defcfun ("ab_last_error" last-error) :string)

(cffi:defcfun ("ab_version" version) :int
  (out-major :pointer)
  (out-minor :pointer)
  (out-bullet :pointer))

(cffi:defcfun ("ab_world_create" world-create) :int
  (out :pointer))

(cffi:defcfun ("ab_world_destroy" world-destroy) :int
  (w :pointer))

(cffi:defcfun ("ab_world_set_gravity" world-set-gravity) :int
  (w :pointer)
  (gx :double)
  (gy :double)
  (gz :double))

(cffi:defcfun ("ab_world_get_gravity" world-get-gravity) :int
  (w :pointer)
  (out3 :pointer))

(cffi:defcfun ("ab_world_step" world-step) :int
  (w :pointer)
  (dt :double)
  (substeps :int))

(cffi:defcfun ("ab_world_counts" world-counts) :int
  (w :pointer)
  (out-shapes :pointer)
  (out-bodies :pointer)
  (out-constraints :pointer))

(cffi:defcfun ("ab_shape_box" shape-box) :int
  (w :pointer)
  (hx :double)
  (hy :double)
  (hz :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_sphere" shape-sphere) :int
  (w :pointer)
  (radius :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_cylinder" shape-cylinder) :int
  (w :pointer)
  (radius :double)
  (half-height :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_capsule" shape-capsule) :int
  (w :pointer)
  (radius :double)
  (half-height :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_convex_hull" shape-convex-hull) :int
  (w :pointer)
  (points :pointer)
  (npoints :int)
  (optimize :int)
  (out :pointer))

(cffi:defcfun ("ab_shape_compound" shape-compound) :int
  (w :pointer)
  (out :pointer))

(cffi:defcfun ("ab_compound_add_child" compound-add-child) :int
  (compound :pointer)
  (child :pointer)
  (pose7 :pointer))

(cffi:defcfun ("ab_compound_child_count" compound-child-count) :int
  (compound :pointer)
  (out :pointer))

(cffi:defcfun ("ab_compound_child" compound-child) :int
  (compound :pointer)
  (index :int)
  (out-child :pointer)
  (out-pose7 :pointer))

(cffi:defcfun ("ab_shape_triangle_mesh" shape-triangle-mesh) :int
  (w :pointer)
  (vertices :pointer)
  (nvertices :int)
  (triangles :pointer)
  (ntriangles :int)
  (out :pointer))

(cffi:defcfun ("ab_shape_hacd" shape-hacd) :int
  (w :pointer)
  (vertices :pointer)
  (nvertices :int)
  (triangles :pointer)
  (ntriangles :int)
  (params6 :pointer)
  (out :pointer)
  (out-nparts :pointer))

(cffi:defcfun ("ab_shape_destroy" shape-destroy) :int
  (s :pointer))

(cffi:defcfun ("ab_shape_kind" shape-kind) :int
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_set_margin" shape-set-margin) :int
  (s :pointer)
  (margin :double))

(cffi:defcfun ("ab_shape_get_margin" shape-get-margin) :int
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_dimensions" shape-dimensions) :int
  (s :pointer)
  (out3 :pointer))

(cffi:defcfun ("ab_shape_hull_point_count" shape-hull-point-count) :int
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_hull_points" shape-hull-points) :int
  (s :pointer)
  (out :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_shape_local_aabb" shape-local-aabb) :int
  (s :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_create" body-create) :int
  (w :pointer)
  (s :pointer)
  (kind :int)
  (mass :double)
  (pose7 :pointer)
  (out :pointer)
  (out-id :pointer))

(cffi:defcfun ("ab_body_destroy" body-destroy) :int
  (b :pointer))

(cffi:defcfun ("ab_body_id" body-id) :int
  (b :pointer)
  (out :pointer))

(cffi:defcfun ("ab_body_set_pose" body-set-pose) :int
  (b :pointer)
  (pose7 :pointer))

(cffi:defcfun ("ab_body_get_pose" body-get-pose) :int
  (b :pointer)
  (out7 :pointer))

(cffi:defcfun ("ab_body_set_velocity" body-set-velocity) :int
  (b :pointer)
  (linear3 :pointer)
  (angular3 :pointer))

(cffi:defcfun ("ab_body_get_velocity" body-get-velocity) :int
  (b :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_set_material" body-set-material) :int
  (b :pointer)
  (friction :double)
  (restitution :double)
  (linear-damping :double)
  (angular-damping :double))

(cffi:defcfun ("ab_body_get_material" body-get-material) :int
  (b :pointer)
  (out4 :pointer))

(cffi:defcfun ("ab_body_mass" body-mass) :int
  (b :pointer)
  (out :pointer))

(cffi:defcfun ("ab_body_aabb" body-aabb) :int
  (b :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_set_filter" body-set-filter) :int
  (b :pointer)
  (group :int)
  (mask :int))

(cffi:defcfun ("ab_body_get_filter" body-get-filter) :int
  (b :pointer)
  (out-group :pointer)
  (out-mask :pointer))

(cffi:defcfun ("ab_body_set_pair_collision" body-set-pair-collision) :int
  (a :pointer)
  (b :pointer)
  (enabled :int))

(cffi:defcfun ("ab_body_apply_force" body-apply-force) :int
  (b :pointer)
  (force3 :pointer)
  (torque3 :pointer))

(cffi:defcfun ("ab_body_clear_forces" body-clear-forces) :int
  (b :pointer))

(cffi:defcfun ("ab_body_set_sleeping" body-set-sleeping) :int
  (b :pointer)
  (allowed :int))

(cffi:defcfun ("ab_constraint_fixed" constraint-fixed) :int
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (frame-a7 :pointer)
  (frame-b7 :pointer)
  (disable-collisions :int)
  (out :pointer))

(cffi:defcfun ("ab_constraint_spring6" constraint-spring6) :int
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (frame-a7 :pointer)
  (frame-b7 :pointer)
  (disable-collisions :int)
  (out :pointer))

(cffi:defcfun ("ab_spring6_set_limit" spring6-set-limit) :int
  (c :pointer)
  (axis :int)
  (lo :double)
  (hi :double))

(cffi:defcfun ("ab_spring6_set_spring" spring6-set-spring) :int
  (c :pointer)
  (axis :int)
  (enabled :int)
  (stiffness :double)
  (damping :double)
  (limit-if-needed :int))

(cffi:defcfun ("ab_spring6_set_equilibrium" spring6-set-equilibrium) :int
  (c :pointer)
  (axis :int)
  (value :double))

(cffi:defcfun ("ab_constraint_destroy" constraint-destroy) :int
  (c :pointer))

(cffi:defcfun ("ab_constraint_feedback" constraint-feedback) :int
  (c :pointer)
  (out12 :pointer))

(cffi:defcfun ("ab_contact_pair" contact-pair) :int
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (threshold :double)
  (out :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_contact_world" contact-world) :int
  (w :pointer)
  (a :pointer)
  (threshold :double)
  (out :pointer)
  (out-ids :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_closest_points" closest-points) :int
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (max-distance :double)
  (geometry :int)
  (out10 :pointer)
  (out-found :pointer))

(cffi:defcfun ("ab_convex_distance" convex-distance) :int
  (a :pointer)
  (pose-a7 :pointer)
  (b :pointer)
  (pose-b7 :pointer)
  (geometry :int)
  (out10 :pointer))

(cffi:defcfun ("ab_convex_sweep" convex-sweep) :int
  (w :pointer)
  (s :pointer)
  (from7 :pointer)
  (to7 :pointer)
  (skip :pointer)
  (target :pointer)
  (out7 :pointer)
  (out-id :pointer)
  (out-hit :pointer))

(cffi:defcfun ("ab_ray_test" ray-test) :int
  (w :pointer)
  (from3 :pointer)
  (to3 :pointer)
  (out7 :pointer)
  (out-id :pointer)
  (out-hit :pointer))
