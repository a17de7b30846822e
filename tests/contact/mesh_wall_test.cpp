// Mesh walls (FCL hierarchy, exact closest points, one contact per place): a sphere on a face of a
// two-triangle square is the panel's contact; above the shared edge, one contact; sliding across
// the edge, one contact of unchanged overlap; on a ridge one, in a valley two, on a pyramid's tip
// one; a hull on a mesh plate is the hull on a panel; the solver with a mesh floor gives the panel
// floor's bounce; bad meshes are refused naming the file.
#include "contact/mesh_wall.h"
#include "contact/pairs/hull_contact.h"
#include "contact/pairs/potential_contact.h"
#include "contact/pairs/sphere_wall.h"
#include "core/error.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "shapes/mesh_io.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/hull_util.h"
#include "support/levelset_util.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>

namespace ss {
namespace {

/// A mesh from OBJ text.
Mesh obj(const std::string& text) { return parse_mesh(text, "test.obj", "obj"); }

/// A number written in full.
std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

/// The square [-h, h]^2 at z = 0 as two triangles split along the diagonal x = y.
std::string square_obj(double h) {
  const std::string H = num(h), M = num(-h);
  return "v " + M + " " + M + " 0\nv " + H + " " + M + " 0\nv " + H + " " + H + " 0\nv " + M + " " + H +
         " 0\nf 1 2 3\nf 1 3 4\n";
}

Wall mesh_wall_of_scaled(const Mesh& m, double scale, const std::string& name,
                         const Vec3& origin = Vec3::Zero()) {
  Wall w;
  w.kind = kWallMesh;
  w.origin = origin;
  w.mesh = make_mesh_wall(m, scale, name);
  return w;
}

Wall mesh_wall_of(const Mesh& m, const Vec3& origin = Vec3::Zero()) {
  return mesh_wall_of_scaled(m, 1.0, "test.obj", origin);
}

/// One of Device II's wall meshes as the device cases use it (cases/meshes, in mm).
Wall device_mesh(const std::string& file) {
  return mesh_wall_of_scaled(read_mesh(std::string(SS_SOURCE_DIR) + "/cases/meshes/" + file), 1e-3, file);
}

/// Device II's analytic plate and cylinder at full size (radius 80 mm), the cylinder spanning
/// the mesh's height.
Wall analytic_device_plate() { return test::floor_disk(0.08); }
Wall analytic_device_cylinder(const Wall& mesh) {
  Wall c = analytic_device_plate();
  c.kind = kWallCylinder;
  c.axial_min = mesh.mesh->lo.z();
  c.axial_max = mesh.mesh->hi.z();
  return c;
}


const double r = 1e-3, delta = 2e-5;

TEST(MeshWall, FaceContactIsThePanels) {
  const Wall m = mesh_wall_of(obj(square_obj(0.01)));
  const Wall p = test::floor_panel(0.01);
  const Vec3 c(0.003, -0.004, r - delta);
  ContactGeom g[4], q;
  ASSERT_EQ(mesh_sphere_contacts(*m.mesh, c, r, g, 4), 1);
  ASSERT_TRUE(pairs::sphere_panel(c, r, p, q));
  EXPECT_NEAR(g[0].overlap, q.overlap, 1e-18);
  EXPECT_LT((g[0].normal - q.normal).norm(), 1e-15);
  EXPECT_LT((g[0].point - q.point).norm(), 1e-18);
}

// Along y = 0 across the diagonal edge (x = 0), above and below: always one contact of overlap
// delta with normal +z (no double contact, no snag).
TEST(MeshWall, SlidingAcrossAnEdgeKeepsOneContact) {
  const Wall m = mesh_wall_of(obj(square_obj(0.01)));
  for (int k = -50; k <= 50; ++k) {
    for (double side : {1.0, -1.0}) {
      const Vec3 c(2e-5 * k, 0, side * (r - delta));
      ContactGeom g[4];
      ASSERT_EQ(mesh_sphere_contacts(*m.mesh, c, r, g, 4), 1) << k;
      EXPECT_NEAR(g[0].overlap, delta, 1e-15);
      EXPECT_NEAR(g[0].normal.z(), side, 1e-15);
    }
  }
}

// A roof (ridge along y at x = 0, faces sloping down at 30 deg) and the same upside down (a
// valley): above the ridge one contact at the ridge; in the valley, a sphere touching both faces
// has two contacts, mirror images.
TEST(MeshWall, RidgeOneContactValleyTwo) {
  const double s = std::tan(kPi / 6), L = 0.01;
  auto roof = [&](double sign) {
    const double z = -sign * L * s;
    std::string t;
    for (double x : {-L, 0.0, L})
      for (double y : {-L, L}) t += "v " + num(x) + " " + num(y) + " " + num(x == 0 ? 0.0 : z) + "\n";
    return t + "f 1 3 4\nf 1 4 2\nf 3 5 6\nf 3 6 4\n";
  };
  {
    const Wall m = mesh_wall_of(obj(roof(1)));
    ContactGeom g[4];
    ASSERT_EQ(mesh_sphere_contacts(*m.mesh, Vec3(0, 1e-3, r - delta), r, g, 4), 1);
    EXPECT_NEAR(g[0].overlap, delta, 1e-15);
    EXPECT_NEAR(g[0].normal.z(), 1.0, 1e-15);
    EXPECT_NEAR(g[0].point.x(), 0.0, 1e-15);
  }
  {
    const Wall m = mesh_wall_of(obj(roof(-1)));
    // Centre on the axis at height h: distance to each face h cos 30.
    const double h = (r - delta) / std::cos(kPi / 6);
    ContactGeom g[4];
    ASSERT_EQ(mesh_sphere_contacts(*m.mesh, Vec3(0, 1e-3, h), r, g, 4), 2);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(g[i].overlap, delta, 1e-12);
      EXPECT_NEAR(g[i].normal.z(), std::cos(kPi / 6), 1e-12);
    }
    EXPECT_NEAR(g[0].normal.x(), -g[1].normal.x(), 1e-12);
  }
}

// A faceted curved wall seen from inside: two faces folded by 3 degrees (a 120-gon). A sphere
// over the fold reaches into both faces' slabs; it has one contact, the nearer face's, as on the
// smooth wall. Folded by 60 degrees (RidgeOneContactValleyTwo) both are kept.
TEST(MeshWall, NearlyFlatFoldOneContact) {
  const double a = 3.0 * kPi / 180, L = 0.01;
  const double z = L * std::sin(a);  // the outer edges raised: concave upwards
  std::string t;
  for (double x : {-L, 0.0, L})
    for (double y : {-L, L}) t += "v " + num(x * std::cos(a)) + " " + num(y) + " " + num(x == 0 ? 0.0 : z) + "\n";
  const Wall m = mesh_wall_of(obj(t + "f 1 3 4\nf 1 4 2\nf 3 5 6\nf 3 6 4\n"));
  ContactGeom g[4];
  int all = 0;
  const Vec3 c(2e-5, 1e-3, r - delta);  // just right of the fold
  ASSERT_EQ(mesh_sphere_contacts(*m.mesh, c, r, g, 4, &all), 1);
  EXPECT_EQ(all, 1);
  // the right face (through the fold line, rising to the right at angle a)
  const Vec3 n(-std::sin(a), 0, std::cos(a));
  EXPECT_NEAR(g[0].overlap, r - n.dot(c), 1e-15);
  EXPECT_LT((g[0].normal - n).norm(), 1e-12);
  // Sliding across the fold: one contact all the way, the overlap continuous.
  double last = g[0].overlap;
  for (int i = 0; i <= 40; ++i) {
    const Vec3 ci(2e-5 - 1e-6 * i, 1e-3, r - delta);
    ASSERT_EQ(mesh_sphere_contacts(*m.mesh, ci, r, g, 4), 1) << i;
    EXPECT_NEAR(g[0].overlap, last, 2e-7) << i;
    last = g[0].overlap;
  }
}

// A square pyramid's tip: one contact along the direction to the tip.
TEST(MeshWall, PyramidTipOneContact) {
  const Wall m = mesh_wall_of(obj("v -0.01 -0.01 0\nv 0.01 -0.01 0\nv 0.01 0.01 0\nv -0.01 0.01 0\nv 0 0 0.01\n"
                                  "f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n"));
  const Vec3 dir = Vec3(0.2, 0.1, 1).normalized();
  ContactGeom g[4];
  ASSERT_EQ(mesh_sphere_contacts(*m.mesh, Vec3(0, 0, 0.01) + (r - delta) * dir, r, g, 4), 1);
  EXPECT_NEAR(g[0].overlap, delta, 1e-15);
  EXPECT_LT((g[0].normal - dir).norm(), 1e-12);
}

// The closest point of the mesh (broad phase: a walk of FCL's hierarchy, nearer boxes first).
TEST(MeshWall, ClosestPoint) {
  const Wall m = mesh_wall_of(obj(square_obj(0.01)), Vec3(0.1, 0, 0));
  EXPECT_LT((wall_closest_point(m, Vec3(0.103, 0.002, 0.05)) - Vec3(0.103, 0.002, 0)).norm(), 1e-15);
  EXPECT_LT((wall_closest_point(m, Vec3(0.2, 0.02, 0.0)) - Vec3(0.11, 0.01, 0)).norm(), 1e-15);
}

/// Closest point of the segment ab to p.
Vec3 on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return a + t * (b - a);
}

