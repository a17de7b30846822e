// Potential particles against the walls (panel, disk, cylinder): a k = 1 potential reproduces the
// sphere-wall kernels exactly (face, edge, corner, rim, inside and outside the cylinder); rounded
// cubes (k = 0: Minkowski sums, see potential_pair_test.cpp) against hand-computed overlaps.
#include "contact/pairs/potential_contact.h"
#include "contact/pairs/sphere_wall.h"
#include "support/potential_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ss {
namespace {

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

bool wall(const pairs::WorldPotential& A, const Wall& w, ContactGeom& g) {
  pairs::WallWarm warm;
  pairs::PotentialStats st;
  return pairs::potential_wall(A, w, g, warm, st);
}

Wall panel() {
  Wall w;
  w.kind = kWallPanel;
  w.origin = Vec3(1, 2, 3);
  w.normal = Vec3(0, 0.6, 0.8);
  w.u = Vec3(1, 0, 0);
  w.v = Vec3(0, 0.8, -0.6);
  w.half_u = 0.5;
  w.half_v = 0.3;
  return w;
}
Wall disk() {
  Wall w;
  w.kind = kWallDisk;
  w.origin = Vec3(0.1, 0.2, -0.3);
  w.normal = Vec3(0, 0.6, 0.8);
  w.radius = 0.4;
  return w;
}
Wall cylinder() {
  Wall w;
  w.kind = kWallCylinder;
  w.origin = Vec3(0.2, -0.1, 1.0);
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.radius = 0.5;
  w.axial_min = -0.2;
  w.axial_max = 0.4;
  return w;
}

// Random sphere centres near each wall: the potential kernel and the sphere kernel agree on
// contact, overlap, normal, point and R*.
TEST(PotentialWall, SpheresReproduceTheSphereWallKernels) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Wall walls[3] = {panel(), disk(), cylinder()};
  const double r = 0.1;
  int agree = 0;
  for (const Wall& w : walls)
    for (int i = 0; i < 400; ++i) {
      Vec3 c = w.origin + 0.7 * Vec3(U(rng), U(rng), U(rng));
      if (w.kind == kWallCylinder) {
        const double phi = 3 * U(rng), rho = 0.5 + 0.15 * U(rng);
        c = w.origin + Vec3(rho * std::cos(phi), rho * std::sin(phi), 0.35 * U(rng) + 0.1);
      } else {
        c = w.origin + 0.6 * w.normal.cross(Vec3(U(rng), U(rng), U(rng))) + 0.12 * U(rng) * w.normal;
      }
      ContactGeom gs, gp;
      const bool ts = w.kind == kWallPanel  ? pairs::sphere_panel(c, r, w, gs)
                      : w.kind == kWallDisk ? pairs::sphere_disk(c, r, w, gs)
                                            : pairs::sphere_cylinder(c, r, w, gs);
      const bool tp = wall(pairs::sphere_potential(c, r), w, gp);
      if (std::abs(wall_distance(w, c) - r) < 1e-9) continue;  // grazing: either answer
      ASSERT_EQ(ts, tp) << "wall " << int(w.kind) << " sample " << i;
      if (!ts) continue;
      ++agree;
      EXPECT_NEAR(gp.overlap, gs.overlap, 1e-10);
      expect_vec_near(gp.normal, gs.normal, 1e-7);
      expect_vec_near(gp.point, gs.point, 1e-9);
      EXPECT_NEAR(gp.r_eff, gs.r_eff, 1e-15);
    }
  EXPECT_GT(agree, 300);
}

// A rounded cube face down on a horizontal panel, also hanging over the panel's edge: the face
// overlap; corner down (the corner sphere of radius r); edge down over the panel's edge, crossed
// (a cylinder of radius r across the panel edge line: overlap r - distance).
TEST(PotentialWall, CubeOnAPanel) {
  Wall w;
  w.kind = kWallPanel;
  w.half_u = 1.0;
  w.half_v = 1.0;
  const double d = 0.5, r = 0.1;
  ContactGeom g;
  ASSERT_TRUE(wall(test::cube(d, r, 0.01, Vec3(0.2, 0.1, 0.57)), w, g));
  EXPECT_NEAR(g.overlap, 0.03, 1e-7);  // k = 0.01 curves the face by < 1e-7 at its centre
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-9);
  ASSERT_TRUE(wall(test::cube(d, r, 0, Vec3(1.3, 0.1, 0.57)), w, g));  // centre beyond the edge
  EXPECT_NEAR(g.overlap, 0.03, 1e-12);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-12);
  EXPECT_LE(g.point.x(), 1.0 + 1e-12);
  const Mat3 R = Eigen::Quaterniond::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ()).toRotationMatrix();
  ASSERT_TRUE(wall(test::cube(d, r, 0, Vec3(-0.3, 0.4, d * std::sqrt(3.0) + r - 0.02), R), w, g));
  EXPECT_NEAR(g.overlap, 0.02, 1e-10);
  expect_vec_near(g.point, Vec3(-0.3, 0.4, -0.01), 1e-9);
  // Edge down along y, straddling the panel edge x = 1 (the rounded edge's axis at x = 1.03,
  // height 0.06 above the plane: distance to the panel edge line sqrt(0.03^2 + 0.06^2)).
  const Mat3 Ry = Eigen::AngleAxisd(kPi / 4, Vec3::UnitY()).toRotationMatrix();
  const Vec3 xa(1.03, 0, 0.06 + d * std::sqrt(2.0));
  ASSERT_TRUE(wall(test::cube(d, r, 0, xa, Ry), w, g));
  const double dist = std::sqrt(0.03 * 0.03 + 0.06 * 0.06);
  EXPECT_NEAR(g.overlap, r - dist, 1e-9);
  expect_vec_near(g.normal, Vec3(0.03, 0, 0.06) / dist, 1e-7);
}

