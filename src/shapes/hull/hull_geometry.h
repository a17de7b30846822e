// Geometry of a hull particle: the exact convex hull of a point set swept by a sphere of radius r
// (a sphero-polytope), in the body frame. For TC105, the points are the four sphere centres and r
// their radius: the hull of the four spheres, exactly (the shape group 6 approximated with a
// potential particle). The core polytope's faces are convex polygons (coplanar triangles merged),
// counter-clockwise seen from outside.
#pragma once

#include "shapes/shape.h"
#include "core/types.h"

#include <array>
#include <vector>

namespace ss {

/// The element kind of this representation: convex point set swept by a sphere (HullGeometry).
inline constexpr ElemKind kElemHull = 3;

/// Most vertices a hull's core may have (the kernels keep a world copy of them on the stack).
constexpr int kMaxHullVertices = 64;

struct HullGeometry {
  std::vector<Vec3> vertices;            ///< core polytope, body frame
  std::vector<std::vector<int>> faces;   ///< vertex loops
  std::vector<Vec3> normals;             ///< unit outward face normals, body frame
  std::vector<std::array<int, 2>> edges; ///< vertex pairs (each edge once)
  std::vector<double> edge_half_length;  ///< per edge, m
  double r = 0;                          ///< rounding radius, m
  double bound_radius = 0;               ///< max |vertex| + r about the body origin
};

}  // namespace ss
