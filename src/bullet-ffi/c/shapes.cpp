// shapes.cpp — primitive, hull, compound and triangle-mesh shapes; margins.
#include "internal.hpp"

static ab_shape *register_shape(ab_world *w, btCollisionShape *shape, int kind) {
  ab_shape *s = nullptr;
  try {
    s = new ab_shape();
    s->world = w;
    s->shape = shape;
    s->kind = kind;
    shape->setUserPointer(s);
    w->shapes.insert(s);
  } catch (...) {
    delete s;
    delete shape;
    throw;
  }
  return s;
}

static void need_positive(double v, const char *what) {
  need_finite(v, what);
  if (!(v > 0)) ab_fail(AB_E_ARGUMENT, std::string(what) + " must be positive");
}

static void need_points(const double *p, int n, const char *what) {
  need(p != nullptr, "null point array");
  for (long i = 0; i < 3L * n; ++i) need_finite(p[i], what);
}

btConvexHullShape *ab_make_hull(const double *points, int npoints, bool optimize) {
  btConvexHullShape *hull = new btConvexHullShape(points, npoints, 3 * sizeof(double));
  if (optimize && npoints > 4) {
    try {
      hull->optimizeConvexHull();
    } catch (...) {
      delete hull;
      throw;
    }
  }
  hull->recalcLocalAabb();
  return hull;
}

static bool compound_contains(ab_shape *root, ab_shape *target) {
  if (root == target) return true;
  for (ab_shape *c : root->children)
    if (compound_contains(c, target)) return true;
  return false;
}

ab_shape *ab_register_hull(ab_world *w, btConvexHullShape *hull) {
  return register_shape(w, hull, AB_SHAPE_HULL);
}

extern "C" {

int ab_shape_box(ab_world *w, double hx, double hy, double hz, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need_positive(hx, "half extent"); need_positive(hy, "half extent");
    need_positive(hz, "half extent");
    btBoxShape *box = new btBoxShape(btVector3(hx, hy, hz));
    // Bullet's safe margin: min(0.04, a tenth of the smallest half extent),
    // recomputed in double (Bullet multiplies by 0.1f).
    double m = std::min(0.04, std::min(hx, std::min(hy, hz)) * 0.1);
    box->setMargin(m);
    *out = register_shape(w, box, AB_SHAPE_BOX);
  })
}

int ab_shape_sphere(ab_world *w, double radius, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need_positive(radius, "radius");
    *out = register_shape(w, new btSphereShape(radius), AB_SHAPE_SPHERE);
  })
}

int ab_shape_cylinder(ab_world *w, double radius, double half_height, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need_positive(radius, "radius"); need_positive(half_height, "half height");
    btCylinderShapeZ *cyl = new btCylinderShapeZ(btVector3(radius, radius, half_height));
    double m = std::min(0.04, std::min(radius, half_height) * 0.1);
    cyl->setMargin(m);
    *out = register_shape(w, cyl, AB_SHAPE_CYLINDER);
  })
}

int ab_shape_capsule(ab_world *w, double radius, double half_height, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need_positive(radius, "radius"); need_positive(half_height, "half height");
    *out = register_shape(w, new btCapsuleShapeZ(radius, 2 * half_height), AB_SHAPE_CAPSULE);
  })
}

int ab_shape_convex_hull(ab_world *w, const double *points, int npoints, int optimize,
                         ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need(npoints >= 1, "a convex hull needs at least one point");
    need_points(points, npoints, "hull point");
    *out = register_shape(w, ab_make_hull(points, npoints, optimize != 0), AB_SHAPE_HULL);
  })
}

int ab_shape_compound(ab_world *w, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    *out = register_shape(w, new btCompoundShape(true), AB_SHAPE_COMPOUND);
  })
}

int ab_compound_add_child(ab_shape *compound, ab_shape *child, const double *pose7) {
  AB_GUARD({
    need_shape(compound); need_shape(child);
    need(compound->kind == AB_SHAPE_COMPOUND, "not a compound shape");
    need(compound->world == child->world, "child shape belongs to another world");
    need(!compound_contains(child, compound), "adding this child would make a cycle");
    need_pose(pose7, "child pose");
    compound->children.reserve(compound->children.size() + 1);
    static_cast<btCompoundShape *>(compound->shape)
        ->addChildShape(pose_to_transform(pose7), child->shape);
    compound->children.push_back(child);
    child->users++;
  })
}

