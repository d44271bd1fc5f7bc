;;;; One DEFCFUN per C function of c/assembly_bullet.h (same order).
;;;;
;;;; Every function returns the C status (0 = ok, negative = failure; the
;;;; message is then LAST-ERROR, per thread).  Pointers are unchecked: call
;;;; these only through ASSEMBLY.BULLET, which keeps handles valid, rejects
;;;; non-finite numbers and masks float traps.

(in-package #:assembly.%bullet)

(defconstant +ok+ 0 "Status of a successful shim call.")
(defconstant +e-argument+ -1 "Status: a bad argument (null handle, out of range, wrong shape kind).")
(defconstant +e-state+ -2 "Status: the object is in use or belongs to another world.")
(defconstant +e-bullet+ -3 "Status: Bullet or the C++ runtime threw.")
(defconstant +e-memory+ -4 "Status: an allocation failed.")
(defconstant +point-doubles+ 10 "Doubles per contact point record: distance, normal(3), point on A(3), point on B(3).")
(defconstant +shape-box+ 1 "Shape kind code of a box.")
(defconstant +shape-sphere+ 2 "Shape kind code of a sphere.")
(defconstant +shape-cylinder+ 3 "Shape kind code of a z cylinder.")
(defconstant +shape-capsule+ 4 "Shape kind code of a z capsule.")
(defconstant +shape-hull+ 5 "Shape kind code of a convex hull.")
(defconstant +shape-compound+ 6 "Shape kind code of a compound.")
(defconstant +shape-trimesh+ 7 "Shape kind code of a static triangle mesh.")
(defconstant +body-static+ 0 "Body kind code: static.")
(defconstant +body-kinematic+ 1 "Body kind code: kinematic.")
(defconstant +body-dynamic+ 2 "Body kind code: dynamic.")
(defconstant +geometry-bullet+ 0 "Geometry mode: shapes as Bullet collides them (margins included).")
(defconstant +geometry-exact+ 1 "Geometry mode: nominal surfaces (no outward margin, sharp boxes and cylinders).")

(cffi:defcfun ("ab_last_error" last-error) :string
  "The message of the last failing call of this thread (a string).")

(cffi:defcfun ("ab_version" version) :int
  "Writes the shim major and minor version and btGetVersion() to the three int cells."
  (out-major :pointer)
  (out-minor :pointer)
  (out-bullet :pointer))

(cffi:defcfun ("ab_world_create" world-create) :int
  "Raw ab_world_create (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (out :pointer))

(cffi:defcfun ("ab_world_destroy" world-destroy) :int
  "Raw ab_world_destroy (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer))

(cffi:defcfun ("ab_world_set_gravity" world-set-gravity) :int
  "Raw ab_world_set_gravity (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (gx :double)
  (gy :double)
  (gz :double))

(cffi:defcfun ("ab_world_get_gravity" world-get-gravity) :int
  "Raw ab_world_get_gravity (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (out3 :pointer))

(cffi:defcfun ("ab_world_step" world-step) :int
  "Raw ab_world_step (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (dt :double)
  (substeps :int))

(cffi:defcfun ("ab_world_counts" world-counts) :int
  "Raw ab_world_counts (c/assembly_bullet.h; worlds).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (out-shapes :pointer)
  (out-bodies :pointer)
  (out-constraints :pointer))

(cffi:defcfun ("ab_shape_box" shape-box) :int
  "Raw ab_shape_box (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (hx :double)
  (hy :double)
  (hz :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_sphere" shape-sphere) :int
  "Raw ab_shape_sphere (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (radius :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_cylinder" shape-cylinder) :int
  "Raw ab_shape_cylinder (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (radius :double)
  (half-height :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_capsule" shape-capsule) :int
  "Raw ab_shape_capsule (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (radius :double)
  (half-height :double)
  (out :pointer))

(cffi:defcfun ("ab_shape_convex_hull" shape-convex-hull) :int
  "Raw ab_shape_convex_hull (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (points :pointer)
  (npoints :int)
  (optimize :int)
  (out :pointer))

(cffi:defcfun ("ab_shape_compound" shape-compound) :int
  "Raw ab_shape_compound (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (out :pointer))

(cffi:defcfun ("ab_compound_add_child" compound-add-child) :int
  "Raw ab_compound_add_child (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (compound :pointer)
  (child :pointer)
  (pose7 :pointer))

(cffi:defcfun ("ab_compound_child_count" compound-child-count) :int
  "Raw ab_compound_child_count (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (compound :pointer)
  (out :pointer))

(cffi:defcfun ("ab_compound_child" compound-child) :int
  "Raw ab_compound_child (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (compound :pointer)
  (index :int)
  (out-child :pointer)
  (out-pose7 :pointer))

(cffi:defcfun ("ab_shape_triangle_mesh" shape-triangle-mesh) :int
  "Raw ab_shape_triangle_mesh (c/assembly_bullet.h; shapes).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (vertices :pointer)
  (nvertices :int)
  (triangles :pointer)
  (ntriangles :int)
  (out :pointer))

(cffi:defcfun ("ab_shape_hacd" shape-hacd) :int
  "Raw ab_shape_hacd (c/assembly_bullet.h; HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity weight, volume weight, min clusters, max vertices per hull, connect distance (mesh units)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (vertices :pointer)
  (nvertices :int)
  (triangles :pointer)
  (ntriangles :int)
  (params6 :pointer)
  (out :pointer)
  (out-nparts :pointer))

(cffi:defcfun ("ab_shape_destroy" shape-destroy) :int
  "Raw ab_shape_destroy (c/assembly_bullet.h; HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity weight, volume weight, min clusters, max vertices per hull, connect distance (mesh units)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer))

(cffi:defcfun ("ab_shape_kind" shape-kind) :int
  "Raw ab_shape_kind (c/assembly_bullet.h; HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity weight, volume weight, min clusters, max vertices per hull, connect distance (mesh units)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_set_margin" shape-set-margin) :int
  "Raw ab_shape_set_margin (c/assembly_bullet.h; HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity weight, volume weight, min clusters, max vertices per hull, connect distance (mesh units)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (margin :double))

(cffi:defcfun ("ab_shape_get_margin" shape-get-margin) :int
  "Raw ab_shape_get_margin (c/assembly_bullet.h; HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity weight, volume weight, min clusters, max vertices per hull, connect distance (mesh units)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_dimensions" shape-dimensions) :int
  "Raw ab_shape_dimensions (c/assembly_bullet.h; box: half extents without margin; sphere: r; cylinder/capsule: r, half height).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out3 :pointer))

(cffi:defcfun ("ab_shape_hull_point_count" shape-hull-point-count) :int
  "Raw ab_shape_hull_point_count (c/assembly_bullet.h; box: half extents without margin; sphere: r; cylinder/capsule: r, half height).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out :pointer))

(cffi:defcfun ("ab_shape_hull_points" shape-hull-points) :int
  "Raw ab_shape_hull_points (c/assembly_bullet.h; box: half extents without margin; sphere: r; cylinder/capsule: r, half height).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_shape_local_aabb" shape-local-aabb) :int
  "Raw ab_shape_local_aabb (c/assembly_bullet.h; box: half extents without margin; sphere: r; cylinder/capsule: r, half height).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (s :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_create" body-create) :int
  "Raw ab_body_create (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (s :pointer)
  (kind :int)
  (mass :double)
  (pose7 :pointer)
  (out :pointer)
  (out-id :pointer))

(cffi:defcfun ("ab_body_destroy" body-destroy) :int
  "Raw ab_body_destroy (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer))

(cffi:defcfun ("ab_body_id" body-id) :int
  "Raw ab_body_id (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out :pointer))

(cffi:defcfun ("ab_body_set_pose" body-set-pose) :int
  "Raw ab_body_set_pose (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (pose7 :pointer))

(cffi:defcfun ("ab_body_get_pose" body-get-pose) :int
  "Raw ab_body_get_pose (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out7 :pointer))

(cffi:defcfun ("ab_body_teleport" body-teleport) :int
  "Raw ab_body_teleport (c/assembly_bullet.h; jump to a pose with zero velocity, kinematic bodies too).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (pose7 :pointer))

(cffi:defcfun ("ab_body_set_velocity" body-set-velocity) :int
  "Raw ab_body_set_velocity (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (linear3 :pointer)
  (angular3 :pointer))

(cffi:defcfun ("ab_body_get_velocity" body-get-velocity) :int
  "Raw ab_body_get_velocity (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_set_material" body-set-material) :int
  "Raw ab_body_set_material (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (friction :double)
  (restitution :double)
  (linear-damping :double)
  (angular-damping :double))

(cffi:defcfun ("ab_body_get_material" body-get-material) :int
  "Raw ab_body_get_material (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out4 :pointer))

(cffi:defcfun ("ab_body_mass" body-mass) :int
  "Raw ab_body_mass (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out :pointer))

(cffi:defcfun ("ab_body_aabb" body-aabb) :int
  "Raw ab_body_aabb (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out6 :pointer))

(cffi:defcfun ("ab_body_set_filter" body-set-filter) :int
  "Raw ab_body_set_filter (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (group :int)
  (mask :int))

(cffi:defcfun ("ab_body_get_filter" body-get-filter) :int
  "Raw ab_body_get_filter (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (out-group :pointer)
  (out-mask :pointer))

(cffi:defcfun ("ab_body_set_pair_collision" body-set-pair-collision) :int
  "Raw ab_body_set_pair_collision (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (a :pointer)
  (b :pointer)
  (enabled :int))

(cffi:defcfun ("ab_body_apply_force" body-apply-force) :int
  "Raw ab_body_apply_force (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (force3 :pointer)
  (torque3 :pointer))

(cffi:defcfun ("ab_body_clear_forces" body-clear-forces) :int
  "Raw ab_body_clear_forces (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer))

(cffi:defcfun ("ab_body_set_sleeping" body-set-sleeping) :int
  "Raw ab_body_set_sleeping (c/assembly_bullet.h; bodies).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (allowed :int))

(cffi:defcfun ("ab_body_set_contact_stiffness" body-set-contact-stiffness) :int
  "Raw ab_body_set_contact_stiffness (c/assembly_bullet.h; soft contacts, stiffness <= 0 restores rigid contacts).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (b :pointer)
  (stiffness :double)
  (damping :double))

(cffi:defcfun ("ab_constraint_fixed" constraint-fixed) :int
  "Raw ab_constraint_fixed (c/assembly_bullet.h; constraints; b may be NULL (then A is tied to the fixed world)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (frame-a7 :pointer)
  (frame-b7 :pointer)
  (disable-collisions :int)
  (out :pointer))

(cffi:defcfun ("ab_constraint_spring6" constraint-spring6) :int
  "Raw ab_constraint_spring6 (c/assembly_bullet.h; constraints; b may be NULL (then A is tied to the fixed world)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (frame-a7 :pointer)
  (frame-b7 :pointer)
  (disable-collisions :int)
  (out :pointer))

(cffi:defcfun ("ab_spring6_set_limit" spring6-set-limit) :int
  "Raw ab_spring6_set_limit (c/assembly_bullet.h; axis 0..2 linear x y z, 3..5 angular; lo > hi frees the axis, lo == hi locks it).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (c :pointer)
  (axis :int)
  (lo :double)
  (hi :double))

(cffi:defcfun ("ab_spring6_set_spring" spring6-set-spring) :int
  "Raw ab_spring6_set_spring (c/assembly_bullet.h; axis 0..2 linear x y z, 3..5 angular; lo > hi frees the axis, lo == hi locks it).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (c :pointer)
  (axis :int)
  (enabled :int)
  (stiffness :double)
  (damping :double)
  (limit-if-needed :int))

(cffi:defcfun ("ab_spring6_set_equilibrium" spring6-set-equilibrium) :int
  "Raw ab_spring6_set_equilibrium (c/assembly_bullet.h; equilibrium: value NaN = the current relative position).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (c :pointer)
  (axis :int)
  (value :double))

(cffi:defcfun ("ab_constraint_destroy" constraint-destroy) :int
  "Raw ab_constraint_destroy (c/assembly_bullet.h; equilibrium: value NaN = the current relative position).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (c :pointer))

(cffi:defcfun ("ab_constraint_feedback" constraint-feedback) :int
  "Raw ab_constraint_feedback (c/assembly_bullet.h; out12 = force on A, torque on A, force on B, torque on B (world frame, N, N m), from the last internal step).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (c :pointer)
  (out12 :pointer))

(cffi:defcfun ("ab_contact_pair" contact-pair) :int
  "Raw ab_contact_pair (c/assembly_bullet.h; queries).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (threshold :double)
  (out :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_contact_world" contact-world) :int
  "Raw ab_contact_world (c/assembly_bullet.h; queries).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (a :pointer)
  (threshold :double)
  (out :pointer)
  (out-ids :pointer)
  (capacity :int)
  (out-count :pointer))

(cffi:defcfun ("ab_closest_points" closest-points) :int
  "Raw ab_closest_points (c/assembly_bullet.h; queries).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (a :pointer)
  (b :pointer)
  (max-distance :double)
  (geometry :int)
  (out10 :pointer)
  (out-found :pointer))

(cffi:defcfun ("ab_convex_distance" convex-distance) :int
  "Raw ab_convex_distance (c/assembly_bullet.h; queries).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (a :pointer)
  (pose-a7 :pointer)
  (b :pointer)
  (pose-b7 :pointer)
  (geometry :int)
  (out10 :pointer))

(cffi:defcfun ("ab_convex_sweep" convex-sweep) :int
  "Raw ab_convex_sweep (c/assembly_bullet.h; sweep a convex shape from pose to pose against the world (skip = body to ignore, may be NULL) or against one body (target != NULL). out7 = fraction, point(3), normal(3)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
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
  "Raw ab_ray_test (c/assembly_bullet.h; sweep a convex shape from pose to pose against the world (skip = body to ignore, may be NULL) or against one body (target != NULL). out7 = fraction, point(3), normal(3)).  Returns the shim status: 0, or a negative code with LAST-ERROR set."
  (w :pointer)
  (from3 :pointer)
  (to3 :pointer)
  (out7 :pointer)
  (out-id :pointer)
  (out-hit :pointer))
