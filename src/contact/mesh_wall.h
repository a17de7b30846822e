// Triangle-mesh walls (kind = "mesh"): a surface read from STL or OBJ (shapes/mesh_io.h), scaled
// and placed, moved like any wall by its origin. FCL's bounding volume hierarchy (OBBRSS) finds the
// triangles within reach of a sphere; the contacts are computed here, exactly, from each
// triangle's closest point, with the mesh's topology so that a sphere meets the surface once per
// place of contact:
//   - a triangle whose closest point is inside it gives a face contact;
//   - an edge point (shared by two triangles) is one contact, kept only when no triangle at that
//     edge has a face contact (on a flat or folded surface the face contact is the nearer one);
//   - a vertex point likewise, kept only when no triangle at that vertex has a face contact or an
//     edge contact as near;
//   - of two face contacts on triangles that share an edge folded by less than 10 degrees (a
//     faceted curved wall seen from its concave side), only the nearer.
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
  std::vector<char> vertex_on_boundary;      ///< 1: the vertex of an edge of one triangle
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero(); ///< bounds of the vertices
  /// FCL's bounding volume hierarchy (fcl::BVHModel<fcl::OBBRSS>, built once), its oriented
  /// boxes copied into a flat array in the same order: node i has box (centre, axis, extent)
  /// and either children (child, child + 1) or one triangle. The queries walk this array
  /// themselves: FCL's own collide() and distance() set up both objects' bounding volumes on
  /// every call (a pass over all vertices of the mesh), which cost more than the contacts.
  struct Node {
    Vec3 centre = Vec3::Zero();
    Mat3 axis = Mat3::Identity();  ///< columns: the box axes
    Vec3 extent = Vec3::Zero();
    int child = 0;                 ///< >= 0: first child; < 0: -(triangle + 1)
  };
  std::vector<Node> nodes;
  std::shared_ptr<const void> bvh;         ///< the fcl::BVHModel<fcl::OBBRSS> the nodes came from
};

/// Builds the wall from a mesh scaled by `scale` (metres per mesh unit); `file` names it.
std::shared_ptr<const MeshWall> make_mesh_wall(const Mesh& m, double scale, const std::string& file);

/// Sphere (c, r), c in the wall frame, against the mesh: up to `max` contacts (deepest first),
/// points in the wall frame; returns how many (and in *all the number found before the cap).
int mesh_sphere_contacts(const MeshWall& m, const Vec3& c, double r, ContactGeom* out, int max,
                         int* all = nullptr);

/// Whether some triangle comes within d of p (wall frame).
bool mesh_within(const MeshWall& m, const Vec3& p, double d);

/// Whether the segment ab crosses a triangle of the mesh (wall frame): a level-set node p of a
/// body centred at c lies beyond the surface when the segment c p crosses it.
bool mesh_segment_crosses(const MeshWall& m, const Vec3& a, const Vec3& b);

/// Closest point of the mesh to p (wall frame); *boundary (when given) tells whether it lies on
/// the surface's boundary (an edge of one triangle, or a vertex of such an edge).
Vec3 mesh_closest_point(const MeshWall& m, const Vec3& p, bool* boundary = nullptr);

}  // namespace ss