int ab_compound_child_count(ab_shape *compound, int *out) {
  AB_GUARD({
    need_shape(compound); need(out != nullptr, "null out-parameter");
    need(compound->kind == AB_SHAPE_COMPOUND, "not a compound shape");
    *out = (int)compound->children.size();
  })
}

int ab_compound_child(ab_shape *compound, int index, ab_shape **out_child, double *out_pose7) {
  AB_GUARD({
    need_shape(compound); need(out_child && out_pose7, "null out-parameter");
    need(compound->kind == AB_SHAPE_COMPOUND, "not a compound shape");
    need(index >= 0 && index < (int)compound->children.size(), "child index out of range");
    btCompoundShape *cs = static_cast<btCompoundShape *>(compound->shape);
    *out_child = compound->children[index];
    transform_to_pose(cs->getChildTransform(index), out_pose7);
  })
}

int ab_shape_triangle_mesh(ab_world *w, const double *vertices, int nvertices,
                           const int *triangles, int ntriangles, ab_shape **out) {
  AB_GUARD({
    need_world(w); need(out != nullptr, "null out-parameter");
    need(nvertices >= 3 && ntriangles >= 1, "a triangle mesh needs 3 vertices and a triangle");
    need_points(vertices, nvertices, "mesh vertex");
    need(triangles != nullptr, "null triangle array");
    for (long i = 0; i < 3L * ntriangles; ++i)
      need(triangles[i] >= 0 && triangles[i] < nvertices, "triangle index out of range");
    ab_shape *s = new ab_shape();
    try {
      s->mesh_vertices.assign(vertices, vertices + 3L * nvertices);
      s->mesh_indices.assign(triangles, triangles + 3L * ntriangles);
      btIndexedMesh m;
      m.m_numTriangles = ntriangles;
      m.m_triangleIndexBase = reinterpret_cast<const unsigned char *>(s->mesh_indices.data());
      m.m_triangleIndexStride = 3 * sizeof(int);
      m.m_numVertices = nvertices;
      m.m_vertexBase = reinterpret_cast<const unsigned char *>(s->mesh_vertices.data());
      m.m_vertexStride = 3 * sizeof(double);
      m.m_indexType = PHY_INTEGER;
      m.m_vertexType = PHY_DOUBLE;
      s->mesh_array = new btTriangleIndexVertexArray();
      s->mesh_array->addIndexedMesh(m, PHY_INTEGER);
      s->shape = new btBvhTriangleMeshShape(s->mesh_array, true, true);
      s->world = w;
      s->kind = AB_SHAPE_TRIMESH;
      s->shape->setUserPointer(s);
      w->shapes.insert(s);
    } catch (...) {
      delete s->shape;
      delete s->mesh_array;
      delete s;
      throw;
    }
    *out = s;
  })
}

int ab_shape_destroy(ab_shape *s) {
  AB_GUARD({
    need_shape(s);
    if (s->users > 0) ab_fail(AB_E_STATE, "shape is still used by a body or a compound");
    for (ab_shape *c : s->children) c->users--;
    s->world->shapes.erase(s);
    delete s->shape;
    delete s->mesh_array;
    s->shape = nullptr;
    s->world = nullptr;
    delete s;
  })
}

int ab_shape_kind(ab_shape *s, int *out) {
  AB_GUARD({
    need_shape(s); need(out != nullptr, "null out-parameter");
    *out = s->kind;
  })
}

static void set_margin_rec(ab_shape *s, double margin) {
  s->shape->setMargin(margin);
  for (ab_shape *c : s->children) set_margin_rec(c, margin);
  // hulls cache their local AABB (margin included): refresh it, and the
  // compound's per-child bounding volumes after it
  if (s->kind == AB_SHAPE_HULL) static_cast<btConvexHullShape *>(s->shape)->recalcLocalAabb();
  if (s->kind == AB_SHAPE_COMPOUND) {
    btCompoundShape *cs = static_cast<btCompoundShape *>(s->shape);
    for (int i = 0; i < cs->getNumChildShapes(); ++i)
      cs->updateChildTransform(i, cs->getChildTransform(i), false);
    cs->recalculateLocalAabb();
  }
}

