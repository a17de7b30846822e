// Triangle meshes from files: Wavefront OBJ, OFF, and STL (ASCII or binary). Used for level-set
// particles built from a mesh and for mesh walls. Every number and index is checked: a bad file
// is a RuntimeError naming the file, the line (or triangle) and what is wrong, never a crash or
// a silent zero.
#pragma once

#include "core/types.h"

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace ss {

struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;  ///< vertex indices, counter-clockwise seen from outside
  /// Volume enclosed (divergence theorem; positive for outward-facing triangles).
  double signed_volume() const;
  /// Axis-aligned bounds of the vertices.
  Vec3 lo() const;
  Vec3 hi() const;
};

/// What the caller needs of the mesh beyond valid numbers and indices.
struct MeshNeeds {
  /// Closed and consistently oriented: every edge shared by exactly two triangles that run along
  /// it in opposite directions (a solid's surface).
  bool closed = false;
};

/// Reads a mesh; the format comes from the extension (.obj, .off, .stl; STL is binary when its
/// size matches the triangle count in its header, else ASCII). STL corners are merged when their
/// coordinates are equal. Refuses: a missing file, malformed or non-finite numbers, indices out of
/// range, faces with fewer than 3 vertices, degenerate (zero-area) triangles, an empty mesh, and,
/// when asked, a mesh that is not closed.
Mesh read_mesh(const std::string& path, const MeshNeeds& needs = {});

/// The same from bytes in memory (tests, fuzzing): `name` appears in messages, `ext` is "obj",
/// "off" or "stl".
Mesh parse_mesh(const std::string& bytes, const std::string& name, const std::string& ext,
                const MeshNeeds& needs = {});

}  // namespace ss
