// Sphere against the analytic walls. Each kernel finds the point of the wall nearest to the
// sphere centre (edges and rims included, so a sphere rolling over a plate edge meets a rounded
// edge), and reports a contact when it is closer than the radius. Walls are two-sided.
#pragma once

#include "contact/geom.h"
#include "contact/wall.h"

#include <algorithm>
#include <cmath>

namespace ss::pairs {

namespace detail {
inline bool from_closest(const Vec3& c, double r, const Vec3& p, const Vec3& fallback_normal,
                         ContactGeom& g) {
  const Vec3 d = c - p;
  const double d2 = d.squaredNorm();
  if (d2 >= r * r) return false;
  const double dist = std::sqrt(d2);
  g.normal = dist > 1e-14 * r ? Vec3(d / dist) : fallback_normal;
  g.overlap = r - dist;
  g.point = p - g.normal * (0.5 * g.overlap);  // middle of the overlap, as for two spheres
  g.r_eff = r;
  return true;
}
}  // namespace detail

/// Sphere (c, r) against a finite rectangular panel.
inline bool sphere_panel(const Vec3& c, double r, const Wall& w, ContactGeom& g) {
  const Vec3 rel = c - w.origin;
  const double h = rel.dot(w.normal);
  if (std::abs(h) >= r) return false;
  const double a = std::clamp(rel.dot(w.u), -w.half_u, w.half_u);
  const double b = std::clamp(rel.dot(w.v), -w.half_v, w.half_v);
  const Vec3 p = w.origin + a * w.u + b * w.v;
  return detail::from_closest(c, r, p, h >= 0 ? w.normal : Vec3(-w.normal), g);
}

/// Sphere (c, r) against a finite circular plate.
inline bool sphere_disk(const Vec3& c, double r, const Wall& w, ContactGeom& g) {
  const Vec3 rel = c - w.origin;
  const double h = rel.dot(w.normal);
  if (std::abs(h) >= r) return false;
  Vec3 inplane = rel - h * w.normal;
  const double rho = inplane.norm();
  if (rho > w.radius) inplane *= w.radius / rho;
  const Vec3 p = w.origin + inplane;
  return detail::from_closest(c, r, p, h >= 0 ? w.normal : Vec3(-w.normal), g);
}

/// Sphere (c, r) against the lateral surface of a finite cylinder (from inside or outside).
inline bool sphere_cylinder(const Vec3& c, double r, const Wall& w, ContactGeom& g) {
  const Vec3 rel = c - w.origin;
  const double s = rel.dot(w.normal);
  const Vec3 radial = rel - s * w.normal;
  const double rho = radial.norm();
  if (std::abs(rho - w.radius) >= r) return false;
  if (s < w.axial_min - r || s > w.axial_max + r) return false;
  // On the axis every direction is nearest; pick u (the sphere is then far inside anyway).
  const Vec3 dir = rho > 1e-14 * w.radius ? Vec3(radial / rho) : w.u;
  const double sc = std::clamp(s, w.axial_min, w.axial_max);
  const Vec3 p = w.origin + sc * w.normal + w.radius * dir;
  return detail::from_closest(c, r, p, rho < w.radius ? Vec3(-dir) : dir, g);
}

}  // namespace ss::pairs
