// Face planes of the convex hull of a point cloud (CGAL's convex_hull_3). This is the only file
// that includes CGAL; it is compiled into its own small library (ss_cgal_hull) so that CGAL's
// -frounding-math never reaches the hot loops.
#pragma once

#include "core/types.h"

#include <vector>

namespace ss {

struct HullPlane {
  Vec3 normal;    ///< unit, outward
  double offset;  ///< normal . x = offset on the face
};

/// Distinct face planes of the hull of `points` (coplanar triangles merged). Throws
/// ss::RuntimeError when the points do not span a solid (fewer than 4, or coplanar).
std::vector<HullPlane> convex_hull_planes(const std::vector<Vec3>& points);

/// The convex hull of a point cloud as a polytope: its extreme points, and its faces (coplanar
/// triangles merged into one convex polygon) as vertex loops, counter-clockwise seen from outside.
struct HullPolytope {
  std::vector<Vec3> vertices;
  std::vector<std::vector<int>> faces;
  std::vector<Vec3> normals;  ///< unit, outward, one per face
};

/// Throws ss::RuntimeError when the points do not span a solid (fewer than 4, or coplanar).
HullPolytope convex_hull_polytope(const std::vector<Vec3>& points);

}  // namespace ss
