// hacd.cpp — approximate convex decomposition (HACD from Bullet extras) into a
// compound of optimised convex hulls, each centred on its own centroid.
#include "internal.hpp"

#include <HACD/hacdHACD.h>

btConvexHullShape *ab_make_hull(const double *points, int npoints, bool optimize);
ab_shape *ab_register_hull(ab_world *w, btConvexHullShape *hull);

extern "C" {

int ab_shape_hacd(ab_world *w, const double *vertices, int nvertices, const int *triangles,
                  int ntriangles, const double *params, ab_shape **out, int *out_nparts) {
  AB_GUARD({
    need_world(w);
    need(out && out_nparts, "null out-parameter");
    need(vertices && triangles && params, "null argument");
    need(nvertices >= 4 && ntriangles >= 4, "HACD needs at least 4 vertices and 4 triangles");
    for (long i = 0; i < 3L * nvertices; ++i) need_finite(vertices[i], "mesh vertex");
    for (long i = 0; i < 3L * ntriangles; ++i)
      need(triangles[i] >= 0 && triangles[i] < nvertices, "triangle index out of range");
    for (int i = 0; i < 6; ++i) need_finite(params[i], "HACD parameter");
    need(params[3] >= 1 && params[4] >= 4, "HACD needs >= 1 cluster and >= 4 vertices per hull");

    std::vector<HACD::Vec3<HACD::Real>> pts;
    std::vector<HACD::Vec3<long>> tris;
    pts.reserve(nvertices);
    tris.reserve(ntriangles);
    for (int i = 0; i < nvertices; ++i)
      pts.emplace_back(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    for (int i = 0; i < ntriangles; ++i)
      tris.emplace_back(triangles[3 * i], triangles[3 * i + 1], triangles[3 * i + 2]);

    HACD::HACD h;
    h.SetPoints(pts.data());
    h.SetNPoints(pts.size());
    h.SetTriangles(tris.data());
    h.SetNTriangles(tris.size());
    // HACD measures concavity and distances in its normalised frame, whose
    // bounding-box diagonal is 2 * scale factor; ours are in mesh units.
    btVector3 lo(vertices[0], vertices[1], vertices[2]), hi = lo;
    for (int i = 1; i < nvertices; ++i) {
      btVector3 p(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
      lo.setMin(p);
      hi.setMax(p);
    }
    double diag = (hi - lo).length();
    need(diag > 0, "HACD needs a mesh of non-zero size");
    double to_normalised = 2.0 * h.GetScaleFactor() / diag;
    h.SetConcavity(params[0] * to_normalised);
    h.SetCompacityWeight(params[1]);
    h.SetVolumeWeight(params[2]);
    h.SetNClusters((size_t)params[3]);
    h.SetNVerticesPerCH((size_t)params[4]);
    h.SetConnectDist(params[5] * to_normalised);
    h.SetAddExtraDistPoints(false);
    h.SetAddNeighboursDistPoints(false);
    h.SetAddFacesPoints(false);
    if (!h.Compute()) ab_fail(AB_E_BULLET, "HACD decomposition failed");
    size_t n = h.GetNClusters();
    if (n == 0) ab_fail(AB_E_BULLET, "HACD produced no clusters");

    // Build every piece before touching the world, so a failure changes nothing.
    std::vector<btConvexHullShape *> hulls;
    std::vector<btVector3> centres;
    btCompoundShape *compound = nullptr;
    try {
      for (size_t c = 0; c < n; ++c) {
        size_t np = h.GetNPointsCH(c), nt = h.GetNTrianglesCH(c);
        std::vector<HACD::Vec3<HACD::Real>> cp(np);
        std::vector<HACD::Vec3<long>> ct(nt);
        if (np == 0 || !h.GetCH(c, cp.data(), ct.data())) continue;
        btVector3 centre(0, 0, 0);
        for (auto &p : cp) centre += btVector3(p.X(), p.Y(), p.Z());
        centre /= double(np);
        std::vector<double> flat;
        flat.reserve(3 * np);
        for (auto &p : cp) {
          flat.push_back(p.X() - centre.x());
          flat.push_back(p.Y() - centre.y());
          flat.push_back(p.Z() - centre.z());
        }
        hulls.push_back(nullptr);
        hulls.back() = ab_make_hull(flat.data(), (int)np, true);
        centres.push_back(centre);
      }
      if (hulls.empty()) ab_fail(AB_E_BULLET, "HACD produced only empty hulls");
      compound = new btCompoundShape(true, (int)hulls.size());
    } catch (...) {
      for (auto *hp : hulls) delete hp;
      throw;
    }
    // Registration: reserve first so the inserts cannot fail half way.
    w->shapes.reserve(w->shapes.size() + hulls.size() + 1);
    ab_shape *cs = new ab_shape();
    cs->children.reserve(hulls.size());
    cs->world = w;
    cs->shape = compound;
    cs->kind = AB_SHAPE_COMPOUND;
    compound->setUserPointer(cs);
    w->shapes.insert(cs);
    for (size_t i = 0; i < hulls.size(); ++i) {
      ab_shape *child = ab_register_hull(w, hulls[i]);
      btTransform t(btQuaternion::getIdentity(), centres[i]);
      compound->addChildShape(t, hulls[i]);
      cs->children.push_back(child);
      child->users++;
    }
    *out = cs;
    *out_nparts = (int)hulls.size();
  })
}

}  // extern "C"
