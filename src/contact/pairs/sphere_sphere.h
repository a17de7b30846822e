// Sphere-sphere narrow phase (clump members and single spheres).
#pragma once

#include "contact/geom.h"

namespace ss::pairs {

/// Returns true and fills g when spheres (ca, ra) and (cb, rb) overlap.
inline bool sphere_sphere(const Vec3& ca, double ra, const Vec3& cb, double rb, ContactGeom& g) {
  const Vec3 d = ca - cb;
  const double sum = ra + rb;
  const double d2 = d.squaredNorm();
  if (d2 >= sum * sum) return false;
  const double dist = std::sqrt(d2);
  // Coincident centres: any direction is as good; take +z so the result is defined.
  g.normal = dist > 1e-300 ? Vec3(d / dist) : Vec3(Vec3::UnitZ());
  g.overlap = sum - dist;
  g.point = cb + g.normal * (rb - 0.5 * g.overlap);
  g.r_eff = ra * rb / sum;
  return true;
}

}  // namespace ss::pairs
