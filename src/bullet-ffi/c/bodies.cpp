// bodies.cpp — static, kinematic and dynamic rigid bodies.
#include "internal.hpp"

extern "C" {

int ab_body_create(ab_world *w, ab_shape *s, int kind, double mass, const double *pose7,
                   ab_body **out, int *out_id) {
  AB_GUARD({
    need_world(w); need_shape(s);
    need(out && out_id, "null out-parameter");
    need(s->world == w, "shape belongs to another world");
    need(kind == AB_BODY_STATIC || kind == AB_BODY_KINEMATIC || kind == AB_BODY_DYNAMIC,
         "unknown body kind");
    need_pose(pose7, "body pose");
    btVector3 inertia(0, 0, 0);
    if (kind == AB_BODY_DYNAMIC) {
      need_finite(mass, "mass");
      need(mass > 0, "a dynamic body needs a positive mass");
      need(s->kind != AB_SHAPE_TRIMESH, "a triangle mesh can only be static or kinematic");
      s->shape->calculateLocalInertia(mass, inertia);
    } else {
      mass = 0;
    }
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, s->shape, inertia);
    info.m_startWorldTransform = pose_to_transform(pose7);
    ab_body *b = new ab_body();
    try {
      b->body = new btRigidBody(info);
      b->world = w;
      b->shape = s;
      b->kind = kind;
      b->id = w->next_body_id++;
      b->body->setUserIndex(b->id);
      b->body->setUserPointer(b);
      if (kind == AB_BODY_KINEMATIC) {
        b->body->setCollisionFlags(b->body->getCollisionFlags() |
                                   btCollisionObject::CF_KINEMATIC_OBJECT);
      }
      // Sleeping off by default: a sleeping island is not solved, so joint
      // feedback and contacts would go stale (see ab_body_set_sleeping).
      if (kind != AB_BODY_STATIC) b->body->setActivationState(DISABLE_DEACTIVATION);
      bool fixed = kind != AB_BODY_DYNAMIC;
      b->group = fixed ? btBroadphaseProxy::StaticFilter : btBroadphaseProxy::DefaultFilter;
      b->mask = fixed ? (btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter)
                      : btBroadphaseProxy::AllFilter;
      w->bodies.insert(b);
      w->dyn->addRigidBody(b->body, b->group, b->mask);
    } catch (...) {
      w->bodies.erase(b);
      delete b->body;
      delete b;
      throw;
    }
    s->users++;
    *out = b;
    *out_id = b->id;
  })
}

int ab_body_destroy(ab_body *b) {
  AB_GUARD({
    need_body(b);
    if (!b->constraints.empty())
      ab_fail(AB_E_STATE, "body is still linked by a constraint; destroy that first");
    ab_world *w = b->world;
    for (ab_body *o : b->ignored) {
      o->body->setIgnoreCollisionCheck(b->body, false);
      auto &v = o->ignored;
      for (size_t i = 0; i < v.size(); ++i)
        if (v[i] == b) { v.erase(v.begin() + i); break; }
    }
    w->dyn->removeRigidBody(b->body);
    w->bodies.erase(b);
    b->shape->users--;
    delete b->body;
    b->body = nullptr;
    b->world = nullptr;
    delete b;
  })
}

int ab_body_id(ab_body *b, int *out) {
  AB_GUARD({
    need_body(b); need(out != nullptr, "null out-parameter");
    *out = b->id;
  })
}

int ab_body_set_pose(ab_body *b, const double *pose7) {
  AB_GUARD({
    need_body(b);
    need_pose(pose7, "body pose");
    btTransform t = pose_to_transform(pose7);
    b->body->setWorldTransform(t);
    // A kinematic body keeps its interpolation transform, so the next step
    // derives its velocity from the motion; others jump without velocity.
    if (b->kind != AB_BODY_KINEMATIC) b->body->setInterpolationWorldTransform(t);
    if (b->kind == AB_BODY_DYNAMIC) b->body->activate(true);
    b->world->dyn->updateSingleAabb(b->body);
  })
}

