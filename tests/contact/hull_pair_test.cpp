// Hull contacts against hand-computed answers: face on face (the manifold's four corners),
// offset faces (the corners of the overlap), vertex on face, crossed edges, a sphere at a face, an
// edge and a vertex; A and B swapped; force continuous as a face tilts out of the manifold; a
// face on a panel, a TC105 hull on a panel (the clump's three sphere contacts), a corner against
// the inside of a cylinder; a panel corner pressing into a face and sliding out over its edge, a
// face on a panel smaller than itself.
#include "contact/pairs/hull_contact.h"
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/sphere_wall.h"
#include "support/hull_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace ss {
namespace {

using pairs::HullContacts;
using pairs::HullStats;
using pairs::PosedHull;

const double a = 2e-3, r = 0.5e-3;

const HullGeometry& cube_geometry() {
  static const ShapeTemplate t = test::hull_cube(a, r);
  return t.geometry.as<HullGeometry>();
}

PosedHull cube_at(const Vec3& x, const Mat3& R = Mat3::Identity()) {
  return pairs::posed_hull(cube_geometry(), x, R);
}

Mat3 rot(double angle, const Vec3& axis) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

/// The contacts sorted by point (x, then y, each to 1 nm) for comparison.
std::vector<ContactGeom> sorted(const HullContacts& c) {
  std::vector<ContactGeom> v(c.c, c.c + c.n);
  auto key = [](double u) { return std::llround(u * 1e9); };
  std::sort(v.begin(), v.end(), [&](const ContactGeom& p, const ContactGeom& q) {
    return key(p.point.x()) != key(q.point.x()) ? key(p.point.x()) < key(q.point.x())
                                                : key(p.point.y()) < key(q.point.y());
  });
  return v;
}

// Two cubes face on face, cores 2 r - delta apart: four contacts at the corners, each of overlap
// delta, normal +z (B below, A above), points in the middle of the overlap.
TEST(HullPair, FaceOnFaceGivesFourCorners) {
  const double delta = 1e-5, z = a + 2 * r - delta;
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_hull(cube_at(Vec3(0, 0, z)), cube_at(Vec3::Zero()), c, st));
  ASSERT_EQ(c.n, 4);
  EXPECT_EQ(st.manifolds, 1u);
  for (const ContactGeom& g : sorted(c)) {
    EXPECT_NEAR(g.overlap, delta, 1e-15);
    EXPECT_NEAR(g.normal.z(), 1.0, 1e-14);
    EXPECT_NEAR(std::abs(g.point.x()), a / 2, 1e-15);
    EXPECT_NEAR(std::abs(g.point.y()), a / 2, 1e-15);
    EXPECT_NEAR(g.point.z(), z / 2, 1e-15);
    EXPECT_NEAR(g.r_eff, r / 2, 1e-18);
  }
}

// The upper cube shifted by (0.6 a, 0.3 a): the contacts are the corners of the overlap of the
// two squares, x in {0.1 a, 0.5 a}, y in {-0.2 a, 0.5 a}.
TEST(HullPair, OffsetFacesGiveTheCornersOfTheOverlap) {
  const double delta = 2e-5, z = a + 2 * r - delta;
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_hull(cube_at(Vec3(0.6 * a, 0.3 * a, z)), cube_at(Vec3::Zero()), c, st));
  ASSERT_EQ(c.n, 4);
  const auto v = sorted(c);
  const double xs[4] = {0.1 * a, 0.1 * a, 0.5 * a, 0.5 * a}, ys[4] = {-0.2 * a, 0.5 * a, -0.2 * a, 0.5 * a};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(v[i].point.x(), xs[i], 1e-15);
    EXPECT_NEAR(v[i].point.y(), ys[i], 1e-15);
    EXPECT_NEAR(v[i].overlap, delta, 1e-15);
  }
}

// A cube standing on a corner above a face: the corner (at height h0 below A's centre) and the
// face plane z = a / 2 of B; overlap 2 r - gap, normal +z, point under the corner.
TEST(HullPair, VertexOnFace) {
  // Rotate so that the body diagonal (1, 1, 1) points down.
  const Mat3 R = Eigen::Quaterniond::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ()).toRotationMatrix();
  const double half_diag = std::sqrt(3.0) * a / 2, delta = 3e-5;
  const double z = a / 2 + 2 * r - delta + half_diag;
  const Vec3 xa(0.2e-3, -0.1e-3, z);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_hull(cube_at(xa, R), cube_at(Vec3::Zero()), c, st));
  ASSERT_EQ(c.n, 1);
  EXPECT_NEAR(c.c[0].overlap, delta, 1e-12);
  EXPECT_NEAR(c.c[0].normal.z(), 1.0, 1e-12);
  EXPECT_NEAR(c.c[0].point.x(), xa.x(), 1e-12);
  EXPECT_NEAR(c.c[0].point.y(), xa.y(), 1e-12);
  EXPECT_NEAR(c.c[0].point.z(), a / 2 + r - delta / 2, 1e-12);
  EXPECT_EQ(st.mpr_fallbacks, 0u);
}

