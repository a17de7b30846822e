#include "support/test_util.h"

#include "shapes/clump/union_mass.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sys/wait.h>

namespace ss::test {

ShapeTemplate sphere_template(double r, double rho) {
  ShapeTemplate t;
  t.representation = "sphere";
  t.density = rho;
  t.volume = 4.0 / 3.0 * kPi * r * r * r;
  t.mass = rho * t.volume;
  t.inertia.setConstant(0.4 * t.mass * r * r);
  t.isotropic = true;
  t.elements.push_back({kElemSphere, Vec3::Zero(), r});
  t.bound_radius = r;
  t.lever_arm = r;
  t.reference_points = {Vec3::Zero()};
  return t;
}

ShapeTemplate clump_template(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                             double rho) {
  const MassProperties mp = union_of_spheres_mass(centres, radii, rho, 1e-8);
  SolidProperties s{mp.volume, mp.centroid, mp.inertia / rho};
  ShapeTemplate t;
  t.representation = "clump";
  const Mat3 R = set_principal_frame(t, s, rho, 1e-9);
  for (std::size_t i = 0; i < centres.size(); ++i) {
    ElementDef e{kElemSphere, R.transpose() * (centres[i] - s.centroid), radii[i]};
    t.elements.push_back(e);
    t.bound_radius = std::max(t.bound_radius, e.local.norm() + e.radius);
    t.reference_points.push_back(e.local);
  }
  t.lever_arm = t.bound_radius;
  return t;
}

namespace {
/// A horizontal wall named "floor" at the origin (normal +z, axes x and y).
Wall horizontal_floor(WallKind kind) {
  Wall w;
  w.name = "floor";
  w.kind = kind;
  w.origin = Vec3::Zero();
  w.normal = Vec3::UnitZ();
  w.u = Vec3::UnitX();
  w.v = Vec3::UnitY();
  return w;
}
}  // namespace

Wall floor_panel(double half) {
  Wall w = horizontal_floor(kWallPanel);
  w.half_u = w.half_v = half;
  return w;
}

Wall floor_disk(double radius) {
  Wall w = horizontal_floor(kWallDisk);
  w.radius = radius;
  return w;
}

Config tc105_case(const std::string& device) {
  return Config::from_string(builtin_case_text(device == "I" ? "device1" : "device2"), "test case");
}

PairParams params(double kn, double mu, double e, double kt_over_kn) {
  PairParams p;
  p.kn = kn;
  p.mu = mu;
  p.restitution = e;
  p.zeta = damping_ratio_no_attraction(e);  // as the case does for the linear law
  p.kt_over_kn = kt_over_kn;
  return p;
}

std::string temp_dir(const std::string& name) {
  std::random_device rd;
  auto p = std::filesystem::temp_directory_path() /
           ("shapestudy-" + name + "-" + std::to_string(rd()));
  std::filesystem::create_directories(p);
  return p.string();
}

int run_command(const std::string& cmd, std::string* out) {
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return -1;
  std::array<char, 4096> buf{};
  std::string s;
  while (fgets(buf.data(), static_cast<int>(buf.size()), f)) s += buf.data();
  const int st = pclose(f);
  if (out) *out = s;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace ss::test
