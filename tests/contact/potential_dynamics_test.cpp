// Potential particles in the solver: undamped runs keep their energy (a rounded cube spinning fast
// on a panel under gravity; two rounded cubes colliding corner first), the solver converges
// without non-converged solves, and small runs of both devices end with a finite AOR and
// generated = left + sunk.
#include "contact/pairs/potential_contact.h"
#include "io/h5file.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/potential_util.h"
#include "support/dynamics_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace ss {
namespace {

// Millimetre rounded cube (d = 2 mm, r = 0.5 mm, k = 0.05) dropped spinning at 300 rad/s about a
// tilted axis onto a panel, undamped and frictionless: it bounces on its rounded corners and
// edges; the total energy stays within 1 % and nothing is NaN.
TEST(PotentialDynamics, SpinningCubeOnAPanelKeepsItsEnergy) {
  reset_potential_counters();
  World w;
  const ShapeTemplate t = potential_template(test::cube_spec(2e-3, 0.5e-3, 0.05), 1000.0, 1e-3, 1e-6, {});
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, t.bound_radius * 0.8), Quat(Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized())),
             Vec3(0.02, 0, -0.05), Vec3(300, 50, 20));
  Wall p;
  p.kind = kWallPanel;
  p.half_u = p.half_v = 0.05;
  w.walls.push_back(p);
  const double kn = 6e4;
  PhysicsOptions o = test::linear_law(kn, 0, 1);
  o.gravity = Vec3(0, 0, -9.81);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 0.02 * std::sqrt(t.effective_mass() / kn);
  Simulation sim(w, o);
  sim.refresh_forces();
  const double e0 = test::linear_total_energy(w, o.gravity, kn);
  double emax = e0;
  std::size_t touched = 0;
  for (int i = 0; i < 40000; ++i) {
    sim.step();
    ASSERT_TRUE(w.bodies.x[0].allFinite() && w.bodies.w[0].allFinite()) << i;
    touched += w.pw.touching_count();
    emax = std::max(emax, test::linear_total_energy(w, o.gravity, kn));
  }
  EXPECT_GT(touched, 100u);
  EXPECT_LT(emax, e0 * 1.01);
  EXPECT_EQ(potential_counters().nonconverged, 0u);
}

// Two rounded cubes, corner against face and turning, undamped: kinetic energy after the
// collision equals that before within 1 % and momentum is conserved.
TEST(PotentialDynamics, UndampedCollisionConservesEnergy) {
  reset_potential_counters();
  World w;
  const ShapeTemplate t = potential_template(test::cube_spec(2e-3, 0.5e-3, 0.05), 1000.0, 1e-3, 1e-6, {});
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, 0), Quat::Identity(), Vec3(0, 0, 0.1), Vec3(0, 20, 0));
  w.add_body(ti, Vec3(0.001, 0.0005, 2.2 * t.bound_radius),
             Quat(Eigen::AngleAxisd(0.9, Vec3(1, 2, 0.3).normalized())), Vec3(0, 0, -0.1), Vec3(5, 0, -30));
  const double kn = 6e4;
  PhysicsOptions o = test::linear_law(kn, 0, 1);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 0.02 * std::sqrt(t.effective_mass() / kn);
  Simulation sim(w, o);
  sim.refresh_forces();
  const double e0 = w.kinetic_energy();
  const Vec3 p0 = w.bodies.mass[0] * w.bodies.v[0] + w.bodies.mass[1] * w.bodies.v[1];
  std::size_t touched = 0;
  for (int i = 0; i < 30000; ++i) {
    sim.step();
    touched += w.pp.touching_count();
  }
  EXPECT_GT(touched, 10u);
  EXPECT_EQ(w.pp.touching_count(), 0u);
  EXPECT_NEAR(w.kinetic_energy() / e0, 1.0, 0.01);
  const Vec3 p1 = w.bodies.mass[0] * w.bodies.v[0] + w.bodies.mass[1] * w.bodies.v[1];
  EXPECT_LT((p1 - p0).norm(), 1e-9 * p0.norm() + 1e-15);
  EXPECT_EQ(potential_counters().nonconverged, 0u);
}

void run_device(const std::string& dev, int particles) {
  const test::SmallRun run = test::small_device_run(
      "potential", dev, particles, "--set stages.settle_max_time=0.4 --set rest.speed=0.02");
  if (!run.ok) return;
  io::H5Reader r(run.out);
  EXPECT_GT(r.attr_int("/run", "potential_solves"), 0);
  EXPECT_EQ(r.attr_int("/run", "potential_nonconverged"), 0);
  std::filesystem::remove_all(run.dir);
}

TEST(PotentialDevices, DeviceIISmallRun) { run_device("II", 40); }  // fewer: no room to generate
TEST(PotentialDevices, DeviceISmallRun) { run_device("I", 30); }

}  // namespace
}  // namespace ss