/// Closest point of triangle abc to p, computed another way than the library (Ericson's
/// Voronoi regions): the projection onto the plane if it lies inside (barycentric signs), else
/// the nearest of the three edges' closest points.
Vec3 on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a).normalized();
  const Vec3 q = p - n * n.dot(p - a);
  const double s0 = (b - a).cross(q - a).dot(n), s1 = (c - b).cross(q - b).dot(n), s2 = (a - c).cross(q - c).dot(n);
  if (s0 >= 0 && s1 >= 0 && s2 >= 0) return q;
  Vec3 best = on_segment(p, a, b);
  for (const Vec3& e : {on_segment(p, b, c), on_segment(p, c, a)})
    if ((e - p).norm() < (best - p).norm()) best = e;
  return best;
}

// The hierarchy walks (the broad phase's closest point, the contacts' candidate triangles)
// against every triangle tried one by one: a closed cylinder of 48 sides (long thin faces, a fan
// at each end) and points inside, outside, near its rims and far away.
TEST(MeshWall, HierarchyQueriesMatchBruteForce) {
  const int n = 48;
  const double R = 0.04, H = 0.09;
  std::string t;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    t += "v " + num(R * std::cos(a)) + " " + num(R * std::sin(a)) + " 0\n";
    t += "v " + num(R * std::cos(a)) + " " + num(R * std::sin(a)) + " " + num(H) + "\n";
  }
  t += "v 0 0 0\nv 0 0 " + num(H) + "\n";
  for (int k = 0; k < n; ++k) {
    const int b0 = 2 * k + 1, t0 = 2 * k + 2, b1 = 2 * ((k + 1) % n) + 1, t1 = 2 * ((k + 1) % n) + 2;
    t += "f " + std::to_string(b0) + " " + std::to_string(b1) + " " + std::to_string(t1) + "\n";
    t += "f " + std::to_string(b0) + " " + std::to_string(t1) + " " + std::to_string(t0) + "\n";
    t += "f " + std::to_string(2 * n + 1) + " " + std::to_string(b1) + " " + std::to_string(b0) + "\n";
    t += "f " + std::to_string(2 * n + 2) + " " + std::to_string(t0) + " " + std::to_string(t1) + "\n";
  }
  const Mesh mesh = obj(t);
  const auto m = make_mesh_wall(mesh, 1.0, "cylinder.obj");
  ASSERT_EQ(m->tri.size(), static_cast<std::size_t>(4 * n));
  std::uint64_t state = 12345;
  auto uniform = [&](double lo, double hi) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
  };
  int checked = 0, touching = 0;
  for (int i = 0; i < 2000; ++i) {
    const double span = i < 1000 ? 1.2 : 4.0;  // half near the surface, half anywhere
    const Vec3 p(uniform(-span * R, span * R), uniform(-span * R, span * R), uniform(-0.3 * H, 1.3 * H));
    double best = 1e300;
    Vec3 best_q = Vec3::Zero();
    for (const auto& T : m->tri) {
      const Vec3 q = on_triangle(p, m->v[T[0]], m->v[T[1]], m->v[T[2]]);
      if ((q - p).norm() < best) {
        best = (q - p).norm();
        best_q = q;
      }
    }
    const Vec3 q = mesh_closest_point(*m, p);
    EXPECT_NEAR((q - p).norm(), best, 1e-15) << "point " << p.transpose();
    EXPECT_LT((q - best_q).norm(), 1e-9) << "point " << p.transpose();
    // A sphere a little larger than the distance touches the mesh, its deepest contact at the
    // closest point; one a little smaller does not.
    const double rs = best * 1.05 + 1e-6;
    ContactGeom g[8];
    int all = 0;
    const int k = mesh_sphere_contacts(*m, p, rs, g, 8, &all);
    ASSERT_GE(k, 1) << "point " << p.transpose();
    EXPECT_NEAR(g[0].overlap, rs - best, 1e-15);
    EXPECT_EQ(mesh_sphere_contacts(*m, p, best * 0.95, g, 8), 0) << "point " << p.transpose();
    ++checked;
    touching += k;
  }
  EXPECT_EQ(checked, 2000);
  std::cout << "mesh hierarchy: 2000 points, " << touching << " contacts\n";
}

