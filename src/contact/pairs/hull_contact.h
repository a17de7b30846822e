// Narrow phase of hull particles (sphero-polytopes, hull_geometry.h) against hulls, spheres and
// walls.
//
// HULL-HULL and SPHERE-HULL (a sphere is a hull of one vertex). libccd's MPR (Minkowski portal
// refinement) on the two rounded support functions, s(d) = argmax_v v . d + r d / |d|, decides
// whether the bodies touch and gives a first normal n0. Along n0 each body's core vertices within
// the overlap of its extreme one form its contact feature: a vertex, an edge or a face (the face
// best aligned with n0 that holds them). Then, exactly:
//   vertex or edge against vertex or edge, and vertex against face: the closest points pA, pB of
//   the two features (the cores' closest points), n = (pA - pB) / |pA - pB|,
//   overlap r_A + r_B - |pA - pB|, point (pA + pB) / 2 + (r_B - r_A) / 2 n (the middle of the
//   overlap);
//   edge or face against face (the contact manifold): the face best aligned with n0 is the
//   reference, the other feature is clipped against its side planes, and every clipped point q
//   with a positive overlap r_A + r_B - (distance of q from the reference plane) is a contact with
//   the reference normal; at most kHullSlots of them (the deepest, then those that span the
//   largest area), each in its own sub-contact slot (slots.h) with its own spring, so that a face
//   lying on a face stands on its corners and neither rocks nor twists.
// The feature band is the overlap itself, so a corner starts to carry force at zero overlap: the
// force is continuous where a contact turns from one point into a manifold. When the cores
// themselves intersect (an overlap deeper than the rounding), MPR's own depth, normal and point
// are used (counted as `mpr_fallbacks`, as when the band holds no single feature).
//
// HULL-WALL. The core's vertex spheres against the wall by the sphere-wall kernels: exact on the
// wall's faces, where a convex core meets a plane or the inside of a cylinder at a vertex, an edge
// or a face (its corners). A hull edge crossing a panel's edge or a disk's or cylinder's rim
// between its vertices is met at the closest points of edge and rim (replacing its end spheres'
// own rim contacts); a panel's corner against a hull face is not looked for (docs/models.md).
//
// r_eff = r_A r_B / (r_A + r_B) with the rounding radii (a wall: r_A).
#pragma once

#include "contact/geom.h"
#include "contact/wall.h"
#include "shapes/hull/hull_geometry.h"

#include <cstdint>

namespace ss::pairs {

/// Sub-contact slots of a hull candidate (hull-hull and hull-wall): a face on a face or on a
/// wall stands on up to four corners.
constexpr int kHullSlots = 4;

/// A hull in the world; g == nullptr: a sphere (one vertex at its centre, r its radius).
struct PosedHull {
  const HullGeometry* g = nullptr;
  int n = 0;
  Vec3 v[kMaxHullVertices];
  Vec3 x = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  double r = 0;
};

PosedHull posed_hull(const HullGeometry& g, const Vec3& x, const Mat3& R);
PosedHull posed_sphere(const Vec3& c, double r);

struct HullContacts {
  int n = 0;
  ContactGeom c[kHullSlots];
};

struct HullStats {
  std::uint64_t tests = 0;      ///< candidates past the bounding-sphere test
  std::uint64_t warm_hits = 0;  ///< closest points from the previous step's feature pair
  std::uint64_t manifolds = 0;  ///< contacts found as a manifold (edge or face on a face)
  std::uint64_t mpr_fallbacks = 0;  ///< contacts from MPR alone (intersecting cores, no single feature)
  std::uint64_t dropped = 0;    ///< touching vertex spheres beyond kHullSlots (hull-wall)
  std::uint64_t rim_edges = 0;  ///< hull edges meeting a wall's rim between their vertices
  std::uint64_t rim_faces = 0;  ///< a panel's corner pressing into a hull face
  std::uint64_t several_features = 0;  ///< the band held no single vertex, edge or face: one contact
  HullStats& operator+=(const HullStats& o) {
    tests += o.tests;
    warm_hits += o.warm_hits;
    manifolds += o.manifolds;
    mpr_fallbacks += o.mpr_fallbacks;
    dropped += o.dropped;
    rim_edges += o.rim_edges;
    rim_faces += o.rim_faces;
    several_features += o.several_features;
    return *this;
  }
};

/// A pair of core features that holds the cores' closest points: kind 0 vertex i of A and face j
/// of B, 1 face i of A and vertex j of B, 2 edge i of A and edge j of B; -1 none. Kept from step
/// to step (a warm start), it is checked before it is used.
struct FeaturePair {
  int kind = -1, i = 0, j = 0;
};

/// A against B, n from B to A; true when they touch (out.n >= 1). warm (optional): the feature
/// pair of the previous step, tried first and updated.
bool hull_hull(const PosedHull& A, const PosedHull& B, HullContacts& out, HullStats& st,
               FeaturePair* warm = nullptr);
/// A against a wall, n from the wall to A.
bool hull_wall(const PosedHull& A, const Wall& w, HullContacts& out, HullStats& st);

}  // namespace ss::pairs

namespace ss {
pairs::HullStats hull_counters();
void reset_hull_counters();
}  // namespace ss
