/* assembly_bullet.h — the C ABI of the assembly Bullet shim.
 *
 * Every entry point returns an int status: AB_OK (0) or a negative AB_E_*
 * code; results come back through out-parameters.  On failure the message of
 * the calling thread is available from ab_last_error() until the next failing
 * call of that thread.  No C++ exception crosses this boundary.  A failing
 * call changes nothing in the world (arguments are validated first).
 *
 * Ownership: a world owns every shape, body and constraint created in it;
 * ab_world_destroy frees them all.  Shapes, bodies and constraints may be
 * destroyed earlier one by one (a shape only while no body or compound uses
 * it, a body only when no constraint links it).
 *
 * Poses are double[7] = x y z qx qy qz qw (world frame, metres).  All
 * numbers are doubles (Bullet is built with BT_USE_DOUBLE_PRECISION).  A
 * world is not thread-safe: one thread at a time per world; distinct worlds
 * may be used from distinct threads.
 *
 * Contact/closest point records are AB_POINT_DOUBLES doubles each:
 *   [0] signed distance (negative = penetration)
 *   [1..3] normal on B, pointing from B towards A (unit)
 *   [4..6] point on A (world)      [7..9] point on B (world)
 * so that pointA = pointB + distance * normal.
 */
#ifndef ASSEMBLY_BULLET_H
#define ASSEMBLY_BULLET_H

