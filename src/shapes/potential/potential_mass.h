// Mass properties of a potential particle {f <= 0} of uniform density by adaptive cubature over
// directions. The body is convex, so it is star-shaped about an interior point c0 and
//   V = int rho^3 / 3 dOmega,  int x dV = int rho^4 / 4 u dOmega,  int x x^T dV = int rho^5 / 5 u u^T dOmega
// (x relative to c0, rho(u) the distance from c0 to the surface along u, found by Newton on the
// convex function t -> f(c0 + t u) from outside). The sphere of directions is mapped onto the six
// faces of a cube; each face square is integrated by 5 x 5 Gauss-Legendre cells, refined where a
// cell and its four children differ by more than the cell's share of the tolerance.
#pragma once

#include "shapes/potential/potential_geometry.h"
#include "shapes/shape.h"

namespace ss {

struct PotentialMass {
  SolidProperties solid;      ///< volume, centroid, inertia / density (frame of the geometry)
  double rel_error = 0;       ///< estimated relative error (sum of the accepted cells' estimates)
  double max_radius_c0 = 0;   ///< largest rho seen (about c0)
  int rays = 0;               ///< surface points evaluated
};

/// Integrates the body of `p` (in its own frame) about the interior point c0 (f(c0) < 0) to the
/// relative tolerance rel_tol (volume and second moments). Throws RuntimeError when c0 is not
/// inside or the refinement does not reach the tolerance.
PotentialMass potential_mass(const PotentialGeometry& p, const Vec3& c0, double rel_tol);

/// Distance from c0 (inside) to the surface along the unit direction u.
double potential_ray(const PotentialGeometry& p, const Vec3& c0, const Vec3& u, double t_guess);

/// Largest distance from c to the surface, sampled on a dense set of directions from c0, with a
/// 1 % margin (used as the bounding radius; the sampling error is far below the margin).
double potential_bound_radius(const PotentialGeometry& p, const Vec3& c0, const Vec3& c);

}  // namespace ss
