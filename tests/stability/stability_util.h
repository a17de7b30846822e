// The stability suite's representations and measurements (tests/stability/*_test.cpp).
//
// Every representation of the study in its hard-case form: a sphere, the TC105 clump, the TC105
// potential particle, a 6 mm rounded cube as a pure rounded polytope (k = 0) and nearly so
// (k = 0.001), the TC105 level set and a 6 mm cube level set built from an OBJ mesh. Each comes
// with orientations that put a flat face (TC105: three lobes), an edge (two lobes) or a vertex (one
// lobe) down, and the distance from its centre of mass to its lowest point in each.
//
// Each case prints one line `STABILITY name=<case>/<rep> key=value ...` that
// scripts/stability_table.py collects.
#pragma once

#include "contact/pairs/potential_contact.h"
#include "core/config.h"
#include "shapes/clump/clump_shape.h"
#include "shapes/levelset/levelset_shape.h"
#include "shapes/potential/potential_mass.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/reference_particle.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/dynamics_util.h"
#include "support/levelset_util.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace ss::stab {

constexpr double kKn = 6e4;    ///< N/m, the study's normal stiffness
constexpr double kRho = 1111;  ///< kg/m^3, the TC105 resin
constexpr double kG = 9.81;

struct Rep {
  std::string name;
  ShapeTemplate t;
  Quat face = Quat::Identity(), edge = Quat::Identity(), vertex = Quat::Identity();
  bool flat = false;    ///< has flat faces (the cubes)
  bool sphere = false;  ///< rolls on a slope
  double dt_cr() const { return std::sqrt(t.mass / kKn); }
  double size() const { return t.bound_radius; }
};

inline const std::vector<std::string>& rep_names() {
  static const std::vector<std::string> n = {"Sphere",          "ClumpTc105",       "PotentialTc105",
                                             "PotentialCubeK0", "PotentialCubeK0001", "LevelSetTc105",
                                             "LevelSetCube"};
  return n;
}

/// A closed cube mesh of side a (OBJ, quads), through the level-set builder.
inline ShapeTemplate levelset_mesh_box(const Vec3& size, double h, int nodes) {
  const std::string dir = test::temp_dir("stabcube");
  const std::string path = dir + "/box.obj";
  {
    std::ofstream f(path);
    for (int i = 0; i < 8; ++i)
      f << "v " << (i & 1 ? 0.5 : -0.5) * size.x() << " " << (i & 2 ? 0.5 : -0.5) * size.y() << " "
        << (i & 4 ? 0.5 : -0.5) * size.z() << "\n";
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& r : q) f << "f " << r[0] + 1 << " " << r[1] + 1 << " " << r[2] + 1 << " " << r[3] + 1 << "\n";
  }
  LevelSetSpec s;
  s.mesh_path = path;
  s.h = h;
  s.band_in = s.band_out = 4 * h;
  s.nodes = nodes;
  ShapeTemplate t = levelset_template(s, kRho, 1e-3, {});
  std::filesystem::remove_all(dir);
  return t;
}

/// Orientations from the reference points (sphere centres, body frame) of a TC105 template.
inline void tc105_orientations(Rep& r) {
  const auto& P = r.t.reference_points;
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : P) c += p / static_cast<double>(P.size());
  Vec3 n = (P[1] - P[0]).cross(P[2] - P[0]).normalized();
  if (n.dot(P[0] - P[3]) < 0) n = -n;  // out of the face of lobes 0, 1, 2
  r.face = Quat::FromTwoVectors(n, -Vec3::UnitZ());
  r.edge = Quat::FromTwoVectors((0.5 * (P[0] + P[1]) - c).normalized(), -Vec3::UnitZ());
  r.vertex = Quat::FromTwoVectors((P[0] - c).normalized(), -Vec3::UnitZ());
}

/// Cube orientations from the rotation q0 that aligns the cube's faces with the world axes.
inline void cube_orientations(Rep& r, const Quat& q0) {
  r.face = q0;
  r.edge = Quat(Eigen::AngleAxisd(kPi / 4, Vec3::UnitX())) * q0;
  r.vertex = Quat::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ()) * q0;
  r.flat = true;
}

inline Rep make_rep(const std::string& name) {
  Rep r;
  r.name = name;
  Config cfg = test::tc105_case("II");
  if (name == "Sphere") {
    r.t = test::sphere_template(3.101e-3, kRho);
    r.sphere = true;
  } else if (name == "ClumpTc105") {
    r.t = build_clump(cfg);
    tc105_orientations(r);
  } else if (name == "PotentialTc105") {
    r.t = build_potential(cfg);
    tc105_orientations(r);
  } else if (name == "PotentialCubeK0" || name == "PotentialCubeK0001") {
    r.t = potential_template(test::cube_spec(2.5e-3, 0.5e-3, name == "PotentialCubeK0" ? 0.0 : 0.001),
                             kRho, 1e-3, 1e-6, {});
    const auto& g = r.t.geometry.as<PotentialGeometry>();
    Mat3 M;  // body-frame images of the input axes (planes +x, +y, +z of cube_spec)
    M.col(0) = g.normals[0];
    M.col(1) = g.normals[2];
    M.col(2) = g.normals[4];
    cube_orientations(r, Quat(Mat3(M.transpose())));
  } else if (name == "LevelSetTc105") {
    r.t = test::levelset_tc105(0.03, 2500);
    tc105_orientations(r);
  } else if (name == "LevelSetCube") {
    const double a = 6e-3, deq = std::cbrt(6 * a * a * a / kPi);
    r.t = levelset_mesh_box(Vec3(a, a, a), 0.05 * deq, 400);
    cube_orientations(r, Quat(test::lsg(r.t).rot));
  } else {
    ADD_FAILURE() << "unknown representation " << name;
  }
  return r;
}

