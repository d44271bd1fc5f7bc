// world.cpp — errors, pose conversion, worlds and their lifecycle.
#include "internal.hpp"

#include <LinearMath/btScalar.h>

static thread_local std::string last_error;

void ab_set_error(const std::string &msg) { last_error = msg; }

void ab_fail(int code, const std::string &msg) { throw ab_failure{code, msg}; }

void need_pose(const double *p, const char *what) {
  if (!p) ab_fail(AB_E_ARGUMENT, std::string("null ") + what);
  for (int i = 0; i < 7; ++i)
    if (!std::isfinite(p[i])) ab_fail(AB_E_ARGUMENT, std::string("non-finite ") + what);
  double n2 = p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6];
  if (n2 < 1e-12) ab_fail(AB_E_ARGUMENT, std::string("zero quaternion in ") + what);
}

void need_world(ab_world *w) { need(w && w->dyn, "null or destroyed world"); }
void need_shape(ab_shape *s) { need(s && s->shape && s->world, "null or destroyed shape"); }
void need_body(ab_body *b) { need(b && b->body && b->world, "null or destroyed body"); }

btTransform pose_to_transform(const double *p) {
  btQuaternion q(p[3], p[4], p[5], p[6]);
  q.normalize();
  return btTransform(q, btVector3(p[0], p[1], p[2]));
}

void transform_to_pose(const btTransform &t, double *out) {
  const btVector3 &o = t.getOrigin();
  btQuaternion q = t.getRotation();
  out[0] = o.x(); out[1] = o.y(); out[2] = o.z();
  out[3] = q.x(); out[4] = q.y(); out[5] = q.z(); out[6] = q.w();
}

extern "C" {

const char *ab_last_error(void) { return last_error.c_str(); }

int ab_version(int *out_major, int *out_minor, int *out_bullet) {
  AB_GUARD({
    need(out_major && out_minor && out_bullet, "null out-parameter");
    *out_major = 1;
    *out_minor = 0;
    *out_bullet = btGetVersion();
  })
}

int ab_world_create(ab_world **out) {
  AB_GUARD({
    need(out != nullptr, "null out-parameter");
    ab_world *w = new ab_world();
    try {
      // Small initial pools: Bullet's defaults (4096 manifolds and algorithms)
      // make a world cost about half a millisecond to create and destroy,
      // and the belief layer copies worlds often.  Pools fall back to the
      // heap when exhausted, so this only changes where memory comes from.
      btDefaultCollisionConstructionInfo info;
      info.m_defaultMaxPersistentManifoldPoolSize = 128;
      info.m_defaultMaxCollisionAlgorithmPoolSize = 128;
      w->config = new btDefaultCollisionConfiguration(info);
      w->dispatcher = new btCollisionDispatcher(w->config);
      w->broadphase = new btDbvtBroadphase();
      w->solver = new btSequentialImpulseConstraintSolver();
      w->dyn = new btDiscreteDynamicsWorld(w->dispatcher, w->broadphase, w->solver, w->config);
    } catch (...) {
      delete w->dyn; delete w->solver; delete w->broadphase;
      delete w->dispatcher; delete w->config; delete w;
      throw;
    }
    w->dyn->setGravity(btVector3(0, 0, -9.81));
    *out = w;
  })
}

int ab_world_destroy(ab_world *w) {
  AB_GUARD({
    need_world(w);
    for (ab_constraint *c : w->constraints) {
      w->dyn->removeConstraint(c->c);
      delete c->c;
      delete c;
    }
    w->constraints.clear();
    for (ab_body *b : w->bodies) {
      w->dyn->removeRigidBody(b->body);
      delete b->body;
      delete b;
    }
    w->bodies.clear();
    for (ab_shape *s : w->shapes) {
      delete s->shape;  // compounds do not delete their children
      delete s->mesh_array;
      delete s;
    }
    w->shapes.clear();
    delete w->dyn; delete w->solver; delete w->broadphase;
    delete w->dispatcher; delete w->config;
    w->dyn = nullptr;
    delete w;
  })
}

int ab_world_set_gravity(ab_world *w, double gx, double gy, double gz) {
  AB_GUARD({
    need_world(w);
    need_finite(gx, "gravity"); need_finite(gy, "gravity"); need_finite(gz, "gravity");
    w->dyn->setGravity(btVector3(gx, gy, gz));
    // bodies keep the gravity they were created with; update them
    for (ab_body *b : w->bodies)
      if (b->kind == AB_BODY_DYNAMIC) b->body->setGravity(btVector3(gx, gy, gz));
  })
}

int ab_world_get_gravity(ab_world *w, double *out3) {
  AB_GUARD({
    need_world(w);
    need(out3 != nullptr, "null out-parameter");
    btVector3 g = w->dyn->getGravity();
    out3[0] = g.x(); out3[1] = g.y(); out3[2] = g.z();
  })
}

int ab_world_step(ab_world *w, double dt, int substeps) {
  AB_GUARD({
    need_world(w);
    need_finite(dt, "time step");
    need(dt > 0, "time step must be positive");
    need(substeps >= 1 && substeps <= 100000, "substeps must be in 1..100000");
    double h = dt / substeps;
    // maxSubSteps = 0: exactly one internal step of length h per call, no
    // accumulator, so the number of internal steps is deterministic.
    for (int i = 0; i < substeps; ++i) w->dyn->stepSimulation(h, 0, h);
  })
}

int ab_world_counts(ab_world *w, int *out_shapes, int *out_bodies, int *out_constraints) {
  AB_GUARD({
    need_world(w);
    need(out_shapes && out_bodies && out_constraints, "null out-parameter");
    *out_shapes = (int)w->shapes.size();
    *out_bodies = (int)w->bodies.size();
    *out_constraints = (int)w->constraints.size();
  })
}

}  // extern "C"