int ab_body_teleport(ab_body *b, const double *pose7) {
  AB_GUARD({
    need_body(b);
    need_pose(pose7, "body pose");
    btTransform t = pose_to_transform(pose7);
    btRigidBody *rb = b->body;
    rb->setWorldTransform(t);
    rb->setInterpolationWorldTransform(t);
    rb->setLinearVelocity(btVector3(0, 0, 0));
    rb->setAngularVelocity(btVector3(0, 0, 0));
    rb->setInterpolationLinearVelocity(btVector3(0, 0, 0));
    rb->setInterpolationAngularVelocity(btVector3(0, 0, 0));
    if (b->kind == AB_BODY_DYNAMIC) rb->activate(true);
    b->world->dyn->updateSingleAabb(rb);
  })
}

int ab_body_get_pose(ab_body *b, double *out7) {
  AB_GUARD({
    need_body(b); need(out7 != nullptr, "null out-parameter");
    transform_to_pose(b->body->getWorldTransform(), out7);
  })
}

int ab_body_set_velocity(ab_body *b, const double *lin, const double *ang) {
  AB_GUARD({
    need_body(b); need(lin && ang, "null velocity");
    for (int i = 0; i < 3; ++i) {
      need_finite(lin[i], "linear velocity");
      need_finite(ang[i], "angular velocity");
    }
    b->body->setLinearVelocity(btVector3(lin[0], lin[1], lin[2]));
    b->body->setAngularVelocity(btVector3(ang[0], ang[1], ang[2]));
    if (b->kind == AB_BODY_DYNAMIC) b->body->activate(true);
  })
}

int ab_body_get_velocity(ab_body *b, double *out6) {
  AB_GUARD({
    need_body(b); need(out6 != nullptr, "null out-parameter");
    const btVector3 &l = b->body->getLinearVelocity();
    const btVector3 &a = b->body->getAngularVelocity();
    out6[0] = l.x(); out6[1] = l.y(); out6[2] = l.z();
    out6[3] = a.x(); out6[4] = a.y(); out6[5] = a.z();
  })
}

int ab_body_set_material(ab_body *b, double friction, double restitution,
                         double linear_damping, double angular_damping) {
  AB_GUARD({
    need_body(b);
    need_finite(friction, "friction"); need_finite(restitution, "restitution");
    need_finite(linear_damping, "linear damping"); need_finite(angular_damping, "angular damping");
    need(friction >= 0, "friction must not be negative");
    need(restitution >= 0 && restitution <= 1, "restitution must be in [0,1]");
    need(linear_damping >= 0 && linear_damping <= 1 && angular_damping >= 0 &&
             angular_damping <= 1,
         "damping must be in [0,1]");
    b->body->setFriction(friction);
    b->body->setRestitution(restitution);
    b->body->setDamping(linear_damping, angular_damping);
  })
}

int ab_body_get_material(ab_body *b, double *out4) {
  AB_GUARD({
    need_body(b); need(out4 != nullptr, "null out-parameter");
    out4[0] = b->body->getFriction();
    out4[1] = b->body->getRestitution();
    out4[2] = b->body->getLinearDamping();
    out4[3] = b->body->getAngularDamping();
  })
}

int ab_body_mass(ab_body *b, double *out) {
  AB_GUARD({
    need_body(b); need(out != nullptr, "null out-parameter");
    double inv = b->body->getInvMass();
    *out = inv > 0 ? 1.0 / inv : 0.0;
  })
}

int ab_body_aabb(ab_body *b, double *out6) {
  AB_GUARD({
    need_body(b); need(out6 != nullptr, "null out-parameter");
    btVector3 lo, hi;
    b->body->getAabb(lo, hi);
    out6[0] = lo.x(); out6[1] = lo.y(); out6[2] = lo.z();
    out6[3] = hi.x(); out6[4] = hi.y(); out6[5] = hi.z();
  })
}