#ifdef __cplusplus
extern "C" {
#endif

#define AB_OK 0
#define AB_E_ARGUMENT -1   /* bad argument (null handle, out of range, wrong shape kind) */
#define AB_E_STATE -2      /* object in use / not in this world */
#define AB_E_BULLET -3     /* Bullet or the C++ runtime threw */
#define AB_E_MEMORY -4     /* allocation failed */

#define AB_POINT_DOUBLES 10

/* shape kinds (ab_shape_kind) */
#define AB_SHAPE_BOX 1
#define AB_SHAPE_SPHERE 2
#define AB_SHAPE_CYLINDER 3
#define AB_SHAPE_CAPSULE 4
#define AB_SHAPE_HULL 5
#define AB_SHAPE_COMPOUND 6
#define AB_SHAPE_TRIMESH 7

/* body kinds */
#define AB_BODY_STATIC 0
#define AB_BODY_KINEMATIC 1
#define AB_BODY_DYNAMIC 2

/* constraint kinds */
#define AB_CONSTRAINT_FIXED 1
#define AB_CONSTRAINT_SPRING6 2

/* geometry modes for closest points / convex distance */
#define AB_GEOMETRY_BULLET 0 /* shapes as Bullet collides them (margins included) */
#define AB_GEOMETRY_EXACT 1  /* the nominal surfaces: no outward margin, sharp boxes */

typedef struct ab_world ab_world;
typedef struct ab_shape ab_shape;
typedef struct ab_body ab_body;
typedef struct ab_constraint ab_constraint;

const char *ab_last_error(void);
int ab_version(int *out_major, int *out_minor, int *out_bullet);

/* worlds */
int ab_world_create(ab_world **out);
int ab_world_destroy(ab_world *w);
int ab_world_set_gravity(ab_world *w, double gx, double gy, double gz);
int ab_world_get_gravity(ab_world *w, double *out3);
int ab_world_step(ab_world *w, double dt, int substeps);
int ab_world_counts(ab_world *w, int *out_shapes, int *out_bodies, int *out_constraints);

/* shapes */
int ab_shape_box(ab_world *w, double hx, double hy, double hz, ab_shape **out);
int ab_shape_sphere(ab_world *w, double radius, ab_shape **out);
int ab_shape_cylinder(ab_world *w, double radius, double half_height, ab_shape **out);
int ab_shape_capsule(ab_world *w, double radius, double half_height, ab_shape **out);
int ab_shape_convex_hull(ab_world *w, const double *points, int npoints, int optimize,
                         ab_shape **out);
int ab_shape_compound(ab_world *w, ab_shape **out);
int ab_compound_add_child(ab_shape *compound, ab_shape *child, const double *pose7);
int ab_compound_child_count(ab_shape *compound, int *out);
int ab_compound_child(ab_shape *compound, int index, ab_shape **out_child, double *out_pose7);
int ab_shape_triangle_mesh(ab_world *w, const double *vertices, int nvertices,
                           const int *triangles, int ntriangles, ab_shape **out);
/* HACD: compound of convex hulls. params[6] = concavity (mesh units), compacity
   weight, volume weight, min clusters, max vertices per hull, connect distance
   (mesh units). */
int ab_shape_hacd(ab_world *w, const double *vertices, int nvertices, const int *triangles,
                  int ntriangles, const double *params6, ab_shape **out, int *out_nparts);
int ab_shape_destroy(ab_shape *s);
int ab_shape_kind(ab_shape *s, int *out);
int ab_shape_set_margin(ab_shape *s, double margin);
int ab_shape_get_margin(ab_shape *s, double *out);
/* box: half extents without margin; sphere: r; cylinder/capsule: r, half height */
int ab_shape_dimensions(ab_shape *s, double *out3);
int ab_shape_hull_point_count(ab_shape *s, int *out);
int ab_shape_hull_points(ab_shape *s, double *out, int capacity, int *out_count);
int ab_shape_local_aabb(ab_shape *s, double *out6);

/* bodies */
int ab_body_create(ab_world *w, ab_shape *s, int kind, double mass, const double *pose7,
                   ab_body **out, int *out_id);
int ab_body_destroy(ab_body *b);
int ab_body_id(ab_body *b, int *out);
int ab_body_set_pose(ab_body *b, const double *pose7);
int ab_body_get_pose(ab_body *b, double *out7);
/* jump to pose7 with zero velocity, also for a kinematic body (whose next step
   would otherwise derive a velocity from the jump) */
int ab_body_teleport(ab_body *b, const double *pose7);
int ab_body_set_velocity(ab_body *b, const double *linear3, const double *angular3);
int ab_body_get_velocity(ab_body *b, double *out6);
int ab_body_set_material(ab_body *b, double friction, double restitution,
                         double linear_damping, double angular_damping);
int ab_body_get_material(ab_body *b, double *out4);
int ab_body_mass(ab_body *b, double *out);
int ab_body_aabb(ab_body *b, double *out6);
int ab_body_set_filter(ab_body *b, int group, int mask);
int ab_body_get_filter(ab_body *b, int *out_group, int *out_mask);
int ab_body_set_pair_collision(ab_body *a, ab_body *b, int enabled);
int ab_body_apply_force(ab_body *b, const double *force3, const double *torque3);
int ab_body_clear_forces(ab_body *b);
int ab_body_set_sleeping(ab_body *b, int allowed);
/* soft contacts: every contact point of b pushes with stiffness (N/m) times its
   penetration plus damping (N s/m) times its approach speed; stiffness <= 0 restores
   Bullet's rigid contacts */
int ab_body_set_contact_stiffness(ab_body *b, double stiffness, double damping);

/* constraints; b may be NULL (then A is tied to the fixed world) */
int ab_constraint_fixed(ab_world *w, ab_body *a, ab_body *b, const double *frame_a7,
                        const double *frame_b7, int disable_collisions, ab_constraint **out);
int ab_constraint_spring6(ab_world *w, ab_body *a, ab_body *b, const double *frame_a7,
                          const double *frame_b7, int disable_collisions, ab_constraint **out);
/* axis 0..2 linear x y z, 3..5 angular; lo > hi frees the axis, lo == hi locks it */
int ab_spring6_set_limit(ab_constraint *c, int axis, double lo, double hi);
int ab_spring6_set_spring(ab_constraint *c, int axis, int enabled, double stiffness,
                          double damping, int limit_if_needed);
/* equilibrium: value NaN = the current relative position */
int ab_spring6_set_equilibrium(ab_constraint *c, int axis, double value);
int ab_constraint_destroy(ab_constraint *c);
/* out12 = force on A, torque on A, force on B, torque on B (world frame, N, N m),
   from the last internal step */
int ab_constraint_feedback(ab_constraint *c, double *out12);

/* queries */
int ab_contact_pair(ab_world *w, ab_body *a, ab_body *b, double threshold, double *out,
                    int capacity, int *out_count);
int ab_contact_world(ab_world *w, ab_body *a, double threshold, double *out, int *out_ids,
                     int capacity, int *out_count);
int ab_closest_points(ab_world *w, ab_body *a, ab_body *b, double max_distance, int geometry,
                      double *out10, int *out_found);
/* closest points of two shapes at two poses, no world involved: convex shapes,
   compounds (child by child) and a triangle mesh against a non-mesh */
int ab_convex_distance(ab_shape *a, const double *pose_a7, ab_shape *b, const double *pose_b7,
                       int geometry, double *out10);
/* sweep a convex shape from pose to pose against the world (skip = body to ignore, may be
   NULL) or against one body (target != NULL).  out7 = fraction, point(3), normal(3). */
int ab_convex_sweep(ab_world *w, ab_shape *s, const double *from7, const double *to7,
                    ab_body *skip, ab_body *target, double *out7, int *out_id, int *out_hit);
int ab_ray_test(ab_world *w, const double *from3, const double *to3, double *out7,
                int *out_id, int *out_hit);

#ifdef __cplusplus
}
#endif
#endif