int ab_shape_set_margin(ab_shape *s, double margin) {
  AB_GUARD({
    need_shape(s);
    need_finite(margin, "margin");
    need(margin >= 0, "margin must not be negative");
    if (s->kind == AB_SHAPE_BOX) {
      btVector3 h = static_cast<btBoxShape *>(s->shape)->getHalfExtentsWithMargin();
      need(margin <= std::min(h.x(), std::min(h.y(), h.z())), "margin exceeds a half extent");
    } else if (s->kind == AB_SHAPE_CYLINDER) {
      btVector3 h = static_cast<btCylinderShape *>(s->shape)->getHalfExtentsWithMargin();
      need(margin <= std::min(h.x(), h.z()), "margin exceeds radius or half height");
    }
    // a sphere's or capsule's margin is its radius: Bullet ignores the setting
    if (s->kind == AB_SHAPE_SPHERE || s->kind == AB_SHAPE_CAPSULE) return AB_OK;
    set_margin_rec(s, margin);
    s->world->dyn->updateAabbs();  // bodies using the shape
  })
}

int ab_shape_get_margin(ab_shape *s, double *out) {
  AB_GUARD({
    need_shape(s); need(out != nullptr, "null out-parameter");
    *out = s->shape->getMargin();
  })
}

int ab_shape_dimensions(ab_shape *s, double *out3) {
  AB_GUARD({
    need_shape(s); need(out3 != nullptr, "null out-parameter");
    out3[0] = out3[1] = out3[2] = 0;
    switch (s->kind) {
      case AB_SHAPE_BOX: {
        btVector3 h = static_cast<btBoxShape *>(s->shape)->getHalfExtentsWithMargin();
        out3[0] = h.x(); out3[1] = h.y(); out3[2] = h.z();
        break;
      }
      case AB_SHAPE_SPHERE:
        out3[0] = static_cast<btSphereShape *>(s->shape)->getRadius();
        break;
      case AB_SHAPE_CYLINDER: {
        btCylinderShape *c = static_cast<btCylinderShape *>(s->shape);
        out3[0] = c->getRadius();
        out3[1] = c->getHalfExtentsWithMargin().z();
        break;
      }
      case AB_SHAPE_CAPSULE: {
        btCapsuleShape *c = static_cast<btCapsuleShape *>(s->shape);
        out3[0] = c->getRadius();
        out3[1] = c->getHalfHeight();
        break;
      }
      default:
        ab_fail(AB_E_ARGUMENT, "shape has no primitive dimensions");
    }
  })
}

int ab_shape_hull_point_count(ab_shape *s, int *out) {
  AB_GUARD({
    need_shape(s); need(out != nullptr, "null out-parameter");
    need(s->kind == AB_SHAPE_HULL, "not a convex hull shape");
    *out = static_cast<btConvexHullShape *>(s->shape)->getNumPoints();
  })
}

int ab_shape_hull_points(ab_shape *s, double *out, int capacity, int *out_count) {
  AB_GUARD({
    need_shape(s); need(out_count != nullptr, "null out-parameter");
    need(s->kind == AB_SHAPE_HULL, "not a convex hull shape");
    btConvexHullShape *h = static_cast<btConvexHullShape *>(s->shape);
    int n = h->getNumPoints();
    *out_count = n;
    need(out != nullptr || capacity == 0, "null point buffer");
    const btVector3 *p = h->getUnscaledPoints();
    for (int i = 0; i < n && i < capacity; ++i) {
      out[3 * i] = p[i].x(); out[3 * i + 1] = p[i].y(); out[3 * i + 2] = p[i].z();
    }
  })
}

int ab_shape_local_aabb(ab_shape *s, double *out6) {
  AB_GUARD({
    need_shape(s); need(out6 != nullptr, "null out-parameter");
    btVector3 lo, hi;
    s->shape->getAabb(btTransform::getIdentity(), lo, hi);
    out6[0] = lo.x(); out6[1] = lo.y(); out6[2] = lo.z();
    out6[3] = hi.x(); out6[4] = hi.y(); out6[5] = hi.z();
  })
}

}  // extern "C"
