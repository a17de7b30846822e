// Potential-particle templates: the function and its gradient, the planes from the CGAL hull, the
// fit of the sphere blend, and the mass properties by adaptive cubature against analytic values
// (sphere, rounded cube) and an independent Monte Carlo integration with a stated 5-sigma bound.
#include "core/error.h"
#include "shapes/potential/cgal_hull.h"
#include "shapes/potential/potential_mass.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/mesh_io.h"
#include "shapes/reference_particle.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace ss {
namespace {

// f = (1-k)[sum <n.x - d>^2 - r^2] + k[|x|^2 - R^2] by hand at a point with two active planes,
// and the gradient against central differences.
TEST(PotentialShape, FunctionAndGradientByHand) {
  const PotentialGeometry g = test::geometry(test::cube_spec(0.5, 0.1, 0.3, 0.7), 1.0);
  const Vec3 x(0.6, 0.55, 0.2);  // +x and +y active: 0.1, 0.05
  const double f = potential_eval(g, x);
  EXPECT_NEAR(f, 0.7 * (0.01 + 0.0025 - 0.01) + 0.3 * (x.squaredNorm() - 0.49), 1e-15);
  Vec3 grad;
  Mat3 H;
  potential_eval(g, x, &grad, &H);
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    Vec3 e = Vec3::Zero();
    e[i] = h;
    EXPECT_NEAR(grad[i], (potential_eval(g, x + e) - potential_eval(g, x - e)) / (2 * h), 1e-8);
  }
  Mat3 Hexp = 0.6 * Mat3::Identity();
  Hexp(0, 0) += 1.4;
  Hexp(1, 1) += 1.4;
  EXPECT_LT((H - Hexp).norm(), 1e-14);
}

// The hull of the 8 corners of a box: 6 planes (12 triangles merged), outward, right offsets.
TEST(PotentialShape, HullOfABoxGivesSixPlanes) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1 ? 1.0 : -1.0, i & 2 ? 2.0 : -2.0, i & 4 ? 0.5 : -0.5);
  pts.emplace_back(0.1, 0.2, 0.1);  // interior point: ignored
  const auto planes = convex_hull_planes(pts);
  ASSERT_EQ(planes.size(), 6u);
  for (const auto& p : planes) {
    EXPECT_NEAR(p.normal.norm(), 1.0, 1e-14);
    const int a = std::abs(p.normal.x()) > 0.5 ? 0 : std::abs(p.normal.y()) > 0.5 ? 1 : 2;
    EXPECT_NEAR(std::abs(p.normal[a]), 1.0, 1e-14);
    EXPECT_NEAR(p.offset, a == 0 ? 1.0 : a == 1 ? 2.0 : 0.5, 1e-14);
  }
  EXPECT_THROW(convex_hull_planes({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)}),
               RuntimeError);
}

// k = 1: a sphere of radius R. Volume, centroid and inertia exact to the cubature tolerance.
TEST(PotentialShape, SphereMassPropertiesAreExact) {
  PotentialSpec s;
  s.k = 1;
  s.R = 2e-3;
  const ShapeTemplate t = potential_template(s, 1000.0, 1e-6, 1e-9, {});
  const double V = 4.0 / 3.0 * kPi * 8e-9;
  EXPECT_NEAR(t.volume / V, 1.0, 1e-9);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(t.inertia[i] / (0.4 * 1000 * V * 4e-6), 1.0, 1e-9);
  EXPECT_NEAR(t.bound_radius, 1.01 * 2e-3, 1e-9);
  EXPECT_NEAR(t.geometry.as<PotentialGeometry>().curvature_radius, 2e-3, 1e-15);
  // The geometry is typed: read as another representation's, it is refused, not reinterpreted.
  EXPECT_TRUE(t.geometry.holds<PotentialGeometry>());
  EXPECT_FALSE(t.geometry.holds<Mesh>());
  EXPECT_THROW((void)t.geometry.as<Mesh>(), std::logic_error);
  EXPECT_THROW((void)ShapeTemplate{}.geometry.as<PotentialGeometry>(), std::logic_error);
}

// k = 0 with orthogonal planes is exactly the Minkowski sum of a box and a sphere of radius r:
// V = 8abc + 8r(ab + bc + ca) + 2 pi r^2 (a + b + c) + 4/3 pi r^3 (half sides a, b, c).
TEST(PotentialShape, RoundedBoxVolumeIsTheMinkowskiSum) {
  PotentialSpec s;
  const double hs[3] = {0.5, 0.3, 0.2};
  for (int ax = 0; ax < 3; ++ax)
    for (double sg : {1.0, -1.0}) {
      Vec3 n = Vec3::Zero();
      n[ax] = sg;
      s.normals.push_back(n);
      s.offsets.push_back(hs[ax]);
    }
  s.r = 0.1;
  s.k = 0;
  const PotentialMass m = potential_mass(test::geometry(s, 1.0), Vec3::Zero(), 1e-7);
  const double a = hs[0], b = hs[1], c = hs[2], r = s.r;
  const double V = 8 * a * b * c + 8 * r * (a * b + b * c + c * a) + 2 * kPi * r * r * (a + b + c) +
                   4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(m.solid.volume / V, 1.0, 1e-7);
  EXPECT_LT(m.solid.centroid.norm(), 1e-9);
  EXPECT_LT(m.rel_error, 1e-7);
}