int ab_body_set_filter(ab_body *b, int group, int mask) {
  AB_GUARD({
    need_body(b);
    btDiscreteDynamicsWorld *dyn = b->world->dyn;
    dyn->removeRigidBody(b->body);
    b->group = group;
    b->mask = mask;
    dyn->addRigidBody(b->body, group, mask);
  })
}

int ab_body_get_filter(ab_body *b, int *out_group, int *out_mask) {
  AB_GUARD({
    need_body(b); need(out_group && out_mask, "null out-parameter");
    *out_group = b->group;
    *out_mask = b->mask;
  })
}

static void forget(std::vector<ab_body *> &v, ab_body *b) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] == b) { v.erase(v.begin() + i); return; }
}

int ab_body_set_pair_collision(ab_body *a, ab_body *b, int enabled) {
  AB_GUARD({
    need_body(a); need_body(b);
    need(a != b, "a body cannot be paired with itself");
    need(a->world == b->world, "bodies belong to different worlds");
    bool was_ignored = false;
    for (ab_body *o : a->ignored) was_ignored |= (o == b);
    if (enabled && was_ignored) {
      a->body->setIgnoreCollisionCheck(b->body, false);
      b->body->setIgnoreCollisionCheck(a->body, false);
      forget(a->ignored, b);
      forget(b->ignored, a);
    } else if (!enabled && !was_ignored) {
      a->ignored.reserve(a->ignored.size() + 1);
      b->ignored.reserve(b->ignored.size() + 1);
      a->body->setIgnoreCollisionCheck(b->body, true);
      b->body->setIgnoreCollisionCheck(a->body, true);
      a->ignored.push_back(b);
      b->ignored.push_back(a);
      // drop the pair's existing manifold so no stale contact is solved
      btDiscreteDynamicsWorld *dyn = a->world->dyn;
      btBroadphaseProxy *pa = a->body->getBroadphaseHandle();
      btBroadphaseProxy *pb = b->body->getBroadphaseHandle();
      if (pa && pb) {
        btOverlappingPairCache *cache = dyn->getBroadphase()->getOverlappingPairCache();
        btBroadphasePair *pair = cache->findPair(pa, pb);
        if (pair) cache->cleanOverlappingPair(*pair, dyn->getDispatcher());
      }
    }
  })
}

int ab_body_apply_force(ab_body *b, const double *f, const double *t) {
  AB_GUARD({
    need_body(b); need(f && t, "null force");
    for (int i = 0; i < 3; ++i) { need_finite(f[i], "force"); need_finite(t[i], "torque"); }
    b->body->applyCentralForce(btVector3(f[0], f[1], f[2]));
    b->body->applyTorque(btVector3(t[0], t[1], t[2]));
    b->body->activate(true);
  })
}

int ab_body_clear_forces(ab_body *b) {
  AB_GUARD({
    need_body(b);
    b->body->clearForces();
  })
}

int ab_body_set_sleeping(ab_body *b, int allowed) {
  AB_GUARD({
    need_body(b);
    if (allowed)
      b->body->forceActivationState(ACTIVE_TAG);
    else
      b->body->forceActivationState(DISABLE_DEACTIVATION);
  })
}

int ab_body_set_contact_stiffness(ab_body *b, double stiffness, double damping) {
  AB_GUARD({
    need_body(b);
    need_finite(stiffness, "contact stiffness");
    need_finite(damping, "contact damping");
    need(damping >= 0, "contact damping must not be negative");
    btRigidBody *rb = b->body;
    if (stiffness > 0) {
      rb->setContactStiffnessAndDamping(stiffness, damping);
    } else {
      rb->setCollisionFlags(rb->getCollisionFlags() &
                            ~btCollisionObject::CF_HAS_CONTACT_STIFFNESS_DAMPING);
    }
    // existing manifold points keep the old values: drop them
    btBroadphaseProxy *proxy = rb->getBroadphaseHandle();
    if (proxy) {
      btDiscreteDynamicsWorld *dyn = b->world->dyn;
      dyn->getBroadphase()->getOverlappingPairCache()->cleanProxyFromPairs(proxy,
                                                                           dyn->getDispatcher());
    }
  })
}

}  // extern "C"
