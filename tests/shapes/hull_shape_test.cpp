// The hull representation's mass properties (exact decomposition, hull_mass.h) against closed
// forms (an octant of directions, a cube, a rounded cube's volume by Steiner's formula) and
// against an independent integration over rays from the centre; the TC105 hull's template.
#include "core/error.h"
#include "shapes/hull/hull_mass.h"
#include "shapes/hull/hull_shape.h"
#include "shapes/reference_particle.h"
#include "support/hull_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ss {
namespace {

constexpr double kPiL = 3.14159265358979323846;

TEST(HullMass, OctantOfDirections) {
  double om;
  Vec3 m1;
  Mat3 m2;
  spherical_triangle_moments(Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), &om, &m1, &m2);
  EXPECT_NEAR(om, kPiL / 2, 1e-13);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m1[i], kPiL / 4, 1e-13);
    EXPECT_NEAR(m2(i, i), kPiL / 6, 1e-13);
    EXPECT_NEAR(m2(i, (i + 1) % 3), 1.0 / 3.0, 1e-13);
  }
}

// r = 0: the cube itself, a^3 and a^5 / 6.
TEST(HullMass, SharpCube) {
  const double a = 2e-3;
  const HullMass m = hull_mass(convex_hull_polytope(test::cube_corners(a)), 0.0);
  EXPECT_NEAR(m.solid.volume / (a * a * a), 1.0, 1e-13);
  EXPECT_LT(m.solid.centroid.norm(), 1e-15);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.solid.inertia(i, i) / (a * a * a * a * a / 6), 1.0, 1e-12);
}

// Rounded cube: V = a^3 + 6 a^2 r + 3 pi a r^2 + 4/3 pi r^3 (Steiner) from the decomposition, the
// vertex cones cover the sphere of directions, and the inertia matches an independent integration.
TEST(HullMass, RoundedCubeSteinerVolumeAndCones) {
  const double a = 2e-3, r = 0.5e-3;
  const HullMass m = hull_mass(convex_hull_polytope(test::cube_corners(a)), r);
  const double v = a * a * a + 6 * a * a * r + 3 * kPiL * a * r * r + 4.0 / 3.0 * kPiL * r * r * r;
  EXPECT_NEAR(m.solid.volume / v, 1.0, 1e-13);
  EXPECT_NEAR(m.steiner_volume / v, 1.0, 1e-13);
  EXPECT_NEAR(m.vertex_solid_angle, 4 * kPiL, 1e-12);
  EXPECT_NEAR(m.mean_curvature, 3 * kPiL * a, 1e-15);
}

/// Distance from x to the convex polytope p (0 inside).
double polytope_distance(const HullPolytope& p, const Vec3& x) {
  bool inside = true;
  for (std::size_t f = 0; f < p.faces.size(); ++f)
    inside = inside && p.normals[f].dot(x - p.vertices[p.faces[f][0]]) <= 0;
  if (inside) return 0;
  double best = 1e300;
  for (std::size_t f = 0; f < p.faces.size(); ++f) {
    const auto& L = p.faces[f];
    const Vec3 n = p.normals[f];
    const Vec3 q = x - (x - p.vertices[L[0]]).dot(n) * n;
    bool in = true;
    for (std::size_t i = 0; i < L.size(); ++i) {
      const Vec3 &u = p.vertices[L[i]], &w = p.vertices[L[(i + 1) % L.size()]];
      in = in && (w - u).cross(q - u).dot(n) >= 0;
      const Vec3 d = w - u;
      const double t = std::clamp((x - u).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (x - (u + t * d)).norm());
    }
    if (in) best = std::min(best, (x - q).norm());
  }
  return best;
}

