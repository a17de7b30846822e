// Mass properties of a clump: the UNION of overlapping spheres with uniform density, where the
// overlaps count once. Deterministic "product" method, no Monte Carlo: the body is cut into z
// slices; each slice is a union of discs whose area and first and second moments are exact (Green's
// theorem over the uncovered boundary arcs); the slice quantities are integrated over z by
// composite Gauss-Legendre quadrature on sub-intervals split at every height where the slice
// topology can change, refined adaptively until the requested accuracy is met.
#pragma once

#include <vector>

#include "core/types.h"

namespace ss {

/// Mass properties of a rigid body of uniform density.
struct MassProperties {
  /// Volume, m^3.
  double volume = 0;
  /// Mass, kg (volume times density).
  double mass = 0;
  /// Centre of mass, in the input frame, m.
  Vec3 centroid = Vec3::Zero();
  /// Inertia tensor about the centroid, input frame axes, kg m^2 (Ixx = int (y^2+z^2) dm, products
  /// of inertia with the minus sign: Ixy = -int x y dm).
  Mat3 inertia = Mat3::Zero();
  /// Stated bound on the relative error: of the volume (and mass), and of the inertia tensor
  /// measured against its smallest eigenvalue (|dI| in the spectral norm over lambda_min), from the
  /// quadrature error estimate, with a floor for floating-point round-off.
  double rel_tolerance = 0;
};

/// Mass properties of the union of spheres (overlaps counted once) with uniform `density`, to the
/// relative accuracy `rel_tol` (in [1e-12, 0.1]) on the volume and on the inertia tensor; the
/// achieved bound is returned in MassProperties::rel_tolerance. Spheres inside another one and
/// duplicates are allowed (they add nothing). Throws std::invalid_argument on bad input (empty
/// list, sizes differ, a radius <= 0, a non-finite value, density <= 0, rel_tol out of range) and
/// ss::RuntimeError if the adaptive quadrature cannot reach rel_tol.
MassProperties union_of_spheres_mass(const std::vector<Vec3>& centres,
                                     const std::vector<double>& radii, double density,
                                     double rel_tol = 1e-7);

}  // namespace ss