/// The representation `name`, built once per process.
inline const Rep& rep(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Rep>> cache;
  auto& p = cache[name];
  if (!p) p = std::make_unique<Rep>(make_rep(name));
  return *p;
}

/// Distance from the centre of mass down to the lowest point of the body in orientation q.
inline double lowest(const Rep& r, const Quat& q) {
  const ShapeTemplate& t = r.t;
  double low = -1e300;
  if (t.representation == "sphere" || t.representation == "clump") {
    for (const ElementDef& e : t.elements) low = std::max(low, -(q * e.local).z() + e.radius);
  } else if (t.representation == "levelset") {
    for (const Vec3& p : test::lsg(t).nodes) low = std::max(low, -(q * p).z());
  } else {
    const auto& g = t.geometry.as<PotentialGeometry>();
    // The surface along many directions (body frame) and straight down, then a pattern search
    // on the direction from the best one.
    auto depth = [&](const Vec3& u) {
      const double s = potential_ray(g, Vec3::Zero(), u, 0.5 * g.bound_radius);
      return -(q * (s * u)).z();
    };
    const int n = 2000;
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    Vec3 best = q.conjugate() * (-Vec3::UnitZ());
    low = depth(best);
    for (int k = 0; k < n; ++k) {
      const double z = 1.0 - 2.0 * (k + 0.5) / n, rho = std::sqrt(1 - z * z);
      const Vec3 u(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
      const double d = depth(u);
      if (d > low) {
        low = d;
        best = u;
      }
    }
    const Vec3 e1 = best.unitOrthogonal(), e2 = best.cross(e1);
    Vec3 u = best;
    for (double step = 0.05; step > 1e-9; step *= 0.5)
      for (int improved = 1; improved;) {
        improved = 0;
        for (const Vec3& e : {Vec3(e1), Vec3(-e1), Vec3(e2), Vec3(-e2)}) {
          const Vec3 un = (u + step * e).normalized();
          const double d = depth(un);
          if (d > low) {
            low = d;
            u = un;
            improved = 1;
          }
        }
      }
  }
  return low;
}

/// The linear law with k_n = 6e4 N/m; friction mu (0: none), restitution e (1: no damping).
inline PhysicsOptions physics(double mu, double e) {
  PhysicsOptions o;
  o.law.normal = "linear";
  o.law.damping = e < 1 ? "viscous" : "none";
  o.law.tangential = mu > 0 ? "spring" : "none";
  o.law.rolling = "none";
  o.particle_particle = test::params(kKn, mu, e);
  o.particle_wall = test::params(kKn, mu, e);
  return o;
}

inline bool all_finite(const World& w) {
  for (std::size_t i = 0; i < w.bodies.size(); ++i)
    if (!w.bodies.x[i].allFinite() || !w.bodies.v[i].allFinite() || !w.bodies.L[i].allFinite() ||
        !w.bodies.q[i].coeffs().allFinite())
      return false;
  return true;
}

inline double max_overlap(const World& w) {
  double m = 0;
  for (const ContactSet* s : {&w.pp, &w.pw})
    for (std::size_t i = 0; i < s->size(); ++i)
      if (s->touching[i]) m = std::max(m, s->geom[i].overlap);
  return m;
}

/// Kinetic + gravitational + linear-spring energy (k_n delta^2 / 2 per touching row).
inline double total_energy(const World& w, const Vec3& g) { return test::linear_total_energy(w, g, kKn); }

/// Sum of the wall contact forces on the particles and their torque about body b's centre.
inline void wall_wrench(const World& w, std::uint32_t b, Vec3& f, Vec3& tq) {
  f.setZero();
  tq.setZero();
  for (std::size_t i = 0; i < w.pw.size(); ++i)
    if (w.pw.touching[i] && w.elems.body[w.pw.a[i]] == b) {
      f += w.pw.force[i];
      tq += (w.pw.geom[i].point - w.bodies.x[b]).cross(w.pw.force[i]);
    }
}

/// One machine-readable line per case.
class Report {
 public:
  explicit Report(std::string name) : name_(std::move(name)) {}
  Report& operator()(const char* key, double v) {
    std::ostringstream s;
    s.precision(4);
    s << " " << key << "=" << v;
    line_ += s.str();
    return *this;
  }
  Report(Report&& o) noexcept : name_(std::move(o.name_)), line_(std::move(o.line_)) { o.live_ = false; }
  ~Report() {
    if (live_) std::printf("STABILITY name=%s%s\n", name_.c_str(), line_.c_str());
  }

 private:
  std::string name_, line_;
  bool live_ = true;
};

inline Report report(const std::string& name) { return Report(name); }

/// "<suite>/<rep>" for the current parameterised test.
inline std::string case_name(const std::string& rep_name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = info->name();
  const auto slash = test.find('/');
  if (slash != std::string::npos) test = test.substr(0, slash);
  return std::string(info->test_suite_name()).substr(std::string(info->test_suite_name()).find('/') + 1) +
         "." + test + "/" + rep_name;
}

inline std::string param_name(const ::testing::TestParamInfo<std::string>& p) { return p.param; }

/// A panel floor of half width `half` at z = 0 (tests/support).
inline Wall floor(double half = 0.1) { return test::floor_panel(half); }

}  // namespace ss::stab
