// Exact mass properties of a sphero-polytope P + B(r) of uniform density.
//
// The body is cut into pieces that tile it without overlap (the normal cones of P's faces, edges
// and vertices partition the rounding shell):
//   the polytope P (tetrahedra from an interior point),
//   one prism per face F: F swept by r along its normal,
//   one wedge per edge e: a cylinder sector of radius r, length |e| and angle theta_e, the
//     exterior dihedral angle (the angle between the two faces' normals),
//   one sector per vertex v: the ball of radius r restricted to v's normal cone, a spherical
//     polygon Omega_v of the adjacent faces' normals.
// Polytope, prisms and wedges in closed form; the vertex sectors are r^3/3 |Omega|, r^4/4 int
// omega and r^5/5 int omega omega^T over Omega_v, the direction integrals by Gauss quadrature on
// the gnomonic map of each spherical triangle (an analytic integrand: machine precision). The
// volume is also given by Steiner's formula V = V_P + S_P r + M_P r^2 + 4/3 pi r^3, with M_P =
// sum_e |e| theta_e / 2 the integral of mean curvature, and the vertex cones by their exact
// solid angles (sum 4 pi): both are checks in the tests.
#pragma once

#include "shapes/potential/cgal_hull.h"
#include "shapes/shape.h"

#include <array>
#include <vector>

namespace ss {

struct HullMass {
  SolidProperties solid;         ///< volume, centroid, inertia / density (input frame)
  double steiner_volume = 0;     ///< Steiner's formula
  double core_volume = 0;        ///< V_P
  double core_area = 0;          ///< S_P
  double mean_curvature = 0;     ///< M_P
  double vertex_solid_angle = 0; ///< sum of the vertex cones' solid angles by quadrature (4 pi)
};

/// Edges of a polytope (each once) with their two faces, from the face loops; throws
/// RuntimeError when an edge does not have exactly two faces.
struct PolytopeEdge {
  std::array<int, 2> v;  ///< vertex indices
  std::array<int, 2> f;  ///< the two faces
};
std::vector<PolytopeEdge> polytope_edges(const HullPolytope& p);

/// Mass properties of p swept by a sphere of radius r >= 0.
HullMass hull_mass(const HullPolytope& p, double r);

/// Solid angle, int omega dOmega and int omega omega^T dOmega over the spherical triangle with
/// unit vertices a, b, c (less than a hemisphere), by quadrature.
void spherical_triangle_moments(const Vec3& a, const Vec3& b, const Vec3& c, double* omega,
                                Vec3* m1, Mat3* m2);

}  // namespace ss
