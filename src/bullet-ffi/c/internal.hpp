// internal.hpp — shared by the shim's translation units; not part of the C ABI.
#ifndef ASSEMBLY_BULLET_INTERNAL_HPP
#define ASSEMBLY_BULLET_INTERNAL_HPP

#include "assembly_bullet.h"

#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <new>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <vector>

struct ab_world {
  btDefaultCollisionConfiguration *config = nullptr;
  btCollisionDispatcher *dispatcher = nullptr;
  btDbvtBroadphase *broadphase = nullptr;
  btSequentialImpulseConstraintSolver *solver = nullptr;
  btDiscreteDynamicsWorld *dyn = nullptr;
  std::unordered_set<ab_shape *> shapes;
  std::unordered_set<ab_body *> bodies;
  std::unordered_set<ab_constraint *> constraints;
  int next_body_id = 1;
};

struct ab_shape {
  ab_world *world = nullptr;
  btCollisionShape *shape = nullptr;
  int kind = 0;
  int users = 0;                      // bodies and compounds holding it
  std::vector<ab_shape *> children;   // compound children (each has users+1)
  std::vector<double> mesh_vertices;  // triangle mesh storage (Bullet keeps pointers)
  std::vector<int> mesh_indices;
  btTriangleIndexVertexArray *mesh_array = nullptr;
};

struct ab_body {
  ab_world *world = nullptr;
  btRigidBody *body = nullptr;
  ab_shape *shape = nullptr;
  int id = 0;
  int kind = 0;
  int group = 0, mask = 0;
  std::vector<ab_constraint *> constraints;
  std::vector<ab_body *> ignored;  // pairs with collision disabled
};

struct ab_constraint {
  ab_world *world = nullptr;
  btTypedConstraint *c = nullptr;
  ab_body *a = nullptr;
  ab_body *b = nullptr;
  int kind = 0;
  btJointFeedback feedback;
};

// A failed validation: becomes a status code and the thread's last error.
struct ab_failure {
  int code;
  std::string message;
};

void ab_set_error(const std::string &msg);
[[noreturn]] void ab_fail(int code, const std::string &msg);

// Every entry point body runs inside AB_GUARD so no exception escapes.
#define AB_GUARD(...)                                              \
  try {                                                             \
    __VA_ARGS__;                                                    \
    return AB_OK;                                                   \
  } catch (const ab_failure &f) {                                   \
    ab_set_error(f.message);                                        \
    return f.code;                                                  \
  } catch (const std::bad_alloc &) {                                \
    ab_set_error("out of memory");                                  \
    return AB_E_MEMORY;                                             \
  } catch (const std::exception &e) {                               \
    ab_set_error(std::string("C++ exception: ") + e.what());        \
    return AB_E_BULLET;                                             \
  } catch (...) {                                                   \
    ab_set_error("unknown C++ exception");                          \
    return AB_E_BULLET;                                             \
  }

inline void need(bool ok, const char *msg) {
  if (!ok) ab_fail(AB_E_ARGUMENT, msg);
}
inline void need_finite(double v, const char *what) {
  if (!std::isfinite(v)) ab_fail(AB_E_ARGUMENT, std::string("non-finite ") + what);
}
void need_pose(const double *p, const char *what);  // finite, quaternion non-zero
void need_world(ab_world *w);
void need_shape(ab_shape *s);
void need_body(ab_body *b);

btTransform pose_to_transform(const double *p);
void transform_to_pose(const btTransform &t, double *out);

// Queries shared between units.
int ab_internal_closest(const btCollisionShape *a, const btTransform &ta,
                        const btCollisionShape *b, const btTransform &tb, int geometry,
                        double max_distance, double *out10);

#endif
