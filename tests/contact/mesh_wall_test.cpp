// Mesh walls (FCL hierarchy, exact closest points, one contact per place): a sphere on a face of a
// two-triangle square is the panel's contact; above the shared edge, one contact; sliding across
// the edge, one contact of unchanged overlap; on a ridge one, in a valley two, on a pyramid's tip
// one; a hull on a mesh plate is the hull on a panel; the solver with a mesh floor gives the panel
// floor's bounce; bad meshes are refused naming the file.
#include "contact/mesh_wall.h"
#include "contact/pairs/hull_contact.h"
#include "contact/pairs/sphere_wall.h"
#include "core/error.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "shapes/mesh_io.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/hull_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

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

Wall mesh_wall_of(const Mesh& m, const Vec3& origin = Vec3::Zero()) {
  Wall w;
  w.kind = kWallMesh;
  w.origin = origin;
  w.mesh = make_mesh_wall(m, 1.0, "test.obj");
  return w;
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

// The closest point of the mesh (broad phase, FCL's distance query refined on its triangle).
TEST(MeshWall, ClosestPoint) {
  const Wall m = mesh_wall_of(obj(square_obj(0.01)), Vec3(0.1, 0, 0));
  EXPECT_LT((wall_closest_point(m, Vec3(0.103, 0.002, 0.05)) - Vec3(0.103, 0.002, 0)).norm(), 1e-15);
  EXPECT_LT((wall_closest_point(m, Vec3(0.2, 0.02, 0.0)) - Vec3(0.11, 0.01, 0)).norm(), 1e-15);
}

// The TC105 hull on a mesh plate: the same contacts as on a panel.
TEST(MeshWall, HullOnAMeshPlateIsTheHullOnAPanel) {
  const ShapeTemplate t = test::hull_tc105();
  const auto& g = *static_cast<const HullGeometry*>(t.geometry.get());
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