// A TC105 level set with a face down on a mesh plate: the nodes beyond the surface are those
// below the panel, at the same depths, so the patches are the panel's to rounding.
TEST(MeshWall, LevelSetOnAMeshPlateIsTheLevelSetOnAPanel) {
  const ShapeTemplate t = test::levelset_tc105(0.03);
  const LevelSetGeometry& g = test::lsg(t);
  const Wall m = mesh_wall_of(obj(square_obj(0.1)));
  const Wall p = test::floor_panel(0.1);
  const auto& P = t.reference_points;
  const double rr = 3.101e-3;
  const Vec3 f = ((P[0] + P[1] + P[2]) / 3.0).normalized();
  for (const double tilt : {0.0, 0.2}) {
    const Mat3 R = (Eigen::AngleAxisd(tilt, Vec3::UnitX()) * Quat::FromTwoVectors(f, -Vec3::UnitZ())).toRotationMatrix();
    double low = 1e9;
    for (const Vec3& c : P) low = std::min(low, (R * c).z());
    const Vec3 x(2e-3, -1e-3, rr - 6e-5 - low);
    const auto A = pairs::posed_levelset(g, x, R);
    pairs::LevelSetContacts a, b;
    pairs::LevelSetStats st;
    ASSERT_TRUE(pairs::levelset_wall(A, p, a, st));
    ASSERT_TRUE(pairs::levelset_wall(A, m, b, st));
    ASSERT_EQ(a.n, b.n) << "tilt " << tilt;
    for (int i = 0; i < a.n; ++i) {
      EXPECT_NEAR(a.c[i].overlap, b.c[i].overlap, 1e-15) << "tilt " << tilt;
      EXPECT_LT((a.c[i].normal - b.c[i].normal).norm(), 1e-12) << "tilt " << tilt;
      EXPECT_LT((a.c[i].point - b.c[i].point).norm(), 1e-15) << "tilt " << tilt;
    }
  }
}

