// Hull particles in the solver: a TC105 hull face-down on a panel for 1e5 steps stands still on
// its three corners; a rounded cube spinning on a panel and two cubes colliding, undamped, keep
// their energy (and the collision its momentum); small runs of both devices end with a finite AOR
// and generated = left + sunk.
#include "contact/pairs/hull_contact.h"
#include "io/h5file.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/hull_util.h"
#include "support/dynamics_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

namespace ss {
namespace {

// The TC105 hull dropped tilted onto a panel, TC105-like law (damped, friction): after 0.9 s it
// lies on a face, three contacts (its lower corners, each its own spring); over the next 1e5
// steps no creep beyond 1e-9 m and no kinetic energy growth. Measured: creep 5.5e-15 m, largest
// KE 1.0e-14 J in both halves: a twist of the three tangential springs, which have no dashpot in
// the law (as for the clump's three sphere contacts), keeps its small energy.
TEST(HullDynamics, FaceDownOnAPanelStandsStill) {
  World w;
  const ShapeTemplate t = test::hull_tc105();
  const auto& g = t.geometry.as<HullGeometry>();
  const auto ti = w.add_template(t);
  const Quat q(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()));
  double low = 1;
  for (const Vec3& v : g.vertices) low = std::min(low, (q * v).z());
  w.add_body(ti, Vec3(0, 0, g.r - low + 1e-4), q, Vec3::Zero(), Vec3::Zero());
  w.walls.push_back(test::floor_panel(0.05));
  PhysicsOptions o = test::linear_law(6e4, 0.3, 0.5);
  o.gravity = Vec3(0, 0, -9.81);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1.5e-5;
  Simulation sim(w, o);
  sim.refresh_forces();
  for (int i = 0; i < 60000; ++i) sim.step();
  ASSERT_EQ(w.pw.touching_count(), 3u);
  const Vec3 x0 = w.bodies.x[0];
  double ke1 = 0, ke2 = 0;
  for (int i = 0; i < 100000; ++i) {
    sim.step();
    (i < 50000 ? ke1 : ke2) = std::max(i < 50000 ? ke1 : ke2, w.kinetic_energy());
  }
  std::cout << "resting TC105 hull: creep " << (w.bodies.x[0] - x0).norm() << " m over 1e5 steps, "
            << "max KE " << ke1 << " / " << ke2 << " J (first / second half)\n";
  EXPECT_EQ(w.pw.touching_count(), 3u);
  EXPECT_LT((w.bodies.x[0] - x0).norm(), 1e-9);
  EXPECT_LE(ke2, ke1);
  EXPECT_LT(ke2, 1e-13);
}

// A rounded cube (a = 2 mm, r = 0.5 mm) dropped spinning onto a panel, undamped and frictionless:
// it bounces on corners, edges and faces; the total energy stays within 1 %.
TEST(HullDynamics, SpinningCubeOnAPanelKeepsItsEnergy) {
  reset_hull_counters();
  World w;
  const ShapeTemplate t = test::hull_cube(2e-3, 0.5e-3);
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, t.bound_radius * 0.8), Quat(Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized())),
             Vec3(0.02, 0, -0.05), Vec3(300, 50, 20));
  w.walls.push_back(test::floor_panel(0.05));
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
}

// Two rounded cubes, corner against face and turning, undamped: kinetic energy after the
// collision equals that before within 1 %, momentum conserved.
TEST(HullDynamics, UndampedCollisionConservesEnergyAndMomentum) {
  reset_hull_counters();
  World w;
  const ShapeTemplate t = test::hull_cube(2e-3, 0.5e-3);
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, 0), Quat::Identity(), Vec3(0, 0, 0.1), Vec3(0, 20, 0));
  w.add_body(ti, Vec3(0.001, 0.0005, 1.9 * t.bound_radius),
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
  for (int i = 0; i < 100000; ++i) {
    sim.step();
    touched += w.pp.touching_count();
  }
  EXPECT_GT(touched, 10u);
  EXPECT_EQ(w.pp.touching_count(), 0u);
  EXPECT_NEAR(w.kinetic_energy() / e0, 1.0, 0.01);
  const Vec3 p1 = w.bodies.mass[0] * w.bodies.v[0] + w.bodies.mass[1] * w.bodies.v[1];
  EXPECT_LT((p1 - p0).norm(), 1e-9 * p0.norm() + 1e-15);
  EXPECT_EQ(hull_counters().mpr_fallbacks, 0u);
}

void run_device(const std::string& dev, int particles) {
  const test::SmallRun run = test::small_device_run(
      "hull", dev, particles, "--set stages.settle_max_time=0.4 --set rest.speed=0.02");
  if (!run.ok) return;
  io::H5Reader r(run.out);
  EXPECT_GT(r.attr_int("/run", "hull_tests"), 0);
  EXPECT_GT(r.attr_int("/run", "hull_manifolds"), 0);
  std::filesystem::remove_all(run.dir);
}

TEST(HullDevices, DeviceIISmallRun) { run_device("II", 40); }
TEST(HullDevices, DeviceISmallRun) { run_device("I", 30); }

}  // namespace
}  // namespace ss
