// Potential-particle helpers shared by the tests: a rounded cube and a sphere as potentials.
#pragma once

#include "contact/pairs/potential_contact.h"
#include "shapes/potential/potential_shape.h"

namespace ss::test {

/// Axis-aligned cube planes +-x, +-y, +-z at distance d, rounding r, blend (k, R).
inline PotentialSpec cube_spec(double d, double r, double k, double R = 0) {
  PotentialSpec s;
  for (int a = 0; a < 3; ++a)
    for (double sg : {1.0, -1.0}) {
      Vec3 n = Vec3::Zero();
      n[a] = sg;
      s.normals.push_back(n);
      s.offsets.push_back(d);
    }
  s.r = r;
  s.k = k;
  s.R = R > 0 ? R : d + r;
  return s;
}

/// Geometry of a spec in its own frame (the frame of the planes, blend centre at the origin).
inline PotentialGeometry geometry(const PotentialSpec& s, double bound) {
  PotentialGeometry g;
  g.normals = s.normals;
  g.offsets = s.offsets;
  g.r = s.r;
  g.k = s.k;
  g.R = s.R;
  g.solve_tolerance = s.solve_tolerance;
  g.bound_radius = bound;
  g.curvature_radius = s.r;
  g.vertices = potential_vertices(s.normals, s.offsets);
  g.edges = potential_edges(s.normals, s.offsets, g.vertices);
  finish_potential_geometry(g);
  return g;
}

/// A rounded cube of half inner side d posed at x with rotation Rm.
inline pairs::WorldPotential cube(double d, double r, double k, const Vec3& x,
                                  const Mat3& Rm = Mat3::Identity()) {
  const PotentialGeometry g = geometry(cube_spec(d, r, k), 1.01 * (std::sqrt(3.0) * d + r));
  return pairs::posed_potential(g, x, Rm);
}

}  // namespace ss::test