// A level-set sphere (R = 2 mm, voxel R/20, band 0.4 mm) beyond the edge of a mesh plate, its
// centre 1.6 mm past the edge and 0.8 mm above the plate: the edge reaches into it. The analytic
// answer: overlap R - sqrt(1.6^2 + 0.8^2) mm, normal from the edge point to the centre (to the
// grid's accuracy: its gradient 0.2 mm inside); the nodes below the plate on the other side are not taken (the plate is a
// surface, not a slab). Moved back over the plate, the panel's patches.
TEST(MeshWall, LevelSetBeyondAMeshEdgeMeetsTheEdge) {
  const double R = 2e-3, h = R / 20;
  const ShapeTemplate t = test::levelset_sphere(R, h);
  const LevelSetGeometry& g = test::lsg(t);
  const double H = 0.01;
  const Wall m = mesh_wall_of(obj(square_obj(H)));
  const Vec3 x(H + 1.6e-3, 0.0, 0.8e-3);
  const auto A = pairs::posed_levelset(g, x, Mat3::Identity());
  pairs::LevelSetContacts c;
  pairs::LevelSetStats st;
  ASSERT_TRUE(pairs::levelset_wall(A, m, c, st));
  ASSERT_EQ(c.n, 1);
  const Vec3 e(H, 0, 0);
  EXPECT_NEAR(c.c[0].overlap, R - (x - e).norm(), 0.05 * h);
  EXPECT_LT((c.c[0].normal - (x - e).normalized()).norm(), 0.05);
  // the analytic panel's edge rule gives the same contact
  pairs::LevelSetContacts pe;
  ASSERT_TRUE(pairs::levelset_wall(A, test::floor_panel(H), pe, st));
  ASSERT_EQ(pe.n, 1);
  EXPECT_NEAR(pe.c[0].overlap, c.c[0].overlap, 1e-15);
  EXPECT_LT((pe.c[0].normal - c.c[0].normal).norm(), 1e-15);
  const auto B = pairs::posed_levelset(g, Vec3(H - 3e-3, 0.0, 1.8e-3), Mat3::Identity());
  pairs::LevelSetContacts a;
  ASSERT_TRUE(pairs::levelset_wall(B, m, c, st));
  ASSERT_TRUE(pairs::levelset_wall(B, test::floor_panel(H), a, st));
  ASSERT_EQ(a.n, c.n);
  for (int i = 0; i < a.n; ++i) {
    EXPECT_NEAR(a.c[i].overlap, c.c[i].overlap, 1e-15);
    EXPECT_LT((a.c[i].normal - c.c[i].normal).norm(), 1e-12);
  }
}