// A's lowest edge along x (cube turned 45 deg about x), B's highest along y (45 deg about y):
// crossed edges, gap (zA - a / sqrt 2) - a / sqrt 2, point at the crossing.
TEST(HullPair, CrossedEdges) {
  const double e = a / std::sqrt(2.0), delta = 4e-5, z = 2 * e + 2 * r - delta;
  const Vec3 xa(0.1e-3, 0.2e-3, z);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_hull(cube_at(xa, rot(kPi / 4, Vec3::UnitX())),
                               cube_at(Vec3::Zero(), rot(kPi / 4, Vec3::UnitY())), c, st));
  ASSERT_EQ(c.n, 1);
  EXPECT_NEAR(c.c[0].overlap, delta, 1e-12);
  EXPECT_NEAR(c.c[0].normal.z(), 1.0, 1e-12);
  EXPECT_NEAR(c.c[0].point.x(), 0.0, 1e-12);  // B's edge runs along y at x = 0
  EXPECT_NEAR(c.c[0].point.y(), xa.y(), 1e-12);  // A's edge runs along x at y = ya
  EXPECT_NEAR(c.c[0].point.z(), z / 2, 1e-12);
}

// A sphere (radius rs) against a cube's face, edge and corner: the distance to the core minus
// r + rs, normals along the face normal, the edge's perpendicular, the corner's diagonal.
TEST(HullPair, SphereAtFaceEdgeAndCorner) {
  const double rs = 0.8e-3, delta = 2e-5;
  const PosedHull B = cube_at(Vec3::Zero());
  struct Case {
    Vec3 dir;       // unit direction from the core feature to the sphere centre
    Vec3 foot;      // closest core point
  } cases[] = {{Vec3::UnitZ(), Vec3(0.3e-3, -0.2e-3, a / 2)},
               {Vec3(1, 0, 1).normalized(), Vec3(a / 2, 0.4e-3, a / 2)},
               {Vec3(1, 1, 1).normalized(), Vec3(a / 2, a / 2, a / 2)}};
  for (const Case& k : cases) {
    const Vec3 centre = k.foot + (r + rs - delta) * k.dir;
    HullContacts c;
    HullStats st;
    ASSERT_TRUE(pairs::hull_hull(pairs::posed_sphere(centre, rs), B, c, st));
    ASSERT_EQ(c.n, 1);
    EXPECT_NEAR(c.c[0].overlap, delta, 1e-12);
    EXPECT_LT((c.c[0].normal - k.dir).norm(), 1e-10);
    const Vec3 mid = k.foot + (r - delta / 2) * k.dir;
    EXPECT_LT((c.c[0].point - mid).norm(), 1e-12);
    EXPECT_NEAR(c.c[0].r_eff, r * rs / (r + rs), 1e-18);
  }
  // Apart by 1 um at the corner: no contact.
  HullContacts c;
  HullStats st;
  EXPECT_FALSE(pairs::hull_hull(
      pairs::posed_sphere(Vec3(a / 2, a / 2, a / 2) + (r + rs + 1e-6) * Vec3(1, 1, 1).normalized(), rs), B, c, st));
}

