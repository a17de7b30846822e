// Walls: finite rectangular panels, circular plates, cylinder shells and triangle meshes. Walls are
// kinematic: they move by a prescribed velocity and feel no force (the force they take is
// accumulated for output).
#pragma once

#include "contact/mesh_wall.h"
#include "core/types.h"
#include "shapes/shape.h"

#include <algorithm>
#include <memory>
#include <string>

namespace ss {

struct Wall {
  std::string name;
  WallKind kind = kWallPanel;
  Vec3 origin = Vec3::Zero();  ///< panel/disk centre; cylinder: a point on the axis
  Vec3 normal = Vec3::UnitZ(); ///< panel/disk normal; cylinder: axis direction (unit)
  Vec3 u = Vec3::UnitX();      ///< panel in-plane axis 1 (unit)
  Vec3 v = Vec3::UnitY();      ///< panel in-plane axis 2 (unit)
  double half_u = 0, half_v = 0;  ///< panel half extents
  double radius = 0;              ///< disk or cylinder radius
  double axial_min = 0, axial_max = 0;  ///< cylinder extent along the axis from origin
  std::shared_ptr<const MeshWall> mesh;  ///< mesh walls: the surface, relative to origin
  Vec3 velocity = Vec3::Zero();   ///< current velocity (kinematic)
  Vec3 force = Vec3::Zero();      ///< total force the particles exert on it (last step)
};

}  // namespace ss

namespace ss {

/// Point of the wall surface nearest to c (edges and rims included).
inline Vec3 wall_closest_point(const Wall& w, const Vec3& c) {
  const Vec3 rel = c - w.origin;
  switch (w.kind) {
    case kWallPanel: {
      const double a = std::clamp(rel.dot(w.u), -w.half_u, w.half_u);
      const double b = std::clamp(rel.dot(w.v), -w.half_v, w.half_v);
      return w.origin + a * w.u + b * w.v;
    }
    case kWallDisk: {
      Vec3 inplane = rel - rel.dot(w.normal) * w.normal;
      const double rho = inplane.norm();
      if (rho > w.radius) inplane *= w.radius / rho;
      return w.origin + inplane;
    }
    case kWallMesh:
      return w.origin + mesh_closest_point(*w.mesh, rel);
    case kWallCylinder:
    default: {
      const double s = rel.dot(w.normal);
      const Vec3 radial = rel - s * w.normal;
      const double rho = radial.norm();
      const Vec3 dir = rho > 1e-14 * w.radius ? Vec3(radial / rho) : w.u;
      return w.origin + std::clamp(s, w.axial_min, w.axial_max) * w.normal + w.radius * dir;
    }
  }
}

/// Distance from c to the wall surface.
inline double wall_distance(const Wall& w, const Vec3& c) {
  return (c - wall_closest_point(w, c)).norm();
}

/// Whether the wall surface comes within d of c (for meshes a walk of the hierarchy that stops
/// at the first triangle within d and skips every box farther than d; the broad phase and the
/// kernels' reach tests ask only this).
inline bool wall_within(const Wall& w, const Vec3& c, double d) {
  if (w.kind == kWallMesh) return mesh_within(*w.mesh, c - w.origin, d);
  return wall_distance(w, c) < d;
}

}  // namespace ss