// Potential particles on a mesh plate: the plane walls' rules, so the panel's contact. Rounded
// cubes (inner half side 2 mm, r = 1 mm) tilted: blended (k = 0.5) over the face and beyond the
// plate's edge (the deepest point of the potential along the edge), and k = 0 (vertex spheres).
TEST(MeshWall, PotentialOnAMeshPlateIsThePotentialOnAPanel) {
  const double H = 0.01, d = 2e-3, rr = 1e-3;
  const Wall m = mesh_wall_of(obj(square_obj(H)));
  const Wall p = test::floor_panel(H);
  const Mat3 R = (Eigen::AngleAxisd(0.3, Vec3(1, 2, 0).normalized()) * Eigen::AngleAxisd(0.2, Vec3::UnitZ())).toRotationMatrix();
  struct Case {
    double k;
    Vec3 x;
    double tol;
    const char* what;
  };
  for (const Case& c : {Case{0.5, Vec3(2e-3, -1e-3, 3.0e-3), 1e-15, "face, k = 0.5"},
                        Case{0.5, Vec3(H + 1.5e-3, 1e-3, 1.0e-3), 1e-10, "beyond the edge, k = 0.5"},
                        Case{0.0, Vec3(2e-3, -1e-3, 3.0e-3), 1e-15, "face, k = 0"}}) {
    const pairs::WorldPotential A = test::cube(d, rr, c.k, c.x, R);
    ContactGeom a, b;
    pairs::WallWarm wa, wb;
    pairs::PotentialStats st;
    ASSERT_TRUE(pairs::potential_wall(A, p, a, wa, st)) << c.what;
    ASSERT_TRUE(pairs::potential_wall(A, m, b, wb, st)) << c.what;
    EXPECT_GT(a.overlap, 1e-5) << c.what;
    EXPECT_NEAR(a.overlap, b.overlap, c.tol) << c.what;
    EXPECT_LT((a.normal - b.normal).norm(), c.tol * 1e4) << c.what;
    EXPECT_LT((a.point - b.point).norm(), c.tol * 10) << c.what;
  }
  // Clear of the plate: no contact.
  const pairs::WorldPotential A = test::cube(d, rr, 0.5, Vec3(2e-3, -1e-3, 6e-3), R);
  ContactGeom g;
  pairs::WallWarm w;
  pairs::PotentialStats st;
  EXPECT_FALSE(pairs::potential_wall(A, m, g, w, st));
}

