// Stability suite, the original clump cases (moved from tests/solver/stability_test.cpp,
// assertions kept). Hard cases stay numerically stable for the sphere-based representations: deep initial overlap,
// a fast impact, a long rest on a plate, a time step near the stable limit. Each must not produce
// NaN, energy growth or runaway overlap.
#include "core/config.h"
#include "core/rng.h"
#include "shapes/clump/clump_shape.h"
#include "solver/simulation.h"
#include "solver/timestep.h"
#include "stability/stability_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ss {
namespace {

ShapeTemplate tc105_clump() {
  Config cfg = test::tc105_case();
  return build_clump(cfg);
}

PhysicsOptions tc105_physics(double rmax, bool damping = true) {
  PhysicsOptions p;
  p.law.damping = damping ? "viscous" : "none";
  p.particle_particle = test::params(6.0e4, std::tan(deg2rad(35.5)), damping ? 0.809 : 1.0);
  p.particle_wall = test::params(6.0e4, std::tan(deg2rad(27.2)), damping ? 0.79 : 1.0);
  p.skin = 0.25 * rmax;
  return p;
}

bool all_finite(const World& w) {
  for (std::size_t i = 0; i < w.bodies.size(); ++i)
    if (!w.bodies.x[i].allFinite() || !w.bodies.v[i].allFinite() || !w.bodies.L[i].allFinite() ||
        !w.bodies.q[i].coeffs().allFinite())
      return false;
  return true;
}

double max_overlap(const World& w) {
  double m = 0;
  for (std::size_t i = 0; i < w.pp.size(); ++i)
    if (w.pp.touching[i]) m = std::max(m, w.pp.geom[i].overlap);
  for (std::size_t i = 0; i < w.pw.size(); ++i)
    if (w.pw.touching[i]) m = std::max(m, w.pw.geom[i].overlap);
  return m;
}

// Two clumps generated with their centres 3 mm apart (members overlapping by up to a radius):
// they must separate without NaN, and with no damping the kinetic energy they gain cannot exceed
// the elastic energy stored at the start.
TEST(Stability, DeepInitialOverlapSeparates) {
  const ShapeTemplate t = tc105_clump();
  World w;
  const auto id = w.add_template(t);
  w.add_body(id, Vec3(0, 0, 0), Quat::Identity());
  w.add_body(id, Vec3(0.003, 0, 0), Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())));
  w.dt = 1.57e-5;
  Simulation sim(w, tc105_physics(3.101e-3, false));
  sim.refresh_forces();
  // Elastic energy at the start: sum of k delta^2 / 2 over touching member pairs.
  double e0 = 0;
  double d0 = 0;
  for (std::size_t i = 0; i < w.pp.size(); ++i)
    if (w.pp.touching[i]) {
      e0 += 0.5 * 6.0e4 * w.pp.geom[i].overlap * w.pp.geom[i].overlap;
      d0 = std::max(d0, w.pp.geom[i].overlap);
    }
  ASSERT_GT(d0, 0.3 * 3.101e-3);  // a deep case indeed
  double dmax = 0;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    dmax = std::max(dmax, max_overlap(w));
  }
  stab::report("Stability.DeepInitialOverlapSeparates/ClumpTc105")("initial_overlap_m", d0)(
      "max_overlap_over_initial", dmax / d0)("ke_over_elastic", w.kinetic_energy() / e0);
  ASSERT_TRUE(all_finite(w));
  EXPECT_LE(dmax, d0 * 1.0001);                  // overlap never grows beyond the start
  EXPECT_LE(w.kinetic_energy(), e0 * 1.02);      // no energy from nowhere (2 %: leapfrog error)
  EXPECT_GT(w.kinetic_energy(), 0.5 * e0);       // the stored energy was released
  EXPECT_EQ(w.pp.touching_count(), 0u);          // they came apart
}

// A clump hitting the floor at 10 m/s (about 50 times the settling speeds of the devices).
TEST(Stability, FastImpactOnPlate) {
  const ShapeTemplate t = tc105_clump();
  World w;
  const auto id = w.add_template(t);
  w.walls.push_back(test::floor_panel());
  w.add_body(id, Vec3(0, 0, 0.0052), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitX())), Vec3(0, 0, -10.0));
  w.dt = 1.57e-5;
  Simulation sim(w, tc105_physics(3.101e-3));
  const double v0 = 10.0;
  double dmax = 0;
  for (int s = 0; s < 4000; ++s) {
    sim.step();
    dmax = std::max(dmax, max_overlap(w));
    ASSERT_TRUE(all_finite(w)) << "step " << s;
  }
  stab::report("Stability.FastImpactOnPlate/ClumpTc105")("max_overlap_m", dmax)(
      "overlap_over_bound", dmax / (v0 * std::sqrt(t.mass / 6.0e4)))(
      "speed_after_over_before", w.bodies.v[0].norm() / v0);
  // Overlap bounded by the energy balance of one member spring: m v^2 / 2 = k d^2 / 2.
  EXPECT_LT(dmax, v0 * std::sqrt(t.mass / 6.0e4) * 1.05);
  EXPECT_LT(dmax, 3.101e-3);  // never through a member
  // Dissipative contact: it leaves slower than it came.
  EXPECT_LT(w.bodies.v[0].norm(), v0);
  EXPECT_GT(w.bodies.x[0].z(), 0.0);  // above the floor
}