// Swapping A and B flips the normal and keeps overlap and point (single contacts and manifolds).
TEST(HullPair, SwapFlipsTheNormal) {
  const Mat3 Ra = rot(0.7, Vec3(1, 2, 3)), Rb = rot(-0.4, Vec3(2, -1, 0.5));
  int touching = 0, manifolds = 0;
  for (double dz : {2.2e-3, 2.6e-3, 2.9e-3, 3.0e-3, 3.05e-3}) {
    const PosedHull A = cube_at(Vec3(0.3e-3, 0.1e-3, dz), Ra), B = cube_at(Vec3::Zero(), Rb);
    HullContacts ab, ba;
    HullStats st;
    const bool t1 = pairs::hull_hull(A, B, ab, st), t2 = pairs::hull_hull(B, A, ba, st);
    ASSERT_EQ(t1, t2);
    if (!t1) continue;
    ++touching;
    manifolds += ab.n > 1;
    ASSERT_EQ(ab.n, ba.n);
    const auto x = sorted(ab), y = sorted(ba);
    for (int i = 0; i < ab.n; ++i) {
      EXPECT_NEAR(x[i].overlap, y[i].overlap, 1e-9 * x[i].overlap + 1e-15);
      EXPECT_LT((x[i].normal + y[i].normal).norm(), 1e-6);
      EXPECT_LT((x[i].point - y[i].point).norm(), 1e-9);
    }
  }
  EXPECT_GE(touching, 2);
  // Faces on faces, both ways: A's bottom face on B's top face, swapped.
  const PosedHull A = cube_at(Vec3(0.3e-3, 0.2e-3, a + 2 * r - 1e-5)), B = cube_at(Vec3::Zero());
  HullContacts ab, ba;
  HullStats st;
  ASSERT_TRUE(pairs::hull_hull(A, B, ab, st) && pairs::hull_hull(B, A, ba, st));
  ASSERT_EQ(ab.n, 4);
  ASSERT_EQ(ba.n, 4);
  const auto x = sorted(ab), y = sorted(ba);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(x[i].overlap, y[i].overlap, 1e-18);
    EXPECT_LT((x[i].normal + y[i].normal).norm(), 1e-15);
    EXPECT_LT((x[i].point - y[i].point).norm(), 1e-15);
  }
  (void)manifolds;
}

// A cube on a cube, tilted about y by a small angle through the manifold threshold: the total
// normal force of linear springs (sum of overlaps) and its moment change smoothly with the angle.
TEST(HullPair, ForceContinuousAsAFaceTilts) {
  const double delta = 1e-5;
  double prev = -1, prev_m = 0;
  int transitions = 0, prev_n = -1;
  for (int k = 0; k <= 400; ++k) {
    const double phi = 2e-5 * k;  // up to 8e-3 rad: a corner rises 8e-3 a = 16 um > delta
    const Mat3 R = rot(phi, Vec3::UnitY());
    // The tilted cube's lowest corner at the same height: centre height set from it.
    const PosedHull A0 = cube_at(Vec3::Zero(), R);
    double low = 1;
    for (int i = 0; i < A0.n; ++i) low = std::min(low, A0.v[i].z());
    const PosedHull A = cube_at(Vec3(0, 0, a / 2 + 2 * r - delta - low), R);
    HullContacts c;
    HullStats st;
    ASSERT_TRUE(pairs::hull_hull(A, cube_at(Vec3::Zero()), c, st));
    double f = 0, m = 0;
    for (int i = 0; i < c.n; ++i) {
      f += c.c[i].overlap * c.c[i].normal.z();
      m += c.c[i].overlap * c.c[i].normal.z() * c.c[i].point.x();
    }
    if (prev >= 0) {
      EXPECT_LT(std::abs(f - prev), 0.05 * delta) << "phi " << phi;
      EXPECT_LT(std::abs(m - prev_m), 0.05 * delta * a) << "phi " << phi;
    }
    transitions += prev_n >= 0 && c.n != prev_n;
    prev = f;
    prev_m = m;
    prev_n = c.n;
  }
  EXPECT_GE(transitions, 1);  // it did go from four corners to fewer
}

/// Expects n contacts of overlap delta along +z (a face lying on a horizontal wall).
void expect_flat_contacts(const HullContacts& c, int n, double delta) {
  ASSERT_EQ(c.n, n);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(c.c[i].overlap, delta, 1e-15);
    EXPECT_NEAR(c.c[i].normal.z(), 1.0, 1e-15);
  }
}

/// A 10 mm square panel inclined so that its corner q is its highest point (normal 54.7 deg from
/// z), for a corner pressing up into a face.
Wall inclined_panel_with_corner(const Vec3& q) {
  Wall w;
  w.kind = kWallPanel;
  w.u = Vec3(1, 0, 1).normalized();
  w.v = Vec3(-1, 2, 1).normalized();
  w.normal = w.u.cross(w.v);
  w.half_u = w.half_v = 5e-3;
  w.origin = q - w.half_u * w.u - w.half_v * w.v;  // the corner +u +v is q
  return w;
}

