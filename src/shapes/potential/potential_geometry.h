// Geometry of a rounded convex potential particle (Houlsby 2009; 3D form of Boon, Houlsby and
// Utili 2013), in the body frame:
//
//   f(y) = (1 - k) [ sum_i <n_i . y - d_i>^2 - r^2 ] + k [ |y - o|^2 - R^2 ],   <a> = max(a, 0)
//
// f < 0 inside, f = 0 on the surface. Planes n_i . y = d_i (unit outward normals) bound the inner
// polytope; r is the rounding radius (a flat face lies at n_i . y = d_i + r); k in [0, 1] blends
// in the sphere of radius R about o (o = the origin of the input frame, carried into the body
// frame). f is convex and C1; its Hessian is piecewise constant:
//   grad f = 2 (1 - k) sum_{active} <n_i . y - d_i> n_i + 2 k (y - o),
//   H      = 2 (1 - k) sum_{active} n_i n_i^T + 2 k I.
// A sphere element is the same function with no planes and k = 1 (R = its radius).
#pragma once

#include "core/types.h"

#include <vector>

namespace ss {

/// Most planes a potential particle may have (the kernels keep a world copy on the stack).
constexpr int kMaxPotentialPlanes = 32;

struct PotentialGeometry {
  std::vector<Vec3> normals;    ///< unit outward normals n_i, body frame
  std::vector<double> offsets;  ///< d_i, m
  double r = 0;                 ///< rounding radius, m
  double k = 0;                 ///< sphere blend in [0, 1]
  double R = 0;                 ///< blend sphere radius, m
  Vec3 o = Vec3::Zero();        ///< blend sphere centre, body frame
  double bound_radius = 0;      ///< encloses the body about the body origin (centre of mass)
  double curvature_radius = 0;  ///< R* used by the contact law for this particle (see models.md)
};

/// f, its gradient and Hessian at y (frame of the given planes).
inline double potential_eval(const Vec3* n, const double* d, int np, double r, double k, double R,
                             const Vec3& o, const Vec3& y, Vec3* g, Mat3* H) {
  double s = 0;
  Vec3 gp = Vec3::Zero();
  Mat3 hp = Mat3::Zero();
  for (int i = 0; i < np; ++i) {
    const double a = n[i].dot(y) - d[i];
    if (a > 0) {
      s += a * a;
      if (g) gp += a * n[i];
      if (H) hp.noalias() += n[i] * n[i].transpose();
    }
  }
  const Vec3 dy = y - o;
  if (g) *g = 2.0 * ((1.0 - k) * gp + k * dy);
  if (H) *H = 2.0 * ((1.0 - k) * hp + k * Mat3::Identity());
  return (1.0 - k) * (s - r * r) + k * (dy.squaredNorm() - R * R);
}

inline double potential_eval(const PotentialGeometry& p, const Vec3& y, Vec3* g = nullptr,
                             Mat3* H = nullptr) {
  return potential_eval(p.normals.data(), p.offsets.data(), static_cast<int>(p.normals.size()),
                        p.r, p.k, p.R, p.o, y, g, H);
}

}  // namespace ss
