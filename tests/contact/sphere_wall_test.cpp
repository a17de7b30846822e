// Sphere against the analytic walls: rectangular panel, circular disk, cylinder shell. The wall
// point nearest to the sphere centre is found by hand (face, edge, corner, rim); the contact is
// there when that distance d is below r, with overlap delta = r - d, normal n from the nearest
// point to the centre (the wall is B, the sphere A), and the contact point in the middle of the
// overlap: the overlap lies between the wall point q and the sphere's deepest point c - r n =
// q - delta n, so the point is q - n delta / 2 (as for two spheres, where it is B's surface point
// minus n delta / 2). Walls are two-sided.
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/sphere_wall.h"
#include "contact/wall.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

using ss::ContactGeom;
using ss::Mat3;
using ss::Vec3;
using ss::Wall;
using ss::pairs::sphere_cylinder;
using ss::pairs::sphere_disk;
using ss::pairs::sphere_panel;

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

/// Expected contact from the hand-found nearest point q: d = |c - q|, n = (c - q)/d, point in the
/// middle of q and the sphere's deepest point c - r n.
void expect_contact(const ContactGeom& g, const Vec3& c, double r, const Vec3& q,
                    double tol = 1e-15) {
  const double d = (c - q).norm();
  const Vec3 n = (c - q) / d;
  EXPECT_NEAR(g.overlap, r - d, tol);
  expect_vec_near(g.normal, n, 1e-12);
  expect_vec_near(g.point, 0.5 * (q + (c - r * n)), tol);
  EXPECT_NEAR(g.r_eff, r, 0.0);
}

/// Panel centred at o with normal z, u = x, v = y, half extents 0.5 x 0.3.
Wall panel(const Vec3& o) {
  Wall w;
  w.kind = ss::kWallPanel;
  w.origin = o;
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.v = Vec3::UnitY();
  w.half_u = 0.5;
  w.half_v = 0.3;
  return w;
}

// ------------------------------------------------------------------------------ panel

// Over the face: nearest point is the foot of the perpendicular, overlap r - h, normal = +n.
TEST(SpherePanel, FaceContact) {
  const Vec3 o(1, 2, 3);
  const Wall w = panel(o);
  const double r = 0.1;
  const Vec3 c = o + Vec3(0.2, -0.1, 0.0625);
  ContactGeom g;
  ASSERT_TRUE(sphere_panel(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.0375, 1e-15);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-14);
  expect_vec_near(g.point, Vec3(1.2, 1.9, 3.0 - 0.5 * 0.0375), 1e-15);  // deepest z 2.9625
}