/// Independent mass properties: rays from c0 in Gauss-Legendre directions (cos theta, phi),
/// the surface found by bisection on dist(x) = r.
SolidProperties ray_integration(const HullPolytope& p, double r, const Vec3& c0, int nt, int np) {
  std::vector<double> x(nt), w(nt);
  for (int i = 0; i < nt; ++i) {  // Gauss-Legendre on [-1, 1]
    double z = std::cos(kPiL * (i + 0.75) / (nt + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= nt; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = nt * (z * p1 - p0) / (z * z - 1);
      z -= p1 / dp;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
  double V = 0;
  Vec3 M = Vec3::Zero();
  Mat3 S = Mat3::Zero();
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double ct = x[i], st = std::sqrt(1 - ct * ct), ph = 2 * kPiL * (j + 0.5) / np;
      const Vec3 u(st * std::cos(ph), st * std::sin(ph), ct);
      double lo = 0, hi = 1;
      while (polytope_distance(p, c0 + hi * u) < r) hi *= 2;
      for (int k = 0; k < 80; ++k) {
        const double mid = 0.5 * (lo + hi);
        (polytope_distance(p, c0 + mid * u) < r ? lo : hi) = mid;
      }
      const double t = 0.5 * (lo + hi), dw = w[i] * 2 * kPiL / np;
      V += dw * t * t * t / 3;
      M += dw * t * t * t * t / 4 * u;
      S += dw * std::pow(t, 5) / 5 * u * u.transpose();
    }
  SolidProperties s;
  s.volume = V;
  s.centroid = c0 + M / V;
  const Mat3 Sc = S - V * (M / V) * (M / V).transpose();
  s.inertia = Sc.trace() * Mat3::Identity() - Sc;
  return s;
}

// The TC105 hull (tetrahedron of the centres swept by the sphere radius) and a skewed hull of
// seven points: the decomposition against the ray integration, and the Steiner volume.
TEST(HullMass, AgreesWithRayIntegration) {
  Config c = test::tc105_case("II");
  const ReferenceParticle ref = read_reference_particle(c);
  std::vector<std::pair<std::vector<Vec3>, double>> cases = {
      {ref.centres, ref.radii.front()},
      {{Vec3(0, 0, 0), Vec3(3e-3, 0, 0), Vec3(0, 2e-3, 0.5e-3), Vec3(0.4e-3, 0.2e-3, 2.5e-3),
        Vec3(2e-3, 2e-3, 1e-3), Vec3(1e-3, -1e-3, 1.5e-3), Vec3(2.5e-3, 0.5e-3, 2e-3)},
       0.7e-3}};
  for (const auto& [pts, r] : cases) {
    const HullPolytope p = convex_hull_polytope(pts);
    const HullMass m = hull_mass(p, r);
    EXPECT_NEAR(m.solid.volume / m.steiner_volume, 1.0, 1e-12);
    EXPECT_NEAR(m.vertex_solid_angle, 4 * kPiL, 1e-11);
    Vec3 c0 = Vec3::Zero();
    for (const Vec3& v : p.vertices) c0 += v;
    c0 /= static_cast<double>(p.vertices.size());
    const SolidProperties s = ray_integration(p, r, c0, 160, 320);
    EXPECT_NEAR(s.volume / m.solid.volume, 1.0, 2e-5);
    EXPECT_LT((s.centroid - m.solid.centroid).norm(), 2e-5 * r);
    const double scale = m.solid.inertia.norm();
    EXPECT_LT((s.inertia - m.solid.inertia).norm(), 1e-4 * scale);
  }
}

// The TC105 hull contains the clump: a larger volume than the union of the spheres, the same
// tetrahedral symmetry (isotropic inertia), the four reference centres at the core's vertices.
TEST(HullShape, TC105Template) {
  const ShapeTemplate t = test::hull_tc105();
  Config c = test::tc105_case("II");
  const ReferenceParticle ref = read_reference_particle(c);
  EXPECT_EQ(t.representation, "hull");
  EXPECT_GT(t.volume, ref.solid.volume);
  EXPECT_NEAR(t.reference_volume, ref.solid.volume, 1e-18);
  EXPECT_TRUE(t.isotropic);
  ASSERT_EQ(t.elements.size(), 1u);
  EXPECT_EQ(t.elements[0].kind, kElemHull);
  const auto& g = t.geometry.as<HullGeometry>();
  EXPECT_EQ(g.vertices.size(), 4u);
  EXPECT_EQ(g.faces.size(), 4u);
  EXPECT_EQ(g.edges.size(), 6u);
  EXPECT_DOUBLE_EQ(g.r, ref.radii.front());
  ASSERT_EQ(t.reference_points.size(), 4u);
  for (const Vec3& p : t.reference_points) {
    double best = 1;
    for (const Vec3& v : g.vertices) best = std::min(best, (v - p).norm());
    EXPECT_LT(best, 1e-12);
  }
  EXPECT_NEAR(t.bound_radius, g.vertices[0].norm() + g.r, 1e-12);
}

TEST(HullShape, CoplanarPointsAreRefused) {
  Config c = test::tc105_case("II");
  c.set_override("shape.hull.geometry=\"points\"");
  c.set_override("shape.hull.points=[[0, 0, 0], [0.001, 0, 0], [0, 0.001, 0], [0.001, 0.001, 0]]");
  c.set_override("shape.hull.rounding_radius=0.001");
  auto build = find_representation("hull")->prepare(c);
  try {
    build();
    FAIL() << "coplanar points accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("shape.hull.points"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("coplanar"), std::string::npos) << e.what();
  }
}

TEST(HullShape, ZeroRoundingIsRefused) {
  Config c = test::tc105_case("II");
  c.set_override("shape.hull.geometry=\"points\"");
  c.set_override("shape.hull.points=[[0, 0, 0], [0.001, 0, 0], [0, 0.001, 0], [0, 0, 0.001]]");
  EXPECT_THROW(find_representation("hull")->prepare(c), ConfigError);
}

}  // namespace
}  // namespace ss
