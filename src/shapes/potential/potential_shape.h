// Rounded convex potential particle (group 6's approach): planes, rounding radius r and the
// sphere blend (k, R) of Houlsby (2009) / Boon, Houlsby and Utili (2013). For TC105 the planes are
// the faces of the convex hull of the four sphere centres (CGAL), offset so that the flat faces
// coincide with the faces of the hull of the spheres: d_i = (distance of face i from the centroid)
// + sphere radius - r. Mass properties by adaptive cubature (potential_mass.h).
#pragma once

#include <functional>

#include "core/config.h"
#include "shapes/potential/potential_geometry.h"
#include "shapes/shape.h"

#include <vector>

namespace ss {

/// A potential particle in an input frame; the blend sphere is centred at the input origin, which
/// must lie inside the body.
struct PotentialSpec {
  std::vector<Vec3> normals;    ///< unit outward normals
  std::vector<double> offsets;  ///< d_i
  double r = 0, k = 0, R = 0;
  /// Newton step, relative to the larger bounding radius of a pair, below which the contact
  /// solves accept their point (PotentialGeometry::solve_tolerance).
  double solve_tolerance = kPotentialSolveTolerance;
};

/// Planes of the rounded hull of spheres of radius `sphere_radius` at `points` (relative to the
/// points' centroid, which is returned in *centroid) for rounding radius r.
PotentialSpec rounded_hull_spec(const std::vector<Vec3>& points, double sphere_radius, double r,
                                Vec3* centroid);

/// Fits R and k so that the surface passes through the hull of the spheres at the face centres
/// (R = mean of d_i + r) and at the tip of the farthest sphere (k from f = 0 there). Points are
/// relative to the centroid used in `spec`.
void fit_sphere_blend(PotentialSpec& spec, const std::vector<Vec3>& points, double sphere_radius);

/// The template of `spec` with density rho: mass properties to mass_tol, principal frame,
/// element and bounding radius. Reference points are given in the input frame.
ShapeTemplate potential_template(const PotentialSpec& spec, double rho, double iso_tol,
                                 double mass_tol, const std::vector<Vec3>& reference_points_input);

/// Builds the template from [shape.potential] (and [particle]).
ShapeTemplate build_potential(Config& cfg);
/// Reads and checks the same keys without building; returns the builder (registry.h).
std::function<ShapeTemplate()> prepare_potential(Config& cfg);

}  // namespace ss
