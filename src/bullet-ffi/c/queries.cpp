// queries.cpp — contact tests, closest points (GJK), convex sweeps and rays.
//
// Margins.  Bullet collides shapes inflated by their collision margin:
// boxes and cylinders keep their nominal size (the margin is taken from the
// inside, which rounds their edges with the margin as radius), spheres and
// capsules are exact (their margin is their radius), convex hulls, triangles
// and meshes grow outwards by the margin.  AB_GEOMETRY_BULLET measures those
// inflated shapes (what contact tests and dynamics see); AB_GEOMETRY_EXACT
// measures the nominal surfaces: sharp boxes and cylinders of the nominal
// size, hulls and triangles without margin.
#include "internal.hpp"

#include <BulletCollision/CollisionShapes/btTriangleShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>

namespace {

void write_point(double *o, double d, const btVector3 &n, const btVector3 &pa,
                 const btVector3 &pb) {
  o[0] = d;
  o[1] = n.x(); o[2] = n.y(); o[3] = n.z();
  o[4] = pa.x(); o[5] = pa.y(); o[6] = pa.z();
  o[7] = pb.x(); o[8] = pb.y(); o[9] = pb.z();
}

struct Best {
  bool has = false;
  double d = 0;
  btVector3 n, pa, pb;
  void offer(double dist, const btVector3 &normal, const btVector3 &a, const btVector3 &b) {
    if (!has || dist < d) { has = true; d = dist; n = normal; pa = a; pb = b; }
  }
};

struct GjkOut : btDiscreteCollisionDetectorInterface::Result {
  bool has = false;
  double d = 0;
  btVector3 n, pb;
  void setShapeIdentifiersA(int, int) override {}
  void setShapeIdentifiersB(int, int) override {}
  void addContactPoint(const btVector3 &normal, const btVector3 &point, btScalar depth) override {
    if (!has || depth < d) { has = true; d = depth; n = normal; pb = point; }
  }
};

// A convex shape as GJK should see it in the requested geometry mode.  Boxes
// and cylinders get a sharp zero-margin twin of their nominal size.
struct ConvexView {
  alignas(16) unsigned char storage[sizeof(btBoxShape) > sizeof(btCylinderShapeZ)
                                        ? sizeof(btBoxShape) : sizeof(btCylinderShapeZ)];
  btConvexShape *twin = nullptr;
  const btConvexShape *shape = nullptr;
  double margin = 0;

