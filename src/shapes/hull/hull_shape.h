// The hull representation (--shape hull): the exact convex hull of the particle, a sphero-polytope
// (hull_geometry.h). For TC105: the tetrahedron of the sphere centres swept by a sphere of the
// sphere radius, i.e. the hull of the four spheres. Any convex point set with a rounding radius
// can be given instead ([shape.hull] geometry = "points").
#pragma once

#include "core/config.h"
#include "shapes/hull/hull_geometry.h"
#include "shapes/potential/cgal_hull.h"
#include "shapes/shape.h"

#include <functional>
#include <vector>

namespace ss {

/// The template of the polytope `core` (input frame) swept by r, density rho; reference points
/// given in the input frame.
ShapeTemplate hull_template(const HullPolytope& core, double r, double rho, double iso_tol,
                            const std::vector<Vec3>& reference_points_input);

/// Reads and checks [shape.hull] (and [particle]) without building; returns the builder.
std::function<ShapeTemplate()> prepare_hull(Config& cfg);

}  // namespace ss