// Inside the cylinder, a face against the wall: overlap from the face position; from outside
// likewise, the normal outward; a disk rim against a corner.
TEST(PotentialWall, CubeInAndOutsideTheCylinderAndOnADiskRim) {
  const Wall w = cylinder();
  const double d = 0.05, r = 0.01;
  ContactGeom g;
  // Inside: centre at radius 0.5 - 0.06 + 0.004 (face at radius 0.504 at its middle).
  ASSERT_TRUE(wall(test::cube(d, r, 0, w.origin + Vec3(0.444, 0, 0.1)), w, g));
  // The flat face (y in [-0.06, 0.06] at x = 0.504) cuts the circle: deepest at its middle.
  EXPECT_NEAR(g.overlap, 0.004, 1e-9);
  expect_vec_near(g.normal, -Vec3::UnitX(), 1e-9);
  ASSERT_TRUE(wall(test::cube(d, r, 0, w.origin + Vec3(0, 0.556, 0.1)), w, g));  // outside
  expect_vec_near(g.normal, Vec3::UnitY(), 1e-9);
  EXPECT_GT(g.overlap, 0.004 - 1e-9);  // the circle bulges into the flat face: at least 0.004
  EXPECT_LT(g.overlap, 0.004 + 0.06 * 0.06 / (2 * 0.5) + 1e-9);
  // Disk rim: a cube corner (sphere of radius r about the inner corner) beside the rim.
  Wall dk;
  dk.kind = kWallDisk;
  dk.radius = 0.3;
  const Vec3 corner = Vec3(0.3, 0, 0) + 0.008 * Vec3(0.6, 0, 0.8);
  ASSERT_TRUE(wall(test::cube(d, r, 0, corner + Vec3(d, d, d)), dk, g));
  EXPECT_NEAR(g.overlap, r - 0.008, 1e-9);
  expect_vec_near(g.normal, Vec3(0.6, 0, 0.8), 1e-7);
  EXPECT_FALSE(wall(test::cube(d, r, 0, Vec3(0.3 + 0.011 + d, d, d)), dk, g));
}

// The wall minimum on the shell runs Newton from the last step's point q* (its angle is the
// parameter's origin): from a stale q* up to nearly half a turn away (the rational parameter
// tan(phi / 2) at 14) it ends on the contact of a cold start, inside and outside the cylinder.
TEST(PotentialWall, CylinderContactIsTheSameFromAStaleWarmStart) {
  const Wall w = cylinder();
  const double d = 0.05, r = 0.01;
  const Mat3 R = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (const Vec3& rel : {Vec3(0.45, 0.03, 0.1), Vec3(-0.05, 0.545, 0.15)}) {
    const pairs::WorldPotential A = test::cube(d, r, 0.3, w.origin + rel, R);
    ContactGeom cold;
    ASSERT_TRUE(wall(A, w, cold)) << rel.transpose();
    for (const double phi : {0.3, -1.2, 2.0, -2.9, 3.0}) {
      const Vec3 q = w.origin + Eigen::AngleAxisd(phi, w.normal) * (cold.point - w.origin);
      pairs::WallWarm warm;
      warm.q = q;
      warm.valid = true;
      pairs::PotentialStats st;
      ContactGeom g;
      ASSERT_TRUE(pairs::potential_wall(A, w, g, warm, st)) << phi;
      EXPECT_NEAR(g.overlap, cold.overlap, 1e-10) << phi;
      expect_vec_near(g.normal, cold.normal, 1e-8);
      expect_vec_near(g.point, cold.point, 1e-9);
    }
  }
}

}  // namespace
}  // namespace ss