// A cube face-down on a panel: its four lower corners, each the vertex sphere's contact.
TEST(HullWall, CubeFaceDownOnAPanel) {
  const double delta = 1e-5;
  const Wall w = test::floor_panel(0.05);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(Vec3(0, 0, a / 2 + r - delta)), w, c, st));
  expect_flat_contacts(c, 4, delta);
  for (int i = 0; i < c.n; ++i) {
    EXPECT_NEAR(c.c[i].point.z(), -delta / 2, 1e-15);
    EXPECT_NEAR(std::abs(c.c[i].point.x()), a / 2, 1e-15);
  }
}

// The TC105 hull on a panel touches it with the vertex spheres, i.e. the clump's spheres: the
// same contacts as the clump in the same pose.
TEST(HullWall, TC105HullOnAPanelIsTheClumpOnAPanel) {
  const ShapeTemplate t = test::hull_tc105();
  const auto& g = t.geometry.as<HullGeometry>();
  const Wall w = test::floor_panel(0.05);
  const Mat3 R = rot(0.3, Vec3(1, -2, 0.5));
  double low = 1;
  for (const Vec3& v : g.vertices) low = std::min(low, (R * v).z());
  const Vec3 x(1e-3, 2e-3, g.r - 2e-5 - low);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(pairs::posed_hull(g, x, R), w, c, st));
  int n = 0;
  for (const Vec3& v : g.vertices) {
    ContactGeom s;
    if (!pairs::sphere_panel(x + R * v, g.r, w, s)) continue;
    ++n;
    bool found = false;
    for (int i = 0; i < c.n; ++i)
      found = found || ((c.c[i].point - s.point).norm() < 1e-15 && std::abs(c.c[i].overlap - s.overlap) < 1e-18);
    EXPECT_TRUE(found);
  }
  EXPECT_EQ(c.n, n);
  EXPECT_GE(n, 1);
}

// A cube corner against the inside of a cylinder of radius R: overlap = |corner| + r - R radially.
TEST(HullWall, CornerInsideACylinder) {
  Wall w;
  w.kind = kWallCylinder;
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.radius = 10e-3;
  w.axial_min = -0.05;
  w.axial_max = 0.05;
  const double delta = 3e-5;
  const double corner = std::sqrt(2.0) * a / 2;  // radial reach of a corner of an upright cube at 45 deg
  const Mat3 R = rot(kPi / 4, Vec3::UnitZ());
  const Vec3 x(w.radius + delta - r - corner, 0, 0);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(x, R), w, c, st));
  ASSERT_EQ(c.n, 2);  // the upper and the lower corner of that vertical edge
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(c.c[i].overlap, delta, 1e-12);
    EXPECT_NEAR(c.c[i].normal.x(), -1.0, 1e-12);
  }
}

// A cube turned 45 deg about x (its lowest edge along x) lying across a panel's edge at x = h_u,
// the edge's middle over the rim, resting at r - delta: the inner end sphere on the panel's face
// and the rim in the edge's cylinder at the middle, both of overlap delta; the outer end sphere
// does not reach the rim.
TEST(HullWall, EdgeAcrossAPanelRim) {
  const Wall w = test::floor_panel(0.01);  // half size 0.01 m
  const double delta = 2e-5, e = a / std::sqrt(2.0);
  const Vec3 x(0.01, 0.0, e + r - delta);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(x, rot(kPi / 4, Vec3::UnitX())), w, c, st));
  ASSERT_EQ(c.n, 2);
  EXPECT_EQ(st.rim_edges, 1u);
  const auto v = sorted(c);
  EXPECT_NEAR(v[0].point.x(), 0.01 - a / 2, 1e-15);  // the inner end sphere
  EXPECT_NEAR(v[1].point.x(), 0.01, 1e-12);          // the rim, under the edge's middle
  for (const ContactGeom& g : v) {
    EXPECT_NEAR(g.overlap, delta, 1e-12);
    EXPECT_NEAR(g.normal.z(), 1.0, 1e-9);
  }
}

// The same edge across a disk's rim (radius 10 mm, the edge radial): the rim contact is found by
// the search along the edge, at the rim, of overlap delta.
TEST(HullWall, EdgeAcrossADiskRim) {
  const Wall w = test::floor_disk(0.01);
  const double delta = 2e-5, e = a / std::sqrt(2.0);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(Vec3(0.01, 0.0, e + r - delta), rot(kPi / 4, Vec3::UnitX())), w, c, st));
  ASSERT_EQ(c.n, 2);
  const auto v = sorted(c);
  EXPECT_NEAR(v[1].point.x(), 0.01, 1e-9);
  EXPECT_NEAR(v[1].overlap, delta, 1e-12);
}