// The potential particle on Device II's plate as meshed for the device cases (a fan of 128
// wedges meeting at the centre) against the analytic disk: random poses over the plate.
TEST(MeshWall, PotentialOnTheDevicePlateMeshIsThePotentialOnTheDisk) {
  const Wall m = device_mesh("device2_bottom_plate.stl");
  const Wall d = analytic_device_plate();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int both = 0;
  for (int i = 0; i < 300; ++i) {
    const double rho = 0.07 * std::sqrt(0.5 * (U(rng) + 1)), phi = 3.2 * U(rng);
    const Vec3 x(rho * std::cos(phi), rho * std::sin(phi), 3.5e-3 + 1e-3 * U(rng));
    const Mat3 R = Eigen::AngleAxisd(3.0 * U(rng), Vec3(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    const pairs::WorldPotential A = test::cube(2e-3, 1e-3, 0.5, x, R);
    ContactGeom a, b;
    pairs::WallWarm wa, wb;
    pairs::PotentialStats st;
    const bool ta = pairs::potential_wall(A, d, a, wa, st);
    const bool tb = pairs::potential_wall(A, m, b, wb, st);
    ASSERT_EQ(ta, tb) << i;
    if (!ta) continue;
    ++both;
    EXPECT_NEAR(a.overlap, b.overlap, 1e-12) << i;
    EXPECT_LT((a.normal - b.normal).norm(), 1e-9) << i;
    EXPECT_LT((a.point - b.point).norm(), 1e-9) << i;
  }
  EXPECT_GT(both, 50);
}

// And on Device II's cylinder wall as meshed (a 128-gon, chord sag 0.024 mm) against the analytic
// cylinder, from inside, along the wall and at its top rim: the same contact to the polygon's
// sag.
TEST(MeshWall, PotentialOnTheDeviceCylinderMeshIsThePotentialOnTheCylinder) {
  const Wall m = device_mesh("device2_cylinder_wall.stl");
  const Wall c = analytic_device_cylinder(m);
  const double sag = 0.08 * (1 - std::cos(kPi / 128));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  int both = 0, differ = 0;
  for (int i = 0; i < 300; ++i) {
    const double rho = 0.08 - 3.5e-3 + 1e-3 * U(rng), phi = 3.2 * U(rng);
    const double z = i % 3 == 0 ? c.axial_max + 2e-3 * U(rng) : 0.04 + 0.03 * U(rng);
    const Vec3 x(rho * std::cos(phi), rho * std::sin(phi), z);
    const Mat3 R = Eigen::AngleAxisd(3.0 * U(rng), Vec3(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    const pairs::WorldPotential A = test::cube(2e-3, 1e-3, 0.5, x, R);
    ContactGeom a, b;
    pairs::WallWarm wa, wb;
    pairs::PotentialStats st;
    const bool ta = pairs::potential_wall(A, c, a, wa, st);
    const bool tb = pairs::potential_wall(A, m, b, wb, st);
    if (ta != tb) {  // only where the overlap is within the sag
      ++differ;
      EXPECT_LT((ta ? a : b).overlap, 2 * sag) << i << (ta ? " analytic only" : " mesh only") << " z " << z << " rho " << rho;
      continue;
    }
    if (!ta) continue;
    ++both;
    EXPECT_NEAR(a.overlap, b.overlap, 2 * sag) << i << " z " << z;
    EXPECT_LT((a.normal - b.normal).norm(), 0.05) << i << " z " << z;
    EXPECT_LT((a.point - b.point).norm(), 2e-3) << i << " z " << z;
  }
  EXPECT_GT(both, 50);
  std::cout << "potential on the cylinder mesh: " << both << " contacts, " << differ << " within the sag\n";
}

// A TC105 level set against Device II's meshed cylinder wall and the analytic cylinder, from
// inside, along the wall and near its top rim: the deepest patch the same to the polygon's sag
// and the grid, and the patches' total overlap likewise.
TEST(MeshWall, LevelSetOnTheDeviceCylinderMeshIsTheLevelSetOnTheCylinder) {
  const Wall m = device_mesh("device2_cylinder_wall.stl");
  const Wall c = analytic_device_cylinder(m);
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  const double sag = 0.08 * (1 - std::cos(kPi / 128)), h = g.grid.h;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  int both = 0, differ = 0;
  for (int i = 0; i < 200; ++i) {
    const double rho = 0.08 - 4.0e-3 + 1.5e-3 * U(rng), phi = 3.2 * U(rng);
    const double z = i % 3 == 0 ? c.axial_max + 3e-3 * U(rng) : 0.04 + 0.03 * U(rng);
    const Vec3 x(rho * std::cos(phi), rho * std::sin(phi), z);
    const Mat3 R = Eigen::AngleAxisd(3.0 * U(rng), Vec3(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    const auto A = pairs::posed_levelset(g, x, R);
    pairs::LevelSetContacts a, b;
    pairs::LevelSetStats st;
    const bool ta = pairs::levelset_wall(A, c, a, st);
    const bool tb = pairs::levelset_wall(A, m, b, st);
    auto deepest = [](const pairs::LevelSetContacts& k) {
      double d = 0;
      for (int j = 0; j < k.n; ++j) d = std::max(d, k.c[j].overlap);
      return d;
    };
    if (ta != tb) {
      ++differ;
      EXPECT_LT(deepest(ta ? a : b), 2 * sag + 0.5 * h) << i << (ta ? " analytic only" : " mesh only") << " z " << z;
      continue;
    }
    if (!ta) continue;
    ++both;
    EXPECT_NEAR(deepest(a), deepest(b), 2 * sag + 0.5 * h) << i << " z " << z << " n " << a.n << " / " << b.n;
  }
  EXPECT_GT(both, 30);
  std::cout << "level set on the cylinder mesh: " << both << " in contact with both, " << differ
            << " with one (shallow)\n";
}

// And on the meshed plate (128 wedges meeting at the centre) against the analytic disk, over the
// plate: the same patches (the plate is flat: no sag), to rounding.
TEST(MeshWall, LevelSetOnTheDevicePlateMeshIsTheLevelSetOnTheDisk) {
  const Wall m = device_mesh("device2_bottom_plate.stl");
  const Wall d = analytic_device_plate();
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-1, 1);
  int both = 0;
  for (int i = 0; i < 200; ++i) {
    const double rho = 0.07 * std::sqrt(0.5 * (U(rng) + 1)), phi = 3.2 * U(rng);
    const Vec3 x(rho * std::cos(phi), rho * std::sin(phi), 4.0e-3 + 1e-3 * U(rng));
    const Mat3 R = Eigen::AngleAxisd(3.0 * U(rng), Vec3(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
    const auto A = pairs::posed_levelset(g, x, R);
    pairs::LevelSetContacts a, b;
    pairs::LevelSetStats st;
    const bool ta = pairs::levelset_wall(A, d, a, st);
    const bool tb = pairs::levelset_wall(A, m, b, st);
    ASSERT_EQ(ta, tb) << i;
    if (!ta) continue;
    ++both;
    ASSERT_EQ(a.n, b.n) << i;
    for (int j = 0; j < a.n; ++j) {
      EXPECT_NEAR(a.c[j].overlap, b.c[j].overlap, 1e-15) << i;
      EXPECT_LT((a.c[j].normal - b.c[j].normal).norm(), 1e-9) << i;  // rounding in the patch sums
      EXPECT_LT((a.c[j].point - b.c[j].point).norm(), 1e-12) << i;
    }
  }
  EXPECT_GT(both, 30);
}

// The TC105 hull on a mesh plate: the same contacts as on a panel.
TEST(MeshWall, HullOnAMeshPlateIsTheHullOnAPanel) {
  const ShapeTemplate t = test::hull_tc105();
  const auto& g = t.geometry.as<HullGeometry>();
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  double low = 1;
  for (const Vec3& v : g.vertices) low = std::min(low, (R * v).z());
  const pairs::PosedHull A = pairs::posed_hull(g, Vec3(1e-3, 2e-3, g.r - 2e-5 - low), R);
  pairs::HullContacts cm, cp;
  pairs::HullStats st;
  ASSERT_TRUE(pairs::hull_wall(A, mesh_wall_of(obj(square_obj(0.02))), cm, st));
  ASSERT_TRUE(pairs::hull_wall(A, test::floor_panel(0.02), cp, st));
  ASSERT_EQ(cm.n, cp.n);
  for (int i = 0; i < cm.n; ++i) {
    EXPECT_NEAR(cm.c[i].overlap, cp.c[i].overlap, 1e-18);
    EXPECT_LT((cm.c[i].point - cp.c[i].point).norm(), 1e-16);
  }
}

// A clump of two spheres dropped on a mesh floor and on a panel floor (same law, damped): the same
// motion to round-off.
TEST(MeshWall, ClumpBouncesAsOnAPanel) {
  Vec3 end[2];
  for (int k = 0; k < 2; ++k) {
    World w;
    const ShapeTemplate t = test::clump_template({Vec3(-1e-3, 0, 0), Vec3(1e-3, 0, 0)}, {1e-3, 1e-3}, 1000);
    const auto ti = w.add_template(t);
    w.add_body(ti, Vec3(0.0012, -0.0007, 2e-3), Quat(Eigen::AngleAxisd(0.3, Vec3(0, 1, 0))), Vec3(0.05, 0, -0.3),
               Vec3(0, 5, 0));
    w.walls.push_back(k == 0 ? mesh_wall_of(obj(square_obj(0.02))) : test::floor_panel(0.02));
    PhysicsOptions o;
    o.law.normal = "linear";
    o.law.damping = "viscous";
    o.law.tangential = "spring";
    o.law.rolling = "none";
    o.particle_particle = o.particle_wall = test::params(6e4, 0.3, 0.5);
    o.gravity = Vec3(0, 0, -9.81);
    o.skin = 0.25 * t.bound_radius;
    w.dt = 1e-6;
    Simulation sim(w, o);
    sim.refresh_forces();
    for (int i = 0; i < 20000; ++i) sim.step();
    end[k] = w.bodies.x[0];
  }
  EXPECT_LT((end[0] - end[1]).norm(), 1e-12) << end[0].transpose() << " / " << end[1].transpose();
}

// The custom column (cases/custom_column.toml) with its floor as a mesh file: a missing file and
// a mesh in millimetres read as metres are refused, naming the key and the file; in metres it runs
// to a finite AOR.
TEST(MeshWall, CustomSceneMeshFloor) {
  const std::string dir = test::temp_dir("meshwall");
  std::ifstream in(std::string(SS_SOURCE_DIR) + "/cases/custom_column.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string floor = "kind = \"panel\"\ncentre = [0.06, 0.02, 0.0]\nnormal = [0.0, 0.0, 1.0]\n"
                            "u = [1.0, 0.0, 0.0]\nhalf_size = [0.06, 0.02]";
  ASSERT_NE(text.find(floor), std::string::npos);
  auto case_with = [&](const std::string& file, double scale) {
    std::string t = text;
    t.replace(t.find(floor), floor.size(),
              "kind = \"mesh\"\nfile = \"" + file + "\"\nscale = " + num(scale) + "\norigin = [0.06, 0.02, 0.0]");
    const std::string path = dir + "/case.toml";
    std::ofstream(path) << t;
    CaseOverrides o;
    o.case_path = path;
    return o;
  };
  auto error_of = [&](const CaseOverrides& o) {
    try {
      (void)resolve_case(o);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // 120 x 40 mm about the origin, written in millimetres.
  std::ofstream(dir + "/floor_mm.obj") << "v -60 -20 0\nv 60 -20 0\nv 60 20 0\nv -60 20 0\nf 1 2 3\nf 1 3 4\n";
  std::string m = error_of(case_with("none.stl", 1.0));
  EXPECT_NE(m.find("scene.walls[0].file"), std::string::npos) << m;
  EXPECT_NE(m.find("none.stl"), std::string::npos) << m;
  m = error_of(case_with("floor_mm.obj", 1.0));
  EXPECT_NE(m.find("scene.walls[0].scale"), std::string::npos) << m;
  EXPECT_NE(m.find("scale = 0.001"), std::string::npos) << m;
  // In metres (relative path: from the case file's folder): it runs.
  const CaseSetup c = resolve_case(case_with("floor_mm.obj", 0.001));
  Trial t(c);
  ASSERT_TRUE(t.run(RunControl{}));
  const io::TrialRecord rec = t.record();
  EXPECT_EQ(rec.n_generated, rec.n_left + rec.n_sunk);
  EXPECT_TRUE(rec.has_aor && std::isfinite(rec.aor.theta_deg));
  std::cout << "custom column on a mesh floor: AOR " << rec.aor.theta_deg << " deg\n";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ss