// Behind the panel (two-sided): the normal is -n and the overlap the same.
TEST(SpherePanel, BehindThePanelTheNormalFlips) {
  const Vec3 o(1, 2, 3);
  const Wall w = panel(o);
  const double r = 0.1;
  const Vec3 c = o + Vec3(0.2, -0.1, -0.0625);
  ContactGeom g;
  ASSERT_TRUE(sphere_panel(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.0375, 1e-15);
  expect_vec_near(g.normal, -Vec3::UnitZ(), 1e-14);
  expect_vec_near(g.point, Vec3(1.2, 1.9, 3.0 + 0.5 * 0.0375), 1e-15);  // deepest z 3.0375
}

// Past the edge u = +half_u: the nearest point is on the edge, (0.5, b, 0) in panel
// coordinates; centre offset (0.03, 0, 0.04) from it: d = 0.05, n = (0.6, 0, 0.8).
TEST(SpherePanel, EdgeContactUsesTheNearestPointOnTheEdge) {
  const Vec3 o(1, 2, 3);
  const Wall w = panel(o);
  const double r = 0.1;
  const Vec3 q = o + Vec3(0.5, 0.1, 0);
  const Vec3 c = q + Vec3(0.03, 0, 0.04);
  ContactGeom g;
  ASSERT_TRUE(sphere_panel(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-15);
  expect_vec_near(g.normal, Vec3(0.6, 0, 0.8), 1e-14);
  expect_vec_near(g.point, q - 0.025 * Vec3(0.6, 0, 0.8), 1e-15);
  // Past the edge v = -half_v, from below.
  const Vec3 q2 = o + Vec3(-0.2, -0.3, 0);
  const Vec3 c2 = q2 + Vec3(0, -0.048, -0.064);  // d = 0.08
  ASSERT_TRUE(sphere_panel(c2, r, w, g));
  EXPECT_NEAR(g.overlap, 0.02, 1e-15);
  expect_vec_near(g.normal, Vec3(0, -0.6, -0.8), 1e-14);
  expect_contact(g, c2, r, q2);
}

// Beyond a corner: the nearest point is the corner; offset (0.02, 0.04, 0.04), d = 0.06,
// n = (1, 2, 2) / 3.
TEST(SpherePanel, CornerContact) {
  const Vec3 o(1, 2, 3);
  const Wall w = panel(o);
  const double r = 0.1;
  const Vec3 q = o + Vec3(0.5, 0.3, 0);
  const Vec3 c = q + Vec3(0.02, 0.04, 0.04);
  ContactGeom g;
  ASSERT_TRUE(sphere_panel(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.04, 1e-15);
  expect_vec_near(g.normal, Vec3(1, 2, 2) / 3.0, 1e-14);
  expect_vec_near(g.point, q - 0.02 * Vec3(1, 2, 2) / 3.0, 1e-15);
}

// Just apart: at h = r(1 + 1e-9) over the face, at distance r(1 + 1e-9) from an edge (while
// |h| < r), and beyond a corner (each coordinate within r, distance above r): no contact.
// Slightly closer over the face: contact.
TEST(SpherePanel, JustApart) {
  const Wall w = panel(Vec3::Zero());
  const double r = 0.1;
  ContactGeom g;
  EXPECT_FALSE(sphere_panel(Vec3(0.1, 0.1, r * (1 + 1e-9)), r, w, g));
  EXPECT_FALSE(sphere_panel(Vec3(0.1, 0.1, -r * (1 + 1e-9)), r, w, g));
  EXPECT_TRUE(sphere_panel(Vec3(0.1, 0.1, r * (1 - 1e-9)), r, w, g));
  EXPECT_NEAR(g.overlap, r * 1e-9, 1e-17);
  EXPECT_FALSE(sphere_panel(Vec3(0.5 + 0.6 * r * (1 + 1e-9), 0, 0.8 * r * (1 + 1e-9)), r, w, g));
  EXPECT_TRUE(sphere_panel(Vec3(0.5 + 0.6 * r * (1 - 1e-9), 0, 0.8 * r * (1 - 1e-9)), r, w, g));
  EXPECT_FALSE(sphere_panel(Vec3(0.5 + 0.06, 0.3 + 0.06, 0.06), r, w, g));  // d = 0.104
  EXPECT_FALSE(sphere_panel(Vec3(0.5 + 0.2, 0, 0), r, w, g));              // in plane, far
}

// A panel in a general orientation gives the rotated result of the axis-aligned one.
TEST(SpherePanel, RotatedPanelGivesTheRotatedContact) {
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  const Vec3 o(0.3, -0.1, 0.2);
  Wall w = panel(Vec3::Zero());
  Wall wr = w;
  wr.origin = o;
  wr.normal = R * w.normal;
  wr.u = R * w.u;
  wr.v = R * w.v;
  const double r = 0.1;
  // Edge contact of EdgeContactUsesTheNearestPointOnTheEdge, in panel coordinates.
  const Vec3 q = Vec3(0.5, 0.1, 0), c = q + Vec3(0.03, 0, 0.04);
  ContactGeom g;
  ASSERT_TRUE(sphere_panel(o + R * c, r, wr, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-14);
  expect_vec_near(g.normal, R * Vec3(0.6, 0, 0.8), 1e-13);
  expect_vec_near(g.point, o + R * (q - 0.025 * Vec3(0.6, 0, 0.8)), 1e-14);
}

// A plane is the limit of a sphere of infinite radius: a sphere against a panel and the same
// sphere against a sphere of radius R whose surface is tangent to the panel at the nearest point
// give the same overlap, normal and contact point up to O(delta^2 / R).
TEST(SpherePanel, ContactAgreesWithTheLargeSphereLimit) {
  const Wall w = panel(Vec3(1, 2, 3));
  const double r = 0.1, big = 1e4;
  const Vec3 c = Vec3(1.1, 2.05, 3.07);  // delta = 0.03 over the face
  ContactGeom gp, gs;
  ASSERT_TRUE(sphere_panel(c, r, w, gp));
  const Vec3 cb = Vec3(1.1, 2.05, 3.0 - big);  // big sphere below, touching the plane z = 3
  ASSERT_TRUE(ss::pairs::sphere_sphere(c, r, cb, big, gs));
  EXPECT_NEAR(gp.overlap, gs.overlap, 1e-10);
  expect_vec_near(gp.normal, gs.normal, 1e-12);
  expect_vec_near(gp.point, gs.point, 1e-9);
  // The point lies inside both bodies: within r of the sphere centre and behind the wall face.
  EXPECT_LT((gp.point - c).norm(), r);
  EXPECT_LT((gp.point - w.origin).dot(w.normal), 0.0);
}

// ------------------------------------------------------------------------------ disk

Wall disk(const Vec3& o, const Vec3& n, double radius) {
  Wall w;
  w.kind = ss::kWallDisk;
  w.origin = o;
  w.normal = n;
  w.radius = radius;
  return w;
}

// Face contact inside the radius: nearest point is the foot of the perpendicular.
TEST(SphereDisk, FaceContactAndTwoSided) {
  const Vec3 o(0.1, 0.2, -0.3);
  const Wall w = disk(o, Vec3::UnitZ(), 0.5);
  const double r = 0.1;
  ContactGeom g;
  const Vec3 c = o + Vec3(0.3, -0.2, 0.07);  // in-plane radius 0.36 < 0.5
  ASSERT_TRUE(sphere_disk(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.03, 1e-15);
  expect_vec_near(g.normal, Vec3::UnitZ(), 1e-14);
  expect_vec_near(g.point, o + Vec3(0.3, -0.2, -0.015), 1e-15);  // between z = 0 and -0.03
  ASSERT_TRUE(sphere_disk(o + Vec3(0.3, -0.2, -0.07), r, w, g));
  expect_vec_near(g.normal, -Vec3::UnitZ(), 1e-14);
  EXPECT_NEAR(g.overlap, 0.03, 1e-15);
}

// Beyond the radius: the nearest point is on the rim circle, R (cos phi, sin phi, 0); centre at
// in-plane radius R + 0.03 and height 0.04: d = 0.05, n = (0.6 cos phi, 0.6 sin phi, 0.8).
TEST(SphereDisk, RimContactBeyondTheRadius) {
  const Vec3 o(0.1, 0.2, -0.3);
  const double R = 0.5, r = 0.1, phi = 2.2;
  const Wall w = disk(o, Vec3::UnitZ(), R);
  const Vec3 e(std::cos(phi), std::sin(phi), 0);
  const Vec3 q = o + R * e;
  const Vec3 c = o + (R + 0.03) * e + Vec3(0, 0, 0.04);
  ContactGeom g;
  ASSERT_TRUE(sphere_disk(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-15);
  expect_vec_near(g.normal, 0.6 * e + Vec3(0, 0, 0.8), 1e-14);
  expect_vec_near(g.point, q - 0.025 * (0.6 * e + Vec3(0, 0, 0.8)), 1e-15);
  // Just apart at the rim: distance r (1 + 1e-9) from the rim point, height below r.
  const Vec3 c_far = q + r * (1 + 1e-9) * (0.6 * e + Vec3(0, 0, 0.8));
  EXPECT_FALSE(sphere_disk(c_far, r, w, g));
  const Vec3 c_near = q + r * (1 - 1e-9) * (0.6 * e + Vec3(0, 0, 0.8));
  EXPECT_TRUE(sphere_disk(c_near, r, w, g));
  EXPECT_FALSE(sphere_disk(o + (R + 0.11) * e, r, w, g));  // in the plane, past the rim
}

// A tilted disk: normal (0, 0.6, 0.8); the same rim geometry in its own frame.
TEST(SphereDisk, TiltedDiskRim) {
  const Vec3 n(0, 0.6, 0.8), e(1, 0, 0);  // e in the disk plane
  const double R = 0.2, r = 0.05;
  const Wall w = disk(Vec3::Zero(), n, R);
  const Vec3 q = R * e;
  const Vec3 off = 0.01 * e + 0.02 * n;  // d = sqrt(5) 0.01
  ContactGeom g;
  ASSERT_TRUE(sphere_disk(q + off, r, w, g));
  expect_contact(g, q + off, r, q, 1e-14);
  EXPECT_NEAR(g.overlap, r - std::sqrt(5.0) * 0.01, 1e-15);
}

// ------------------------------------------------------------------------------ cylinder

/// Axis z through o, radius 0.5, from axial -0.2 to 0.4.
Wall cylinder(const Vec3& o) {
  Wall w;
  w.kind = ss::kWallCylinder;
  w.origin = o;
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.radius = 0.5;
  w.axial_min = -0.2;
  w.axial_max = 0.4;
  return w;
}

// From inside: centre at radius 0.45 (r = 0.1): overlap 0.05, the nearest wall point is at
// radius 0.5 in the same direction and the normal points inward, toward the axis; the overlap
// spans radii 0.5 to 0.55, its middle is at 0.525.
TEST(SphereCylinder, FromInsideNormalPointsToTheAxis) {
  const Vec3 o(0.2, -0.1, 1.0);
  const Wall w = cylinder(o);
  const double r = 0.1, phi = -0.9;
  const Vec3 e(std::cos(phi), std::sin(phi), 0);
  const Vec3 c = o + 0.45 * e + Vec3(0, 0, 0.1);
  ContactGeom g;
  ASSERT_TRUE(sphere_cylinder(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-15);
  expect_vec_near(g.normal, -e, 1e-14);
  expect_vec_near(g.point, o + 0.525 * e + Vec3(0, 0, 0.1), 1e-15);
}

// From outside: centre at radius 0.56: overlap 0.04 (radii 0.46 to 0.5), outward normal.
TEST(SphereCylinder, FromOutsideNormalPointsAway) {
  const Vec3 o(0.2, -0.1, 1.0);
  const Wall w = cylinder(o);
  const double r = 0.1, phi = 2.5;
  const Vec3 e(std::cos(phi), std::sin(phi), 0);
  const Vec3 c = o + 0.56 * e + Vec3(0, 0, -0.15);
  ContactGeom g;
  ASSERT_TRUE(sphere_cylinder(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.04, 1e-14);
  expect_vec_near(g.normal, e, 1e-14);
  expect_vec_near(g.point, o + 0.48 * e + Vec3(0, 0, -0.15), 1e-14);
}

// Beyond axial_max the nearest point is on the rim circle (radius 0.5, axial 0.4). From outside:
// offset (0.04 e, 0.03): d = 0.05, n = 0.8 e + 0.6 z. From inside: offset (-0.04 e, 0.03).
// Below axial_min likewise, toward -z.
TEST(SphereCylinder, NearTheRimTheNearestPointIsOnTheRimCircle) {
  const Vec3 o(0.2, -0.1, 1.0);
  const Wall w = cylinder(o);
  const double r = 0.1, phi = 0.4;
  const Vec3 e(std::cos(phi), std::sin(phi), 0), z = Vec3::UnitZ();
  const Vec3 q = o + 0.5 * e + 0.4 * z;
  ContactGeom g;
  ASSERT_TRUE(sphere_cylinder(q + 0.04 * e + 0.03 * z, r, w, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-14);
  expect_vec_near(g.normal, 0.8 * e + 0.6 * z, 1e-13);
  expect_vec_near(g.point, q - 0.025 * (0.8 * e + 0.6 * z), 1e-14);
  ASSERT_TRUE(sphere_cylinder(q - 0.04 * e + 0.03 * z, r, w, g));
  EXPECT_NEAR(g.overlap, 0.05, 1e-14);
  expect_vec_near(g.normal, -0.8 * e + 0.6 * z, 1e-13);
  const Vec3 qb = o + 0.5 * e - 0.2 * z;
  ASSERT_TRUE(sphere_cylinder(qb + 0.048 * e - 0.064 * z, r, w, g));  // d = 0.08
  EXPECT_NEAR(g.overlap, 0.02, 1e-14);
  expect_vec_near(g.normal, 0.6 * e - 0.8 * z, 1e-13);
  expect_contact(g, qb + 0.048 * e - 0.064 * z, r, qb, 1e-14);
}

// Just apart: radial gap r (1 + 1e-9) outside and inside; beyond the rim with both offsets
// within r but the distance above r (0.061, 0.081: d = 0.1014); beyond the axial end by more
// than r.
TEST(SphereCylinder, JustApart) {
  const Wall w = cylinder(Vec3::Zero());
  const double r = 0.1;
  const Vec3 e = Vec3(3, 4, 0) / 5.0, z = Vec3::UnitZ();
  ContactGeom g;
  EXPECT_FALSE(sphere_cylinder((0.5 + r * (1 + 1e-9)) * e, r, w, g));
  EXPECT_FALSE(sphere_cylinder((0.5 - r * (1 + 1e-9)) * e, r, w, g));
  EXPECT_TRUE(sphere_cylinder((0.5 + r * (1 - 1e-9)) * e, r, w, g));
  EXPECT_TRUE(sphere_cylinder((0.5 - r * (1 - 1e-9)) * e, r, w, g));
  EXPECT_FALSE(sphere_cylinder(0.581 * e + 0.461 * z, r, w, g));
  EXPECT_FALSE(sphere_cylinder(0.5 * e + (0.4 + r * (1 + 1e-9)) * z, r, w, g));
  EXPECT_FALSE(sphere_cylinder(0.5 * e - (0.2 + r * (1 + 1e-9)) * z, r, w, g));
  EXPECT_TRUE(sphere_cylinder(0.5 * e + (0.4 + r * (1 - 1e-9)) * z, r, w, g));
  EXPECT_FALSE(sphere_cylinder(Vec3(0, 0, 0.1), r, w, g));  // on the axis, far inside
}

// A cylinder with a tilted axis: the same from-inside geometry in its frame.
TEST(SphereCylinder, TiltedAxis) {
  const Mat3 R = Eigen::AngleAxisd(0.8, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  Wall w = cylinder(Vec3(1, 2, 3));
  w.normal = R * Vec3::UnitZ();
  w.u = R * Vec3::UnitX();
  const double r = 0.1;
  const Vec3 e = R * Vec3(0, 1, 0);
  const Vec3 c = w.origin + 0.43 * e + 0.3 * w.normal;
  ContactGeom g;
  ASSERT_TRUE(sphere_cylinder(c, r, w, g));
  EXPECT_NEAR(g.overlap, 0.03, 1e-14);
  expect_vec_near(g.normal, -e, 1e-13);
  expect_contact(g, c, r, w.origin + 0.5 * e + 0.3 * w.normal, 1e-14);
}

// ------------------------------------------------------------------------------ wall_distance

// wall_distance (used by the broad phase) and the kernels agree: wherever a kernel reports a
// contact, the distance to the wall is r - overlap and the nearest point is point + n overlap/2;
// wherever the distance is below r (and not zero), the kernel reports a contact.
TEST(SphereWallDistance, AgreesWithTheKernelsOverlap) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Wall walls[3];
  walls[0] = panel(Vec3(0.1, 0.2, 0.3));
  walls[0].normal = Vec3(0, 0.6, 0.8);
  walls[0].u = Vec3(1, 0, 0);
  walls[0].v = Vec3(0, 0.8, -0.6);
  walls[1] = disk(Vec3(0.1, 0.2, 0.3), Vec3(0.6, 0, 0.8), 0.4);
  walls[2] = cylinder(Vec3(0.1, 0.2, 0.3));
  int contacts[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const Wall& w = walls[k];
    for (int i = 0; i < 20000; ++i) {
      const Vec3 c = w.origin + 0.6 * Vec3(U(rng), U(rng), U(rng));
      const double r = 0.05 + 0.1 * (0.5 + 0.5 * U(rng));
      ContactGeom g;
      const bool hit = k == 0 ? sphere_panel(c, r, w, g)
                       : k == 1 ? sphere_disk(c, r, w, g)
                                : sphere_cylinder(c, r, w, g);
      const double d = ss::wall_distance(w, c);
      if (hit) {
        ++contacts[k];
        EXPECT_NEAR(d, r - g.overlap, 1e-14) << "wall " << k << " at " << c.transpose();
        expect_vec_near(ss::wall_closest_point(w, c), g.point + 0.5 * g.overlap * g.normal,
                        1e-14);
      } else {
        EXPECT_GE(d, r * (1 - 1e-14)) << "wall " << k << " at " << c.transpose();
      }
    }
  }
  // The sampling did reach each wall many times.
  for (int k = 0; k < 3; ++k) EXPECT_GT(contacts[k], 200) << "wall " << k;
}

}  // namespace