// A panel's corner pressing into the middle of a cube's bottom face, the panel inclined (its
// normal 54.7 deg from z, the corner its highest point): no vertex sphere or edge reaches the
// corner; the contact is along the face normal (+z, from the wall into the hull), of overlap
// delta, its point delta / 2 below the corner (the middle of the overlap: the face's surface is
// delta below the corner).
TEST(HullWall, PanelCornerIntoAFace) {
  const double delta = 1e-5;
  const Vec3 q(0.2e-3, 0.1e-3, -a / 2 - r + delta);  // the corner, under the face's interior
  const Wall w = inclined_panel_with_corner(q);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(Vec3::Zero()), w, c, st));
  ASSERT_EQ(c.n, 1);
  EXPECT_EQ(st.rim_faces, 1u);
  EXPECT_NEAR(c.c[0].overlap, delta, 1e-15);
  EXPECT_NEAR(c.c[0].normal.z(), 1.0, 1e-15);
  EXPECT_NEAR((c.c[0].point - (q - Vec3(0, 0, delta / 2))).norm(), 0.0, 1e-15);
  // Lifted by 2 delta, it is clear.
  EXPECT_FALSE(pairs::hull_wall(cube_at(Vec3(0, 0, 2 * delta)), w, c, st));
}

// A cube's face lying on a small panel entirely under it (a post): the panel's four corners are
// the corners of the overlap, each of overlap delta along +z. Before corners counted, such a face
// met nothing and fell through the panel.
TEST(HullWall, FaceOnASmallPanelUnderIt) {
  const double delta = 1e-5;
  Wall w = test::floor_panel(0.3e-3);
  w.origin = Vec3(0.1e-3, -0.2e-3, 0);
  HullContacts c;
  HullStats st;
  ASSERT_TRUE(pairs::hull_wall(cube_at(Vec3(0, 0, a / 2 + r - delta)), w, c, st));
  expect_flat_contacts(c, 4, delta);
  for (int i = 0; i < c.n; ++i) {
    const Vec3 rel = c.c[i].point - w.origin;
    EXPECT_NEAR(std::abs(rel.x()), 0.3e-3, 1e-15);
    EXPECT_NEAR(std::abs(rel.y()), 0.3e-3, 1e-15);
  }
}

// The inclined panel's corner slid out of the face across its edge x = a/2, from 0.1 mm inside
// to where it leaves the edge's cylinder: inside, the face contact (overlap delta along +z);
// beyond, the edge's (overlap r - |corner - edge|, along the perpendicular from the corner to the
// edge). One contact throughout, no double contact at the edge and no jump: both agree there.
TEST(HullWall, PanelCornerCrossesAFaceEdgeSmoothly) {
  const double delta = 1e-5;
  int inside = 0, beyond = 0;
  const int steps = 90;
  for (int i = 0; i <= steps; ++i) {
    const double qx = a / 2 - 0.1e-3 + 0.18e-3 * i / steps;
    const Wall w = inclined_panel_with_corner(Vec3(qx, 0.1e-3, -a / 2 - r + delta));
    HullContacts c;
    HullStats st;
    ASSERT_TRUE(pairs::hull_wall(cube_at(Vec3::Zero()), w, c, st)) << "at x = " << qx;
    ASSERT_EQ(c.n, 1) << "at x = " << qx;
    if (qx < a / 2 - 1e-12) {
      ++inside;
      EXPECT_EQ(st.rim_faces, 1u);
      EXPECT_NEAR(c.c[0].overlap, delta, 1e-15);
      EXPECT_NEAR(c.c[0].normal.z(), 1.0, 1e-15);
    } else if (qx > a / 2 + 1e-12) {
      ++beyond;
      EXPECT_EQ(st.rim_faces, 0u);
      EXPECT_EQ(st.rim_edges, 1u);
      const Vec3 d(a / 2 - qx, 0, r - delta);  // corner to the edge, perpendicular to it
      EXPECT_NEAR(c.c[0].overlap, r - d.norm(), 1e-15) << "at x = " << qx;
      EXPECT_NEAR((c.c[0].normal - d.normalized()).norm(), 0.0, 1e-12) << "at x = " << qx;
    }
  }
  EXPECT_GT(inside, 40);
  EXPECT_GT(beyond, 30);
}

}  // namespace
}  // namespace ss
