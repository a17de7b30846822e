// Hull templates for tests: a rounded cube and the TC105 hull from the built-in case.
#pragma once

#include "shapes/hull/hull_shape.h"
#include "contact/registry.h"
#include "support/test_util.h"

#include <memory>
#include <vector>

namespace ss::test {

/// Corners of a cube of side a centred at the origin.
inline std::vector<Vec3> cube_corners(double a) {
  std::vector<Vec3> p;
  for (int i = 0; i < 8; ++i)
    p.emplace_back((i & 1 ? 0.5 : -0.5) * a, (i & 2 ? 0.5 : -0.5) * a, (i & 4 ? 0.5 : -0.5) * a);
  return p;
}

/// A cube of side a (core) swept by r, density rho; body axes = the cube's axes (its inertia is
/// isotropic, so any axes are principal: those of the input are kept, for hand-made answers).
inline ShapeTemplate hull_cube(double a, double r, double rho = 1000.0) {
  const HullPolytope p = convex_hull_polytope(cube_corners(a));
  ShapeTemplate t = hull_template(p, r, rho, 1e-3, {});
  auto g = std::make_shared<HullGeometry>(t.geometry.as<HullGeometry>());
  g->vertices = p.vertices;
  g->normals = p.normals;
  t.geometry = g;
  return t;
}

/// The TC105 hull from the built-in Device II case.
inline ShapeTemplate hull_tc105() {
  Config c = tc105_case("II");
  return find_representation("hull")->prepare(c)();
}

}  // namespace ss::test
