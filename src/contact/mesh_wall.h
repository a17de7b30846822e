// Triangle-mesh walls (kind = "mesh"): a surface read from STL or OBJ (shapes/mesh_io.h), scaled
// and placed, moved like any wall by its origin. FCL's bounding volume hierarchy (OBBRSS) finds the
// triangles within reach of a sphere; the contacts are computed here, exactly, from each
// triangle's closest point, with the mesh's topology so that a sphere meets the surface once per
// place of contact:
//   - a triangle whose closest point is inside it gives a face contact;
//   - an edge point (shared by two triangles) is one contact, kept only when no triangle at that
//     edge has a face contact (on a flat or folded surface the face contact is the nearer one);
//   - a vertex point likewise, kept only when no triangle at that vertex has a face or edge
//     contact.
// So a sphere sliding over a flat mesh across an edge keeps one contact of unchanged overlap, a
// sphere on a ridge or a corner has one, and a sphere in a valley touching both sides has two (as
// against two walls). Walls are two-sided; the normal points from the surface to the centre.
#pragma once

#include "contact/geom.h"
#include "core/types.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ss {

struct Mesh;

struct MeshWall {
  std::string file;                        ///< where it came from (messages)
  std::vector<Vec3> v;                     ///< vertices, wall frame (world = origin + v)
  std::vector<std::array<int, 3>> tri;     ///< vertex indices
  std::vector<Vec3> n;                     ///< unit triangle normals
  std::vector<std::array<int, 3>> edge_id; ///< global edge index of triangle edges (v0v1, v1v2, v2v0)
  std::vector<std::vector<int>> edge_tris;   ///< triangles at each edge
  std::vector<std::vector<int>> vertex_tris; ///< triangles at each vertex
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero(); ///< bounds of the vertices
  std::shared_ptr<const void> bvh;         ///< fcl::BVHModel<fcl::OBBRSSd>
};

/// Builds the wall from a mesh scaled by `scale` (metres per mesh unit); `file` names it.
std::shared_ptr<const MeshWall> make_mesh_wall(const Mesh& m, double scale, const std::string& file);

/// Sphere (c, r), c in the wall frame, against the mesh: up to `max` contacts (deepest first),
/// points in the wall frame; returns how many (and in *all the number found before the cap).
int mesh_sphere_contacts(const MeshWall& m, const Vec3& c, double r, ContactGeom* out, int max,
                         int* all = nullptr);

/// Closest point of the mesh to p (wall frame).
Vec3 mesh_closest_point(const MeshWall& m, const Vec3& p);

}  // namespace ss