  ConvexView(const btConvexShape *s, int geometry) {
    shape = s;
    margin = s->getMarginNonVirtual();
    if (geometry != AB_GEOMETRY_EXACT) return;
    switch (s->getShapeType()) {
      case BOX_SHAPE_PROXYTYPE: {
        btVector3 h = static_cast<const btBoxShape *>(s)->getHalfExtentsWithMargin();
        btBoxShape *b = new (storage) btBoxShape(h);
        b->setMargin(0);
        twin = b; shape = b; margin = 0;
        break;
      }
      case CYLINDER_SHAPE_PROXYTYPE: {
        const btCylinderShape *c = static_cast<const btCylinderShape *>(s);
        if (c->getUpAxis() == 2) {
          btCylinderShapeZ *z = new (storage) btCylinderShapeZ(c->getHalfExtentsWithMargin());
          z->setMargin(0);
          twin = z; shape = z; margin = 0;
        }
        break;
      }
      case SPHERE_SHAPE_PROXYTYPE:
      case CAPSULE_SHAPE_PROXYTYPE:
        break;  // exact already: the margin is the radius
      default:
        margin = 0;  // hulls, triangles: the nominal surface is the core
    }
  }
  ~ConvexView() {
    if (twin) twin->~btConvexShape();
  }
  ConvexView(const ConvexView &) = delete;
  ConvexView &operator=(const ConvexView &) = delete;
};

void gjk(const btConvexShape *a, const btTransform &ta, const btConvexShape *b,
         const btTransform &tb, int geometry, Best &best) {
  ConvexView va(a, geometry), vb(b, geometry);
  btVoronoiSimplexSolver simplex;
  btGjkEpaPenetrationDepthSolver epa;
  btGjkPairDetector det(va.shape, vb.shape, va.shape->getShapeType(), vb.shape->getShapeType(),
                        va.margin, vb.margin, &simplex, &epa);
  btGjkPairDetector::ClosestPointInput in;
  in.m_transformA = ta;
  in.m_transformB = tb;
  in.m_maximumDistanceSquared = BT_LARGE_FLOAT;
  GjkOut out;
  det.getClosestPoints(in, out, nullptr);
  if (out.has) best.offer(out.d, out.n, out.pb + out.n * out.d, out.pb);
}

// Triangles of a concave mesh near a convex shape, each measured by GJK.
struct TriangleGjk : btTriangleCallback {
  const btConvexShape *convex;
  btTransform tc, tm;
  bool mesh_is_a;
  int geometry;
  double mesh_margin;
  Best *best;
  void processTriangle(btVector3 *v, int, int) override {
    btTriangleShape tri(v[0], v[1], v[2]);
    tri.setMargin(mesh_margin);
    if (mesh_is_a)
      gjk(&tri, tm, convex, tc, geometry, *best);
    else
      gjk(convex, tc, &tri, tm, geometry, *best);
  }
};

void closest(const btCollisionShape *a, const btTransform &ta, const btCollisionShape *b,
             const btTransform &tb, int geometry, double max_distance, Best &best) {
  if (a->isCompound()) {
    const btCompoundShape *c = static_cast<const btCompoundShape *>(a);
    for (int i = 0; i < c->getNumChildShapes(); ++i)
      closest(c->getChildShape(i), ta * c->getChildTransform(i), b, tb, geometry,
              max_distance, best);
    return;
  }
  if (b->isCompound()) {
    const btCompoundShape *c = static_cast<const btCompoundShape *>(b);
    for (int i = 0; i < c->getNumChildShapes(); ++i)
      closest(a, ta, c->getChildShape(i), tb * c->getChildTransform(i), geometry,
              max_distance, best);
    return;
  }
  if (a->isConvex() && b->isConvex()) {
    gjk(static_cast<const btConvexShape *>(a), ta, static_cast<const btConvexShape *>(b), tb,
        geometry, best);
    return;
  }
  bool a_mesh = a->isConcave();
  if (a_mesh && b->isConcave()) ab_fail(AB_E_ARGUMENT, "closest points between two meshes");
  const btConcaveShape *mesh = static_cast<const btConcaveShape *>(a_mesh ? a : b);
  const btConvexShape *cvx = static_cast<const btConvexShape *>(a_mesh ? b : a);
  const btTransform &tm = a_mesh ? ta : tb;
  const btTransform &tc = a_mesh ? tb : ta;
  // convex AABB in mesh coordinates, widened by the search distance
  btVector3 lo, hi;
  cvx->getAabb(tm.inverse() * tc, lo, hi);
  double grow = std::min(max_distance, 1e6) + mesh->getMargin();
  if (best.has) grow = std::min(grow, best.d + mesh->getMargin());
  btVector3 g(grow, grow, grow);
  TriangleGjk cb;
  cb.convex = cvx; cb.tc = tc; cb.tm = tm; cb.mesh_is_a = a_mesh; cb.geometry = geometry;
  cb.mesh_margin = mesh->getMargin();
  cb.best = &best;
  const_cast<btConcaveShape *>(mesh)->processAllTriangles(&cb, lo - g, hi + g);
}

// Collects manifold points of contactTest / contactPairTest, oriented A → B.
struct Collect : btCollisionWorld::ContactResultCallback {
  const btCollisionObject *a = nullptr;
  double *out = nullptr;
  int *ids = nullptr;
  int capacity = 0;
  int count = 0;
  bool needsCollision(btBroadphaseProxy *proxy) const override {
    const btCollisionObject *o = static_cast<const btCollisionObject *>(proxy->m_clientObject);
    return o != a && a->checkCollideWith(o);
  }
  btScalar addSingleResult(btManifoldPoint &cp, const btCollisionObjectWrapper *w0, int, int,
                           const btCollisionObjectWrapper *w1, int, int) override {
    bool swapped = w0->getCollisionObject() != a;
    const btCollisionObject *other = swapped ? w0->getCollisionObject() : w1->getCollisionObject();
    if (count < capacity) {
      btVector3 pa = swapped ? cp.m_positionWorldOnB : cp.m_positionWorldOnA;
      btVector3 pb = swapped ? cp.m_positionWorldOnA : cp.m_positionWorldOnB;
      btVector3 n = swapped ? -cp.m_normalWorldOnB : cp.m_normalWorldOnB;
      write_point(out + AB_POINT_DOUBLES * count, cp.getDistance(), n, pa, pb);
      if (ids) ids[count] = other->getUserIndex();
    }
    ++count;
    return 0;
  }
};

struct SweepCallback : btCollisionWorld::ClosestConvexResultCallback {
  const btCollisionObject *skip = nullptr;
  SweepCallback(const btVector3 &f, const btVector3 &t) : ClosestConvexResultCallback(f, t) {}
  bool needsCollision(btBroadphaseProxy *proxy) const override {
    return static_cast<const btCollisionObject *>(proxy->m_clientObject) != skip;
  }
};

}  // namespace