// A clump resting on a plate for 1e5 steps: no drift, no energy growth. It is placed on a face
// (three members touching), the way a tetrahedron comes to rest. (Dropped on a vertex with spin
// it can keep spinning like a top for seconds: point contacts have no spin resistance.)
TEST(Stability, LongRestOnPlate) {
  const ShapeTemplate t = tc105_clump();
  World w;
  const auto id = w.add_template(t);
  w.walls.push_back(test::floor_panel());
  const auto& e = t.elements;
  Vec3 n = (e[1].local - e[0].local).cross(e[2].local - e[0].local).normalized();
  if (n.dot(e[3].local - e[0].local) > 0) n = -n;  // outward from the face: toward the floor
  const Quat q = Quat::FromTwoVectors(n, -Vec3::UnitZ());
  const double h = -(q * e[0].local).z();  // centre of mass above the face members
  w.add_body(id, Vec3(0, 0, h + e[0].radius), q);
  w.dt = 1.57e-5;
  PhysicsOptions p = tc105_physics(3.101e-3);
  p.gravity = Vec3(0, 0, -9.81);
  Simulation sim(w, p);
  sim.run_steps(30000);  // settle (about 0.5 s)
  const Vec3 x0 = w.bodies.x[0];
  const double ke0 = w.kinetic_energy();
  EXPECT_LT(ke0, 1e-12);
  double ke_max = 0;
  for (int s = 0; s < 100000; ++s) {
    sim.step();
    ke_max = std::max(ke_max, w.kinetic_energy());
  }
  stab::report("Stability.LongRestOnPlate/ClumpTc105")("creep_m", (w.bodies.x[0] - x0).norm())(
      "ke_start_J", ke0)("ke_max_J", ke_max);
  ASSERT_TRUE(all_finite(w));
  EXPECT_LT((w.bodies.x[0] - x0).norm(), 1e-7);  // no creep
  EXPECT_LE(ke_max, std::max(2.0 * ke0, 1e-13));  // no energy growth
  // It rests on three members (a tetrahedron lands on a face): weight carried by the floor.
  Vec3 f = Vec3::Zero();
  for (std::size_t i = 0; i < w.pw.size(); ++i)
    if (w.pw.touching[i]) f += w.pw.force[i];
  EXPECT_NEAR(f.z(), t.mass * 9.81, t.mass * 9.81 * 1e-3);
}

// A small pile at 0.9 of the stable step: bounded energy, no NaN.
TEST(Stability, TimeStepNearLimit) {
  const ShapeTemplate t = tc105_clump();
  World w;
  const auto id = w.add_template(t);
  w.walls.push_back(test::floor_panel());
  Rng rng(3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 3; ++k)
        w.add_body(id, Vec3(i * 0.0105, j * 0.0105, 0.006 + k * 0.0105), rng.rotation());
  PhysicsOptions p = tc105_physics(3.101e-3);
  p.gravity = Vec3(0, 0, -9.81);
  const TimeStepInfo ts =
      estimate_time_step({t}, p.law, p.particle_particle, p.particle_wall, 0.1);
  w.dt = 0.9 * ts.dt_stable;
  Simulation sim(w, p);
  // Potential energy of the initial state bounds all kinetic energy to come.
  double pe0 = 0;
  for (std::size_t b = 0; b < w.bodies.size(); ++b) pe0 += t.mass * 9.81 * w.bodies.x[b].z();
  double ke_max = 0;
  for (int s = 0; s < 20000; ++s) {
    sim.step();
    ke_max = std::max(ke_max, w.kinetic_energy());
  }
  stab::report("Stability.TimeStepNearLimit/ClumpTc105")("dt_over_stable", 0.9)(
      "ke_max_over_pe0", ke_max / pe0)("overlap_rel_radius", max_overlap(w) / 3.101e-3);
  ASSERT_TRUE(all_finite(w));
  EXPECT_LT(ke_max, pe0);
  EXPECT_LT(max_overlap(w), 0.1 * 3.101e-3);
}

}  // namespace
}  // namespace ss
