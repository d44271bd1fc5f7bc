// constraints.cpp — fixed and 6-DOF spring/damper constraints with joint feedback.
#include "internal.hpp"

#include <BulletDynamics/ConstraintSolver/btFixedConstraint.h>
#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>

static void check_pair(ab_world *w, ab_body *a, ab_body *b) {
  need_world(w);
  need_body(a);
  need(a->world == w, "body A belongs to another world");
  if (b) {
    need_body(b);
    need(b->world == w, "body B belongs to another world");
    need(a != b, "a constraint needs two distinct bodies");
  }
  need(a->kind == AB_BODY_DYNAMIC || (b && b->kind == AB_BODY_DYNAMIC),
       "a constraint needs at least one dynamic body");
}

static ab_constraint *register_constraint(ab_world *w, ab_body *a, ab_body *b,
                                          btTypedConstraint *c, int kind,
                                          int disable_collisions) {
  ab_constraint *r = nullptr;
  try {
    r = new ab_constraint();
    r->world = w; r->a = a; r->b = b; r->c = c; r->kind = kind;
    a->constraints.reserve(a->constraints.size() + 1);
    if (b) b->constraints.reserve(b->constraints.size() + 1);
    w->constraints.insert(r);
  } catch (...) {
    delete r;
    delete c;
    throw;
  }
  c->setJointFeedback(&r->feedback);
  c->enableFeedback(true);
  w->dyn->addConstraint(c, disable_collisions != 0);
  a->constraints.push_back(r);
  if (b) b->constraints.push_back(r);
  return r;
}

static void forget(std::vector<ab_constraint *> &v, ab_constraint *c) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] == c) { v.erase(v.begin() + i); return; }
}

static ab_constraint *need_spring6(ab_constraint *c) {
  need(c && c->c, "null or destroyed constraint");
  need(c->kind == AB_CONSTRAINT_SPRING6, "not a 6-DOF spring constraint");
  return c;
}

extern "C" {

int ab_constraint_fixed(ab_world *w, ab_body *a, ab_body *b, const double *fa,
                        const double *fb, int disable_collisions, ab_constraint **out) {
  AB_GUARD({
    check_pair(w, a, b);
    need(out != nullptr, "null out-parameter");
    need_pose(fa, "frame in A"); need_pose(fb, "frame in B");
    btRigidBody &rb = b ? *b->body : btTypedConstraint::getFixedBody();
    btFixedConstraint *c =
        new btFixedConstraint(*a->body, rb, pose_to_transform(fa), pose_to_transform(fb));
    *out = register_constraint(w, a, b, c, AB_CONSTRAINT_FIXED, disable_collisions);
  })
}

int ab_constraint_spring6(ab_world *w, ab_body *a, ab_body *b, const double *fa,
                          const double *fb, int disable_collisions, ab_constraint **out) {
  AB_GUARD({
    check_pair(w, a, b);
    need(out != nullptr, "null out-parameter");
    need_pose(fa, "frame in A"); need_pose(fb, "frame in B");
    btRigidBody &rb = b ? *b->body : btTypedConstraint::getFixedBody();
    btGeneric6DofSpring2Constraint *c = new btGeneric6DofSpring2Constraint(
        *a->body, rb, pose_to_transform(fa), pose_to_transform(fb));
    *out = register_constraint(w, a, b, c, AB_CONSTRAINT_SPRING6, disable_collisions);
  })
}

int ab_spring6_set_limit(ab_constraint *c, int axis, double lo, double hi) {
  AB_GUARD({
    need_spring6(c);
    need(axis >= 0 && axis < 6, "axis must be in 0..5");
    need_finite(lo, "lower limit"); need_finite(hi, "upper limit");
    static_cast<btGeneric6DofSpring2Constraint *>(c->c)->setLimit(axis, lo, hi);
  })
}

int ab_spring6_set_spring(ab_constraint *c, int axis, int enabled, double stiffness,
                          double damping, int limit_if_needed) {
  AB_GUARD({
    need_spring6(c);
    need(axis >= 0 && axis < 6, "axis must be in 0..5");
    need_finite(stiffness, "stiffness"); need_finite(damping, "damping");
    need(stiffness >= 0 && damping >= 0, "stiffness and damping must not be negative");
    btGeneric6DofSpring2Constraint *s = static_cast<btGeneric6DofSpring2Constraint *>(c->c);
    s->enableSpring(axis, enabled != 0);
    s->setStiffness(axis, stiffness, limit_if_needed != 0);
    s->setDamping(axis, damping, limit_if_needed != 0);
  })
}

int ab_spring6_set_equilibrium(ab_constraint *c, int axis, double value) {
  AB_GUARD({
    need_spring6(c);
    need(axis >= 0 && axis < 6, "axis must be in 0..5");
    btGeneric6DofSpring2Constraint *s = static_cast<btGeneric6DofSpring2Constraint *>(c->c);
    if (std::isnan(value)) {
      s->setEquilibriumPoint(axis);
    } else {
      need_finite(value, "equilibrium");
      s->setEquilibriumPoint(axis, value);
    }
  })
}

int ab_constraint_destroy(ab_constraint *c) {
  AB_GUARD({
    need(c && c->c && c->world, "null or destroyed constraint");
    ab_world *w = c->world;
    w->dyn->removeConstraint(c->c);
    forget(c->a->constraints, c);
    if (c->b) forget(c->b->constraints, c);
    w->constraints.erase(c);
    delete c->c;
    c->c = nullptr;
    c->world = nullptr;
    delete c;
  })
}

int ab_constraint_feedback(ab_constraint *c, double *out12) {
  AB_GUARD({
    need(c && c->c, "null or destroyed constraint");
    need(out12 != nullptr, "null out-parameter");
    const btJointFeedback &f = c->feedback;
    const btVector3 *v[4] = {&f.m_appliedForceBodyA, &f.m_appliedTorqueBodyA,
                             &f.m_appliedForceBodyB, &f.m_appliedTorqueBodyB};
    for (int i = 0; i < 4; ++i) {
      out12[3 * i] = v[i]->x(); out12[3 * i + 1] = v[i]->y(); out12[3 * i + 2] = v[i]->z();
    }
  })
}

}  // extern "C"
