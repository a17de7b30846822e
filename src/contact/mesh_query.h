// Queries of a mesh wall's hierarchy for kernels that need more than sphere contacts (the
// potential particle's faces, edges and vertices against the mesh). Kept apart from
// contact/mesh_wall.h, which every wall user includes.
#pragma once

#include "contact/mesh_wall.h"

#include <vector>

namespace ss {

/// Triangles whose bounding box comes within r of c (wall frame), in increasing order.
void mesh_candidates(const MeshWall& m, const Vec3& c, double r, std::vector<int>& out);

/// The mesh point nearest p (wall frame), its triangle and feature: 0 inside the triangle,
/// 1..3 on its edge v0v1, v1v2, v2v0, 4..6 at its vertex v0, v1, v2.
struct MeshPoint {
  Vec3 p = Vec3::Zero();
  int tri = 0;
  int feat = 0;
};
MeshPoint mesh_closest_feature(const MeshWall& m, const Vec3& p);

}  // namespace ss