/// Monte Carlo of volume, centroid and inertia of {f <= 0} in the box [-B, B]^3: each quantity's
/// standard error from the sample variance; the test allows 5 of them (a false failure has
/// probability below 1e-6 per quantity).
struct MonteCarlo {
  double V = 0, V_se = 0;
  Vec3 c = Vec3::Zero(), c_se = Vec3::Zero();
  Mat3 I = Mat3::Zero(), I_se = Mat3::Zero();
};
MonteCarlo monte_carlo(const PotentialGeometry& g, double B, int n) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> U(-B, B);
  const double box = 8 * B * B * B;
  double s1 = 0;
  Vec3 sx = Vec3::Zero(), sx2 = Vec3::Zero();
  Mat3 sxx = Mat3::Zero(), sxx2 = Mat3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3 x(U(rng), U(rng), U(rng));
    if (potential_eval(g, x) > 0) continue;
    s1 += 1;
    sx += x;
    sx2 += x.cwiseProduct(x);
    const Mat3 J = x.squaredNorm() * Mat3::Identity() - x * x.transpose();  // inertia integrand
    sxx += J;
    sxx2 += J.cwiseProduct(J);
  }
  MonteCarlo m;
  const double p = s1 / n;
  m.V = box * p;
  m.V_se = box * std::sqrt(p * (1 - p) / n);
  m.c = sx / s1;
  m.c_se = ((sx2 / s1 - m.c.cwiseProduct(m.c)) / s1).cwiseSqrt();
  const Mat3 mean = sxx / n, mean2 = sxx2 / n;
  m.I = box * mean;  // about the origin
  m.I_se = box * ((mean2 - mean.cwiseProduct(mean)) / n).cwiseSqrt();
  return m;
}

// The TC105 template: 4 planes from the hull of the centres, faces at the spheres' hull, the fit
// passes through the face centres and the sphere tips, and the mass properties agree with Monte
// Carlo (2e6 samples) within 5 standard errors.
TEST(PotentialShape, Tc105TemplateAgainstMonteCarlo) {
  Config cfg = test::tc105_case("II");
  const ReferenceParticle ref = read_reference_particle(cfg);
  Vec3 c;
  const double rs = ref.radii[0];
  PotentialSpec s = rounded_hull_spec(ref.centres, rs, rs, &c);
  ASSERT_EQ(s.normals.size(), 4u);
  const double a = 3.101e-3;                    // tetrahedron edge
  const double inr = a / (2.0 * std::sqrt(6.0));  // face distance from the centroid
  for (double d : s.offsets) EXPECT_NEAR(d, inr, 2e-6);  // the published centres are rounded
  std::vector<Vec3> rel;
  for (const Vec3& p : ref.centres) rel.push_back(p - c);
  fit_sphere_blend(s, rel, rs);
  const PotentialGeometry g = test::geometry(s, 1.0);
  for (std::size_t i = 0; i < s.normals.size(); ++i)  // face centres on the surface
    EXPECT_NEAR(potential_eval(g, s.normals[i] * (s.offsets[i] + s.r)) / (rs * rs), 0.0, 1e-3);
  Vec3 far = rel[0];
  for (const Vec3& p : rel)
    if (p.norm() > far.norm()) far = p;
  EXPECT_NEAR(potential_eval(g, far.normalized() * (far.norm() + rs)) / (rs * rs), 0.0, 1e-12);
  EXPECT_GT(s.k, 0.0);
  EXPECT_LT(s.k, 1.0);

  const PotentialMass pm = potential_mass(g, Vec3::Zero(), 1e-7);
  const MonteCarlo mc = monte_carlo(g, 6e-3, 2000000);
  EXPECT_NEAR(pm.solid.volume, mc.V, 5 * mc.V_se);
  const Mat3 I0 = pm.solid.inertia + pm.solid.volume * (pm.solid.centroid.squaredNorm() * Mat3::Identity() -
                                                        pm.solid.centroid * pm.solid.centroid.transpose());
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(I0(i, j), mc.I(i, j), 5 * mc.I_se(i, j) + 1e-20);
  EXPECT_LT(pm.solid.centroid.norm(), 1e-4 * 6e-3);  // nearly symmetric (published centres rounded)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(pm.solid.centroid[i], mc.c[i], 5 * mc.c_se[i]);
  EXPECT_LT(pm.rel_error, 1e-7);
}

// The built case: isotropic template, one potential element at the centre of mass, the volume
// difference to the clump recorded, and match_clump_mass giving the clump's mass.
TEST(PotentialShape, BuiltFromTheCaseAndMatchClumpMass) {
  Config cfg = test::tc105_case("II");
  cfg.set_override("run.shape=\"potential\"");
  const ShapeTemplate t = build_potential(cfg);
  ASSERT_EQ(t.elements.size(), 1u);
  EXPECT_EQ(t.elements[0].kind, kElemPotential);
  EXPECT_LT(t.elements[0].local.norm(), 1e-15);
  EXPECT_EQ(t.elements[0].radius, t.bound_radius);
  EXPECT_TRUE(t.isotropic);
  EXPECT_GT(t.reference_volume, 0.0);
  EXPECT_EQ(t.reference_points.size(), 4u);
  Config cfg2 = test::tc105_case("II");
  cfg2.set_override("shape.potential.match_clump_mass=true");
  const ShapeTemplate t2 = build_potential(cfg2);
  EXPECT_NEAR(t2.mass, t2.reference_volume * 1111.0, 1e-12 * t2.mass);
  EXPECT_NEAR(t2.volume, t.volume, 1e-15);
  Config bad = test::tc105_case("II");
  bad.set_override("shape.potential.rounding_radius=0.01");  // larger than face distance + radius
  EXPECT_THROW(build_potential(bad), ConfigError);
}

}  // namespace
}  // namespace ss