int ab_internal_closest(const btCollisionShape *a, const btTransform &ta,
                        const btCollisionShape *b, const btTransform &tb, int geometry,
                        double max_distance, double *out10) {
  Best best;
  closest(a, ta, b, tb, geometry, max_distance, best);
  if (!best.has || best.d > max_distance) return 0;
  write_point(out10, best.d, best.n, best.pa, best.pb);
  return 1;
}

extern "C" {

int ab_contact_pair(ab_world *w, ab_body *a, ab_body *b, double threshold, double *out,
                    int capacity, int *out_count) {
  AB_GUARD({
    need_world(w); need_body(a); need_body(b);
    need(a->world == w && b->world == w, "body belongs to another world");
    need(a != b, "contact test of a body with itself");
    need(out_count != nullptr && (out != nullptr || capacity == 0), "null out-parameter");
    need_finite(threshold, "threshold");
    need(threshold >= 0, "threshold must not be negative");
    Collect cb;
    cb.a = a->body; cb.out = out; cb.capacity = capacity;
    cb.m_closestDistanceThreshold = threshold;
    w->dyn->contactPairTest(a->body, b->body, cb);
    *out_count = cb.count;
  })
}

int ab_contact_world(ab_world *w, ab_body *a, double threshold, double *out, int *out_ids,
                     int capacity, int *out_count) {
  AB_GUARD({
    need_world(w); need_body(a);
    need(a->world == w, "body belongs to another world");
    need(out_count != nullptr && (out != nullptr || capacity == 0), "null out-parameter");
    need_finite(threshold, "threshold");
    need(threshold >= 0, "threshold must not be negative");
    Collect cb;
    cb.a = a->body; cb.out = out; cb.ids = out_ids; cb.capacity = capacity;
    cb.m_closestDistanceThreshold = threshold;
    cb.m_collisionFilterGroup = btBroadphaseProxy::AllFilter;
    cb.m_collisionFilterMask = btBroadphaseProxy::AllFilter;
    w->dyn->contactTest(a->body, cb);
    *out_count = cb.count;
  })
}

int ab_closest_points(ab_world *w, ab_body *a, ab_body *b, double max_distance, int geometry,
                      double *out10, int *out_found) {
  AB_GUARD({
    need_world(w); need_body(a); need_body(b);
    need(a->world == w && b->world == w, "body belongs to another world");
    need(a != b, "closest points of a body with itself");
    need(out10 && out_found, "null out-parameter");
    need(!std::isnan(max_distance), "NaN maximum distance");
    need(geometry == AB_GEOMETRY_BULLET || geometry == AB_GEOMETRY_EXACT, "unknown geometry mode");
    *out_found = ab_internal_closest(a->shape->shape, a->body->getWorldTransform(),
                                     b->shape->shape, b->body->getWorldTransform(), geometry,
                                     max_distance, out10);
  })
}

int ab_convex_distance(ab_shape *a, const double *pa, ab_shape *b, const double *pb,
                       int geometry, double *out10) {
  AB_GUARD({
    need_shape(a); need_shape(b);
    need(!(a->shape->isConcave() && b->shape->isConcave()),
         "no distance between two triangle meshes");
    need_pose(pa, "pose A"); need_pose(pb, "pose B");
    need(out10 != nullptr, "null out-parameter");
    need(geometry == AB_GEOMETRY_BULLET || geometry == AB_GEOMETRY_EXACT, "unknown geometry mode");
    if (!ab_internal_closest(a->shape, pose_to_transform(pa), b->shape, pose_to_transform(pb),
                             geometry, BT_LARGE_FLOAT, out10))
      ab_fail(AB_E_BULLET, "GJK found no closest points");
  })
}

int ab_convex_sweep(ab_world *w, ab_shape *s, const double *from7, const double *to7,
                    ab_body *skip, ab_body *target, double *out7, int *out_id, int *out_hit) {
  AB_GUARD({
    need_world(w); need_shape(s);
    need(s->shape->isConvex(), "a sweep needs a convex shape");
    need_pose(from7, "sweep start"); need_pose(to7, "sweep end");
    need(out7 && out_id && out_hit, "null out-parameter");
    if (skip) need_body(skip);
    if (target) { need_body(target); need(target->world == w, "target in another world"); }
    btTransform from = pose_to_transform(from7), to = pose_to_transform(to7);
    SweepCallback cb(from.getOrigin(), to.getOrigin());
    cb.skip = skip ? skip->body : nullptr;
    cb.m_collisionFilterGroup = btBroadphaseProxy::AllFilter;
    cb.m_collisionFilterMask = btBroadphaseProxy::AllFilter;
    const btConvexShape *cs = static_cast<const btConvexShape *>(s->shape);
    if (target)
      btCollisionWorld::objectQuerySingle(cs, from, to, target->body, target->shape->shape,
                                          target->body->getWorldTransform(), cb, 0);
    else
      w->dyn->convexSweepTest(cs, from, to, cb, 0);
    *out_hit = cb.hasHit() ? 1 : 0;
    *out_id = 0;
    if (cb.hasHit()) {
      out7[0] = cb.m_closestHitFraction;
      out7[1] = cb.m_hitPointWorld.x(); out7[2] = cb.m_hitPointWorld.y();
      out7[3] = cb.m_hitPointWorld.z();
      out7[4] = cb.m_hitNormalWorld.x(); out7[5] = cb.m_hitNormalWorld.y();
      out7[6] = cb.m_hitNormalWorld.z();
      *out_id = cb.m_hitCollisionObject->getUserIndex();
    }
  })
}

int ab_ray_test(ab_world *w, const double *from3, const double *to3, double *out7, int *out_id,
                int *out_hit) {
  AB_GUARD({
    need_world(w);
    need(from3 && to3 && out7 && out_id && out_hit, "null argument");
    for (int i = 0; i < 3; ++i) { need_finite(from3[i], "ray start"); need_finite(to3[i], "ray end"); }
    btVector3 f(from3[0], from3[1], from3[2]), t(to3[0], to3[1], to3[2]);
    btCollisionWorld::ClosestRayResultCallback cb(f, t);
    cb.m_collisionFilterGroup = btBroadphaseProxy::AllFilter;
    cb.m_collisionFilterMask = btBroadphaseProxy::AllFilter;
    w->dyn->rayTest(f, t, cb);
    *out_hit = cb.hasHit() ? 1 : 0;
    *out_id = 0;
    if (cb.hasHit()) {
      out7[0] = cb.m_closestHitFraction;
      out7[1] = cb.m_hitPointWorld.x(); out7[2] = cb.m_hitPointWorld.y();
      out7[3] = cb.m_hitPointWorld.z();
      out7[4] = cb.m_hitNormalWorld.x(); out7[5] = cb.m_hitNormalWorld.y();
      out7[6] = cb.m_hitNormalWorld.z();
      *out_id = cb.m_collisionObject->getUserIndex();
    }
  })
}

}  // extern "C"
