// Potential-potential and sphere-potential contacts against hand-computed geometry. Rounded cubes
// with k = 0 are exactly Minkowski sums of a cube (half side d) and a sphere (radius r): faces at
// d + r, edges cylinders of radius r about the inner edges, corners spheres of radius r about the
// inner corners, so every overlap below is elementary geometry.
#include "contact/law/law.h"
#include "contact/pairs/potential_contact.h"
#include "contact/pairs/sphere_sphere.h"
#include "core/config.h"
#include "core/error.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

namespace ss {
namespace {

using pairs::PairWarm;
using pairs::PotentialStats;
using pairs::WorldPotential;

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

bool contact(const WorldPotential& A, const WorldPotential& B, ContactGeom& g,
             PotentialStats* out = nullptr) {
  PairWarm w;
  PotentialStats st;
  const bool t = pairs::potential_pair(A, B, g, w, st);
  EXPECT_EQ(st.nonconverged, 0u);
  if (out) *out = st;
  return t;
}

constexpr double d = 0.5, r = 0.1;  // cube: faces at 0.6

Mat3 rot(double angle, const Vec3& axis) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

/// A random unit vector: a point of the unit ball (rejection), normalised.
Vec3 random_unit(std::mt19937_64& rng, std::uniform_real_distribution<double>& U) {
  Vec3 v;
  do v = Vec3(U(rng), U(rng), U(rng)); while (v.squaredNorm() > 1 || v.squaredNorm() < 1e-4);
  return v.normalized();
}

// k = 1 potentials are spheres: overlap, normal, point and R* of the sphere kernel; a plane set
// that is never active (offsets beyond the sphere) with k = 0.5 is a sphere of radius
// sqrt(R^2 + (1 - k) r^2 / k).
TEST(PotentialPair, SpheresReproduceTheSphereKernel) {
  const Vec3 ca(0.3e-3, 0.1e-3, -0.2e-3), cb(1.9e-3, -0.4e-3, 0.5e-3);
  const double ra = 1.2e-3, rb = 0.7e-3;
  ContactGeom gs, gp;
  ASSERT_TRUE(pairs::sphere_sphere(ca, ra, cb, rb, gs));
  ASSERT_TRUE(contact(pairs::sphere_potential(ca, ra), pairs::sphere_potential(cb, rb), gp));
  EXPECT_NEAR(gp.overlap, gs.overlap, 1e-15);
  expect_vec_near(gp.normal, gs.normal, 1e-12);
  expect_vec_near(gp.point, gs.point, 1e-15);
  EXPECT_NEAR(gp.r_eff, gs.r_eff, 1e-18);
  // Degenerate plane set.
  PotentialSpec s = test::cube_spec(10.0, 1.0, 0.5, 0.8);  // planes far outside
  const double Rs = std::sqrt(0.64 + 0.5 * 1.0 / 0.5);
  PotentialGeometry geo = test::geometry(s, 1.01 * Rs);
  geo.curvature_radius = Rs;
  const WorldPotential A = pairs::posed_potential(geo, Vec3(0, 0, 2 * Rs - 0.05), rot(0.3, Vec3(1, 2, 3)));
  const WorldPotential B = pairs::posed_potential(geo, Vec3::Zero(), Mat3::Identity());
  ASSERT_TRUE(contact(A, B, gp));
  EXPECT_NEAR(gp.overlap, 0.05, 1e-12);
  expect_vec_near(gp.normal, Vec3::UnitZ(), 1e-12);
  expect_vec_near(gp.point, Vec3(0, 0, Rs - 0.025), 1e-12);
  EXPECT_FALSE(contact(pairs::posed_potential(geo, Vec3(0, 0, 2 * Rs + 1e-9), Mat3::Identity()), B, gp));
}

// The force of the law through a potential contact of two spheres: F = k_n delta along n.
TEST(PotentialPair, SphereForceThroughTheLaw) {
  ContactGeom g;
  ASSERT_TRUE(contact(pairs::sphere_potential(Vec3(0, 0, 1.9e-3), 1e-3),
                      pairs::sphere_potential(Vec3::Zero(), 1e-3), g));
  LawChoice c;
  c.normal = "linear";
  c.damping = "none";
  c.tangential = "none";
  c.rolling = "none";
  ContactSet s;
  s.stride = c.history_size();
  s.a = {0};
  s.b = {1};
  s.resize(1);
  s.geom[0] = g;
  s.touching[0] = 1;
  std::vector<Vec3> x{Vec3(0, 0, 1.9e-3), Vec3::Zero()}, v(2, Vec3::Zero()), w(2, Vec3::Zero());
  std::vector<double> m{1e-3, 1e-3};
  std::vector<std::uint32_t> eb{0, 1};
  LawInput in{x.data(), v.data(), w.data(), m.data(), nullptr, eb.data(), nullptr, 1e-6};
  select_law(c)(in, test::params(6e4, 0.5, 1.0), s, false, 0, s.size());
  expect_vec_near(s.force[0], Vec3(0, 0, 6e4 * 0.1e-3), 1e-9);
}

// Face to face: A above B by 1.15: delta = 1.2 - 1.15 = 0.05, n = +z, also offset sideways.
TEST(PotentialPair, CubesFaceToFace) {
  ContactGeom g;
  ASSERT_TRUE(contact(test::cube(d, r, 0, Vec3(0.3, -0.2, 1.15)), test::cube(d, r, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-12);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-12);
  EXPECT_NEAR(g.point.z(), 0.575, 1e-12);
  EXPECT_NEAR(g.r_eff, 0.05, 1e-15);
}

// Edge to face: A turned 45 degrees about x, its lowest point d sqrt 2 + r below its centre.
TEST(PotentialPair, CubesEdgeToFace) {
  const double low = d * std::sqrt(2.0) + r;
  const Vec3 xa(0.1, 0.05, 0.6 + low - 0.03);
  ContactGeom g;
  ASSERT_TRUE(contact(test::cube(d, r, 0, xa, rot(kPi / 4, Vec3::UnitX())), test::cube(d, r, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 0.03, 1e-10);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-9);
  EXPECT_NEAR(g.point.z(), 0.585, 1e-10);
  EXPECT_NEAR(g.point.y(), 0.05, 1e-9);  // under the edge
}

// Vertex to face: the diagonal (1,1,1) turned to -z; lowest point d sqrt 3 + r below the centre.
TEST(PotentialPair, CubesVertexToFace) {
  const Mat3 R = Eigen::Quaterniond::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ()).toRotationMatrix();
  const double low = d * std::sqrt(3.0) + r;
  const Vec3 xa(-0.2, 0.1, 0.6 + low - 0.02);
  ContactGeom g;
  ASSERT_TRUE(contact(test::cube(d, r, 0, xa, R), test::cube(d, r, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 0.02, 1e-10);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-9);
  expect_vec_near(g.point, Vec3(-0.2, 0.1, 0.59), 1e-9);
}

// Edge to edge, crossed: A's lowest edge along x, B's highest edge along y, inner edges 0.17
// apart: delta = 2 r - 0.17 = 0.03, n = +z, point midway.
TEST(PotentialPair, CubesEdgeToEdge) {
  const double e = d * std::sqrt(2.0);
  const Vec3 xa(0, 0, 2 * e + 0.17);
  const WorldPotential A = test::cube(d, r, 0, xa, rot(kPi / 4, Vec3::UnitX()));
  const WorldPotential B = test::cube(d, r, 0, Vec3::Zero(), rot(kPi / 4, Vec3::UnitY()));
  ContactGeom g;
  ASSERT_TRUE(contact(A, B, g));
  EXPECT_NEAR(g.overlap, 0.03, 1e-10);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-9);
  expect_vec_near(g.point, Vec3(0, 0, e + 0.085), 1e-9);
  // Swapping A and B: the normal flips, overlap and point stay.
  ContactGeom h;
  ASSERT_TRUE(contact(B, A, h));
  EXPECT_NEAR(h.overlap, g.overlap, 1e-12);
  expect_vec_near(h.normal, -g.normal, 1e-12);
  expect_vec_near(h.point, g.point, 1e-10);
}

// Swapping A and B in a general configuration (k > 0, unique solution): exactly opposite normal,
// the same overlap and point, so the force on A is minus the force on B.
TEST(PotentialPair, SwappingFlipsTheNormal) {
  const WorldPotential A = test::cube(d, r, 0.05, Vec3(0.4, 0.3, 1.25), rot(0.7, Vec3(1, -2, 0.5)));
  const WorldPotential B = test::cube(d, r, 0.05, Vec3::Zero(), rot(-0.4, Vec3(0.3, 1, 2)));
  ContactGeom g, h;
  ASSERT_TRUE(contact(A, B, g));
  ASSERT_TRUE(contact(B, A, h));
  EXPECT_NEAR(h.overlap, g.overlap, 1e-12);
  expect_vec_near(h.normal, -g.normal, 1e-10);
  expect_vec_near(h.point, g.point, 1e-10);
  EXPECT_GT(g.overlap, 0.0);
}

// Sphere (element A, kind 0) on a cube face and on a cube edge (B): n from the cube to the sphere.
TEST(PotentialPair, SphereOnCubeFaceAndEdge) {
  const WorldPotential B = test::cube(d, r, 0, Vec3::Zero());
  ContactGeom g;
  ASSERT_TRUE(contact(pairs::sphere_potential(Vec3(0.2, 0.1, 0.6 + 0.25 - 0.04), 0.25), B, g));
  EXPECT_NEAR(g.overlap, 0.04, 1e-12);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-12);
  // Beside the edge (x = d, z = d): the edge cylinder of radius r; centre at distance 0.3 from
  // the inner edge along (0.6, 0, 0.8): delta = 0.25 + 0.1 - 0.3 = 0.05.
  const Vec3 c = Vec3(d, 0.1, d) + 0.3 * Vec3(0.6, 0, 0.8);
  ASSERT_TRUE(contact(pairs::sphere_potential(c, 0.25), B, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-10);
  expect_vec_near(g.normal, Vec3(0.6, 0, 0.8), 1e-9);
  expect_vec_near(g.point, Vec3(d, 0.1, d) + 0.075 * Vec3(0.6, 0, 0.8), 1e-9);
}

// Continuity: an edge-down cube slides diagonally over a cube at a fixed height, across its face,
// edge and corner, and off. Between samples the overlap changes by at most the displacement and
// the normal turns by at most displacement / r (plus round-off): no jump in the normal force.
TEST(PotentialPair, SlidingAcrossFaceEdgeVertexIsContinuous) {
  // B with k = 0 (exact rounded cube: flat face, cylindrical edges, spherical corner), A with
  // k = 0.02 (slightly curved).
  const WorldPotential B = test::cube(d, r, 0.0, Vec3::Zero());
  const Mat3 R = rot(kPi / 4, Vec3::UnitX());
  const double z = 0.6 + d * std::sqrt(2.0) + r - 0.06;  // A's k shrinks its edge by ~0.025
  const int n = 400;
  const Vec3 p0(-0.3, -0.2, z), p1(1.2, 1.3, z);
  const double step = (p1 - p0).norm() / n;
  PairWarm warm;
  ContactGeom prev;
  bool was = false;
  int contacts = 0;
  for (int i = 0; i <= n; ++i) {
    const Vec3 xa = p0 + (p1 - p0) * (static_cast<double>(i) / n);
    ContactGeom g;
    PotentialStats st;
    const bool t = pairs::potential_pair(test::cube(d, r, 0.02, xa, R), B, g, warm, st);
    EXPECT_EQ(st.nonconverged, 0u);
    if (t) {
      ++contacts;
      ASSERT_TRUE(g.normal.allFinite() && std::isfinite(g.overlap));
      if (was) {
        EXPECT_LE(std::abs(g.overlap - prev.overlap), 1.001 * step + 1e-12) << i;
        EXPECT_LE((g.normal - prev.normal).norm(), 1.5 * step / r + 1e-9) << i;
      } else if (i > 0) {
        EXPECT_LT(g.overlap, 1.001 * step) << "contact began with a jump at " << i;
      }
      prev = g;
    } else if (was) {
      EXPECT_LT(prev.overlap, 1.001 * step) << "contact ended with a jump at " << i;
    }
    was = t;
  }
  EXPECT_GT(contacts, 150);
  EXPECT_FALSE(was);  // and it ended
}

// Hard cases: flat face exactly on flat face (unique point on the common axis with k > 0), deep
// overlap (30 % of r), nearly touching (1e-9 either side), a very small rounding radius.
TEST(PotentialPair, HardCases) {
  ContactGeom g;
  PotentialStats st;
  ASSERT_TRUE(contact(test::cube(d, r, 0.01, Vec3(0, 0, 1.2 - 0.01)), test::cube(d, r, 0.01, Vec3::Zero()), g, &st));
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-12);
  EXPECT_NEAR(g.overlap, 0.01, 1e-12);
  expect_vec_near(g.point, Vec3(0, 0, 0.595), 1e-12);
  // Deep: 30 % of r.
  ASSERT_TRUE(contact(test::cube(d, r, 0, Vec3(0.1, 0, 1.2 - 0.3 * r)), test::cube(d, r, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 0.3 * r, 1e-12);
  // Nearly touching.
  ASSERT_TRUE(contact(test::cube(d, r, 0, Vec3(0, 0.2, 1.2 - 1e-9)), test::cube(d, r, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 1e-9, 1e-13);
  EXPECT_FALSE(contact(test::cube(d, r, 0, Vec3(0, 0.2, 1.2 + 1e-9)), test::cube(d, r, 0, Vec3::Zero()), g));
  // Very small rounding radius: r = 1e-4 d; vertex to face, overlap half of r (an overlap above
  // 2 r would make the inner polytopes intersect, where the potential has no unique normal).
  const double rs = 1e-4 * d;
  const Mat3 R = Eigen::Quaterniond::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ()).toRotationMatrix();
  const Vec3 xa(0.05, 0, d + rs + d * std::sqrt(3.0) + rs - 0.5 * rs);
  ASSERT_TRUE(contact(test::cube(d, rs, 0, xa, R), test::cube(d, rs, 0, Vec3::Zero()), g));
  EXPECT_NEAR(g.overlap, 0.5 * rs, 1e-11);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-6);
}

// The largest difference of two contacts: overlap and point relative to L, and the normal.
double contact_difference(const ContactGeom& a, const ContactGeom& b, double L) {
  return std::max({std::abs(a.overlap - b.overlap) / L, (a.normal - b.normal).norm(),
                   (a.point - b.point).norm() / L});
}

// shape.potential.solve_tolerance: the TC105 potential with its contact solves stopping at a
// step of 3e-6 of the body size (the default) gives the contacts of 1e-11 (the default before) to
// far below what the law can see (overlap and point within 1e-10 of the size, normal within 1e-9), against a copy of
// itself, against a sphere (which takes the potential's tolerance) and against a plane wall,
// along random walks whose solves start warm from the last step as in a run; it takes fewer
// iterations in each. Values outside [1e-12, 1e-4] are refused.
TEST(PotentialPair, LooserSolveToleranceKeepsTheContact) {
  auto case_with = [](const std::string& tolerance) {
    Config c = test::tc105_case("II");
    if (!tolerance.empty()) c.set_override("shape.potential.solve_tolerance=" + tolerance);
    return c;
  };
  Config cfg = case_with("1e-11"), cfg_loose = case_with("");
  const ShapeTemplate t = build_potential(cfg), t_loose = build_potential(cfg_loose);
  const PotentialGeometry& fine = t.geometry.as<PotentialGeometry>();
  const PotentialGeometry& loose = t_loose.geometry.as<PotentialGeometry>();
  ASSERT_EQ(fine.solve_tolerance, 1e-11);
  ASSERT_EQ(loose.solve_tolerance, 3e-6);  // the case file's value reaches the kernels' geometry
  ASSERT_EQ(loose.solve_tolerance, kPotentialSolveTolerance);  // and the code's default is the same
  ASSERT_EQ(loose.offsets, fine.offsets);
  const double L = fine.bound_radius;
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> U(-1, 1);
  auto unit = [&] { return random_unit(rng, U); };
  auto rotation = [&](double angle) { return Mat3(Eigen::AngleAxisd(angle, unit())); };
  double worst_overlap = 0, worst_normal = 0, worst_point = 0;
  int both = 0;
  std::uint64_t it_fine = 0, it_loose = 0;
  for (int walk = 0; walk < 40; ++walk) {
    const Mat3 Ra = rotation(kPi * U(rng));
    Mat3 Rb = rotation(kPi * U(rng));
    // From apart (bounding spheres 10 % clear of each other) inward, with rotations, so that the
    // walk crosses lobe, edge and face contacts.
    const Vec3 dir = unit();
    Vec3 xb = dir * (2.2 * L);
    const Vec3 drift = -dir * (1.4 * L / 80);
    pairs::PairWarm wf, wl;
    for (int step = 0; step < 80; ++step) {
      xb += drift + unit() * (1e-3 * L);
      Rb = rotation(2e-3) * Rb;
      const pairs::WorldPotential A1 = pairs::posed_potential(fine, Vec3::Zero(), Ra),
                                  B1 = pairs::posed_potential(fine, xb, Rb);
      const pairs::WorldPotential A2 = pairs::posed_potential(loose, Vec3::Zero(), Ra),
                                  B2 = pairs::posed_potential(loose, xb, Rb);
      ContactGeom g1, g2;
      PotentialStats s1, s2;
      const bool t1 = pairs::potential_pair(A1, B1, g1, wf, s1);
      const bool t2 = pairs::potential_pair(A2, B2, g2, wl, s2);
      EXPECT_EQ(s1.nonconverged + s2.nonconverged, 0u);
      it_fine += s1.iterations;
      it_loose += s2.iterations;
      if (t1 != t2) {  // only where the overlap is at round-off of the tolerance
        EXPECT_LT(std::max(t1 ? g1.overlap : 0.0, t2 ? g2.overlap : 0.0), 1e-9 * L) << walk << " " << step;
        continue;
      }
      if (!t1) continue;
      ++both;
      worst_overlap = std::max(worst_overlap, std::abs(g1.overlap - g2.overlap) / L);
      worst_normal = std::max(worst_normal, (g1.normal - g2.normal).norm());
      worst_point = std::max(worst_point, (g1.point - g2.point).norm() / L);
    }
  }
  std::cout << "solve tolerance 3e-6 against 1e-11: " << both << " contacts, worst overlap "
            << worst_overlap << " L, normal " << worst_normal << ", point " << worst_point
            << " L; iterations " << it_loose << " against " << it_fine << "\n";
  EXPECT_GT(both, 1000);
  // Measured: 1.3e-12 L, 8.2e-12 and 7.2e-12 L over 2,098 contacts, 6,364 iterations against 8,002.
  EXPECT_LT(worst_overlap, 1e-10);
  EXPECT_LT(worst_normal, 1e-9);
  EXPECT_LT(worst_point, 1e-10);
  EXPECT_LT(it_loose, it_fine);

  // Against a plane wall (the support point's Newton), a walk into the wall and along it.
  Wall w;
  w.kind = kWallPanel;
  w.origin = Vec3::Zero();
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.v = Vec3::UnitY();
  w.half_u = w.half_v = 1.0;
  double worst_wall = 0;
  int wall_contacts = 0;
  std::uint64_t wit_fine = 0, wit_loose = 0;
  for (int walk = 0; walk < 20; ++walk) {
    Mat3 Ra = rotation(kPi * U(rng));
    Vec3 xa(0.1 * U(rng), 0.1 * U(rng), 1.1 * L);
    pairs::WallWarm wf, wl;
    for (int step = 0; step < 80; ++step) {
      xa += Vec3(1e-3 * L, 0, -0.6 * L / 80);
      Ra = rotation(2e-3) * Ra;
      ContactGeom g1, g2;
      PotentialStats s1, s2;
      const bool t1 = pairs::potential_wall(pairs::posed_potential(fine, xa, Ra), w, g1, wf, s1);
      const bool t2 = pairs::potential_wall(pairs::posed_potential(loose, xa, Ra), w, g2, wl, s2);
      wit_fine += s1.iterations;
      wit_loose += s2.iterations;
      ASSERT_EQ(t1, t2) << walk << " " << step;
      if (!t1) continue;
      ++wall_contacts;
      worst_wall = std::max(worst_wall, contact_difference(g1, g2, L));
    }
  }
  std::cout << "wall: " << wall_contacts << " contacts, worst difference " << worst_wall
            << "; iterations " << wit_loose << " against " << wit_fine << "\n";
  EXPECT_GT(wall_contacts, 500);
  EXPECT_LT(worst_wall, 1e-10);  // measured: 3.9e-15 over 982 contacts
  EXPECT_LT(wit_loose, wit_fine);  // measured: 4,045 iterations against 5,385

  // A sphere posed as a potential has no tolerance of its own: against the loose potential the
  // pair solve takes the potential's (fewer iterations), and the contact stays the same.
  std::uint64_t sit_fine = 0, sit_loose = 0;
  double worst_sphere = 0;
  int sphere_contacts = 0;
  for (int walk = 0; walk < 20; ++walk) {
    const Mat3 Ra = rotation(kPi * U(rng));
    const Vec3 dir = unit();
    pairs::PairWarm wf, wl;
    for (int step = 0; step < 60; ++step) {
      const Vec3 xs = dir * (L + 3e-3) * (1.0 - 0.3 * step / 60.0);
      ContactGeom g1, g2;
      PotentialStats s1, s2;
      const pairs::WorldPotential S = pairs::sphere_potential(xs, 3e-3);
      const bool t1 = pairs::potential_pair(pairs::posed_potential(fine, Vec3::Zero(), Ra), S, g1, wf, s1);
      const bool t2 = pairs::potential_pair(pairs::posed_potential(loose, Vec3::Zero(), Ra), S, g2, wl, s2);
      sit_fine += s1.iterations;
      sit_loose += s2.iterations;
      if (!(t1 && t2)) continue;
      ++sphere_contacts;
      worst_sphere = std::max(worst_sphere, contact_difference(g1, g2, L));
    }
  }
  std::cout << "sphere: " << sphere_contacts << " contacts, worst difference " << worst_sphere
            << "; iterations " << sit_loose << " against " << sit_fine << "\n";
  EXPECT_GT(sphere_contacts, 300);
  EXPECT_LT(worst_sphere, 1e-10);
  EXPECT_LT(sit_loose, sit_fine);

  for (const char* ok : {"1e-12", "1e-4"}) {
    Config c = case_with(ok);
    EXPECT_NO_THROW(build_potential(c)) << ok;
  }
  for (const char* bad : {"0", "1e-13", "1e-3", "-1e-6"}) {
    Config c = case_with(bad);
    EXPECT_THROW(build_potential(c), ConfigError) << bad;
  }
}

// The overlap's line roots in closed form (f is piecewise quadratic along a line) against an
// independent answer: bisection on f itself, 200 halvings. TC105 potentials, rounded cubes with
// k = 0 and 0.3, and a sphere; interior points from deep to within 1e-9 of the size of the surface;
// random directions and directions lying in a plane of the polytope (a term that never switches).
TEST(PotentialPair, LineRootAgainstBisection) {
  Config cfg = test::tc105_case("II");
  const ShapeTemplate t = build_potential(cfg);
  const PotentialGeometry& tc = t.geometry.as<PotentialGeometry>();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  auto unit = [&] { return random_unit(rng, U); };
  auto bisect = [](const WorldPotential& P, const Vec3& x0, const Vec3& u) {
    double lo = 0, hi = (x0 - P.centre).norm() + P.bound;
    for (int i = 0; i < 200; ++i) {
      const double m = 0.5 * (lo + hi);
      (P.eval(x0 + m * u) < 0 ? lo : hi) = m;
    }
    return 0.5 * (lo + hi);
  };
  const Vec3 c(0.01, -0.02, 0.03);
  std::vector<WorldPotential> bodies = {
      pairs::posed_potential(tc, c, Mat3(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()))),
      test::cube(d, r, 0.0, c, rot(0.4, Vec3(1, 1, 0))), test::cube(d, r, 0.3, c, rot(1.1, Vec3(0, 1, 2))),
      pairs::sphere_potential(c, 0.7)};
  int checked = 0, shallow = 0, in_plane = 0;
  double worst = 0;
  for (const WorldPotential& P : bodies) {
    const double L = P.bound;
    for (int k = 0; k < 3000; ++k) {
      // An interior point: a random point of the bounding ball, or a point just under the surface.
      Vec3 x0 = c + L * U(rng) * unit();
      if (k % 3 == 0) {
        const Vec3 dir = unit();
        const double s = bisect(P, c, dir);
        x0 = c + dir * (s * (1.0 - std::pow(10.0, -9.0 + 8.0 * (0.5 + 0.5 * U(rng)))));
      }
      if (!(P.eval(x0) < 0)) continue;
      Vec3 u = unit();
      if (k % 5 == 1 && P.n > 0) {  // in the plane of a face: b_i = 0 for that plane
        const Vec3& n = P.nrm[static_cast<int>(rng() % static_cast<unsigned>(P.n))];
        u = (u - u.dot(n) * n).normalized();
        ++in_plane;
      }
      const double s = pairs::potential_line_root(P, x0, u);
      const double ref = bisect(P, x0, u);
      // Both answers are limited by the rounding of f (about eps L^2) over its slope at the root.
      Vec3 g;
      P.eval(x0 + ref * u, &g);
      const double slope = std::max(g.dot(u), 1e-300);
      const double tol = 1e-12 * L + 64 * 2.2e-16 * L * L / slope;
      ASSERT_NEAR(s, ref, tol) << "body with " << P.n << " planes, k = " << P.k << ", point " << k;
      worst = std::max(worst, std::abs(s - ref) / L);
      ++checked;
      if (ref < 1e-6 * L) ++shallow;
    }
  }
  std::cout << "line roots: " << checked << " checked (" << shallow << " within 1e-6 of the size, "
            << in_plane << " in a face's plane), worst |s - bisection| = " << worst << " of the size\n";
  EXPECT_GT(checked, 5000);
  EXPECT_GT(shallow, 200);
  // A point outside: no root to find.
  EXPECT_EQ(pairs::potential_line_root(bodies[0], c + Vec3(3 * bodies[0].bound, 0, 0), Vec3::UnitX()), 0.0);
}

}  // namespace
}  // namespace ss
