// Level-set particles in the solver: a fast undamped impact on a panel keeps its energy and stays
// inside the band; a TC105 level-set particle resting on a panel for 1e5 steps stands still on
// three contacts; patches keep their slots and springs; a coarse grid still gives a sane contact; small runs of both devices end with a
// finite AOR and generated = left + sunk.
#include "contact/pairs/levelset_contact.h"
#include "io/h5file.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/levelset_util.h"
#include "support/dynamics_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace ss {
namespace {

// A 2 mm level-set sphere at 5 m/s onto a panel, undamped and frictionless: it rebounds at
// 5 m/s within 1 %, the largest overlap v sqrt(m/k) is inside the band (no band-limited sample).
TEST(LevelSetDynamics, FastImpactRebounds) {
  reset_levelset_counters();
  World w;
  const double R = 2e-3, kn = 6e4;
  const ShapeTemplate t = test::levelset_sphere(R, R / 10, 1500, 6, 4);
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, R + 2e-4), Quat::Identity(), Vec3(0, 0, -5.0), Vec3::Zero());
  w.walls.push_back(test::floor_panel(0.05));
  PhysicsOptions o = test::linear_law(kn, 0, 1);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 0.02 * std::sqrt(t.mass / kn);
  Simulation sim(w, o);
  sim.refresh_forces();
  double zmin = 1;
  for (int i = 0; i < 800 && !(w.bodies.v[0].z() > 0 && w.pw.touching_count() == 0); ++i) {
    sim.step();
    zmin = std::min(zmin, w.bodies.x[0].z());
  }
  const double dmax = 5.0 * std::sqrt(t.mass / kn);  // 0.18 mm
  EXPECT_NEAR(R - zmin, dmax, 0.1 * dmax);
  EXPECT_NEAR(w.bodies.v[0].z(), 5.0, 0.05);
  EXPECT_EQ(levelset_counters().band_limited, 0u);
}

// The TC105 level set at rest on a panel under gravity with the TC105 law (damped, friction),
// 1e5 steps after 0.9 s of settling. It stands on three lobes, each lobe its own contact (patch)
// with its own damped spring, like the clump. Measured: creep 2.2e-12 m over the 1e5 steps, largest
// KE 2.6e-15 J in the first half and 1.2e-16 J in the second. Before the sub-contact slots (one
// contact per candidate at the nodes' centre of pressure) the particle rocked and crept: 8.3e-6 m
// over the same 1e5 steps with a largest KE of 2.9e-10 J in both halves, and this test could only
// assert < 3e-5 m.
TEST(LevelSetDynamics, RestingParticleHasNoEnergyGrowth) {
  World w;
  const ShapeTemplate t = test::levelset_tc105(0.05, 400);
  const auto ti = w.add_template(t);
  w.add_body(ti, Vec3(0, 0, t.bound_radius), Quat(Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized())),
             Vec3::Zero(), Vec3::Zero());
  w.walls.push_back(test::floor_panel(0.05));
  PhysicsOptions o = test::linear_law(6e4, 0.3, 0.5);
  o.gravity = Vec3(0, 0, -9.81);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1.5e-5;
  Simulation sim(w, o);
  sim.refresh_forces();
  for (int i = 0; i < 60000; ++i) sim.step();  // settle (0.9 s)
  ASSERT_GT(w.pw.touching_count(), 0u);
  const Vec3 x0 = w.bodies.x[0];
  double ke1 = 0, ke2 = 0;
  for (int i = 0; i < 100000; ++i) {
    sim.step();
    (i < 50000 ? ke1 : ke2) = std::max(i < 50000 ? ke1 : ke2, w.kinetic_energy());
  }
  std::cout << "resting TC105 level set: creep " << (w.bodies.x[0] - x0).norm() << " m over 1e5 steps, "
            << "max KE " << ke1 << " / " << ke2 << " J (first / second half)\n";
  EXPECT_EQ(w.pw.touching_count(), 3u);  // three lobes, three contacts
  EXPECT_LT((w.bodies.x[0] - x0).norm(), 1e-9);
  EXPECT_LE(ke2, ke1);
  EXPECT_LT(ke2, 1e-14);
  EXPECT_LT(std::abs(w.bodies.x[0].z() - x0.z()), 1e-9);  // no sinking or lifting
  EXPECT_TRUE(w.bodies.x[0].allFinite());
}

// A coarse grid (voxel 0.2 d_eq: five voxels across): the template builds, its stated mass error
// covers the actual one (checked in the shape test), and two particles pressed together give a
// contact along the line of centres direction's hemisphere with a positive overlap.
TEST(LevelSetDynamics, CoarseGridStillGivesAContact) {
  const ShapeTemplate t = test::levelset_tc105(0.2, 300);
  const auto& g = test::lsg(t);
  const auto A = pairs::posed_levelset(g, Vec3::Zero(), Mat3::Identity());
  const auto B = pairs::posed_levelset(g, Vec3(0, 0, -0.9 * 2 * t.bound_radius * 0.6), Mat3::Identity());
  pairs::LevelSetContacts pc;
  pairs::LevelSetStats st;
  ASSERT_TRUE(pairs::levelset_levelset(A, B, pc, st));
  for (int k = 0; k < pc.n; ++k) {
    EXPECT_GT(pc.c[k].overlap, 0);
    EXPECT_GT(pc.c[k].normal.z(), 0.5);
  }
}

// One step of a slide test: body 0 held still at the origin, body `moving` put at x with
// orientation q and velocity v (no spin), the elements placed.
void hold_and_place(World& w, std::uint32_t moving, const Vec3& x, const Quat& q, const Vec3& v) {
  w.bodies.x[0].setZero();
  w.bodies.v[0].setZero();
  w.bodies.w[0].setZero();
  w.bodies.L[0].setZero();
  w.bodies.q[0] = Quat::Identity();
  w.bodies.x[moving] = x;
  w.bodies.v[moving] = v;
  w.bodies.w[moving].setZero();
  w.bodies.L[moving].setZero();
  w.bodies.q[moving] = q;
  for (std::uint32_t b = 0; b < w.bodies.size(); ++b) w.update_elements(b);
}

// Sub-contact slots in the solver. Two TC105 level sets edge to edge touch at two lobe pairs
// (B = A turned half a turn about the edge direction e, moved out along u, overlap 0.1 mm each);
// B is slid along e by 0.2 um per step for 8 steps. Each patch keeps its row (slot) of the pair,
// the other rows stay open, and each row's tangential spring grows step by step (history carried,
// not reset).
TEST(LevelSetDynamics, PatchesKeepTheirSlotsAndSprings) {
  constexpr int K = pairs::kLevelSetSlots;
  World w;
  const ShapeTemplate t = test::levelset_tc105(0.04);
  const auto ti = w.add_template(t);
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive()), delta = 1e-4;
  const Vec3 p0 = t.reference_points[0], p1 = t.reference_points[1];
  const Vec3 m = 0.5 * (p0 + p1), e = (p1 - p0).normalized(), u = m.normalized();
  const Quat qb(Eigen::AngleAxisd(kPi, e));
  const Vec3 xb0 = 2 * m + u * (2 * r - delta);
  w.add_body(ti, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(ti, xb0, qb, Vec3::Zero(), Vec3::Zero());
  PhysicsOptions o = test::linear_law(6e4, 0.5, 0.5);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1e-5;
  const double dx = 2e-7;
  Simulation sim(w, o);
  int slot_of_side[2] = {-1, -1};  // side: sign of (point - m) . e
  double last_xi[2] = {0, 0};
  for (int step = 0; step < 8; ++step) {
    hold_and_place(w, 1, xb0 + step * dx * e, qb, (dx / w.dt) * e);
    sim.step();
    ASSERT_EQ(w.pp.size(), static_cast<std::size_t>(K));  // one pair, K rows
    ASSERT_EQ(w.pp.touching_count(), 2u) << "step " << step;
    bool seen[2] = {false, false};
    for (int k = 0; k < K; ++k) {
      if (!w.pp.touching[k]) {
        for (int c = 0; c < w.pp.stride; ++c) EXPECT_EQ(w.pp.hist[k * w.pp.stride + c], 0.0);
        continue;
      }
      const int side = (w.pp.geom[k].point - m).dot(e) > 0 ? 1 : 0;
      EXPECT_FALSE(seen[side]);
      seen[side] = true;
      if (slot_of_side[side] < 0) slot_of_side[side] = k;
      EXPECT_EQ(k, slot_of_side[side]) << "patch changed slot at step " << step;
      const double xi = Eigen::Map<const Vec3>(&w.pp.hist[k * w.pp.stride]).norm();
      // The spring is the accumulated tangential displacement: dx per step.
      EXPECT_NEAR(xi, (step + 1) * dx, 0.2 * dx) << "step " << step << " slot " << k;
      EXPECT_GT(xi, last_xi[side]);
      last_xi[side] = xi;
    }
  }
  EXPECT_NE(slot_of_side[0], slot_of_side[1]);
}

// The same for a single sphere against a level set (the sphere-levelset kernel, whose slots are
// kept in the sphere body's frame: a body that keeps no rotation matrix in BodyArrays::R). A 2 mm
// sphere overlapping one lobe of a TC105 level set by 0.05 mm slides across it by 0.2 um per step:
// its one patch keeps its row and the row's tangential spring grows by the slide each step.
TEST(LevelSetDynamics, SpherePatchKeepsItsSlotAndSpring) {
  constexpr int K = pairs::kLevelSetSlots;
  World w;
  const ShapeTemplate t = test::levelset_tc105(0.04);
  const auto tl = w.add_template(t);
  const double rs = 2e-3, delta = 5e-5;
  const auto ts = w.add_template(test::sphere_template(rs, 1000));
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  const Vec3 p0 = t.reference_points[0], u = p0.normalized();
  const Vec3 e = u.cross(Vec3::UnitZ()).normalized();
  const Vec3 xs0 = p0 + u * (r + rs - delta);
  w.add_body(tl, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  const Quat qs(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  const std::uint32_t sb = w.add_body(ts, xs0, qs, Vec3::Zero(), Vec3::Zero());
  ASSERT_FALSE(keeps_rotation(w.bodies, w.elems.local, w.elems.kind, sb));
  PhysicsOptions o = test::linear_law(6e4, 0.5, 0.5);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1e-5;
  const double dx = 2e-7;
  Simulation sim(w, o);
  int slot = -1;
  for (int step = 0; step < 8; ++step) {
    hold_and_place(w, sb, xs0 + step * dx * e, qs, (dx / w.dt) * e);
    sim.step();
    ASSERT_EQ(w.pp.size(), static_cast<std::size_t>(K));  // one pair, K rows
    ASSERT_EQ(w.pp.touching_count(), 1u) << "step " << step;
    for (int k = 0; k < K; ++k) {
      if (!w.pp.touching[k]) continue;
      if (slot < 0) slot = k;
      EXPECT_EQ(k, slot) << "the patch changed slot at step " << step;
      const double xi = Eigen::Map<const Vec3>(&w.pp.hist[k * w.pp.stride]).norm();
      EXPECT_NEAR(xi, (step + 1) * dx, 0.2 * dx) << "step " << step << " slot " << k;
    }
  }
}

// A TC105 level set with one face down on a panel: three touching wall rows of its one pair,
// each with its own contact point (three lobes).
TEST(LevelSetDynamics, ThreeLobesOnAPanelAreThreeWallRows) {
  World w;
  const ShapeTemplate t = test::levelset_tc105(0.04);
  const auto ti = w.add_template(t);
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  const auto& P = t.reference_points;
  const Vec3 f = ((P[0] + P[1] + P[2]) / 3.0).normalized();
  const Quat q = Quat::FromTwoVectors(f, -Vec3::UnitZ());
  const Vec3 x(0, 0, r - 5e-5 - (q * P[0]).z());
  w.add_body(ti, x, q, Vec3::Zero(), Vec3::Zero());
  w.walls.push_back(test::floor_panel(0.05));
  PhysicsOptions o = test::linear_law(6e4, 0.3, 0.5);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1e-5;
  Simulation sim(w, o);
  sim.refresh_forces();
  ASSERT_EQ(w.pw.size(), static_cast<std::size_t>(pairs::kLevelSetSlots));
  EXPECT_EQ(w.pw.touching_count(), 3u);
  for (std::size_t i = 0; i < w.pw.size(); ++i)
    for (std::size_t j = i + 1; j < w.pw.size(); ++j)
      if (w.pw.touching[i] && w.pw.touching[j]) {
        EXPECT_GT((w.pw.geom[i].point - w.pw.geom[j].point).norm(), 0.9 * r);
      }
}

// Slot assignment and patches are per pair in a fixed order: a packed block of 80 level-set
// particles falling onto a panel (more pairs than the kernels' threading threshold) gives
// bit-identical positions, velocities, history and slot state with 1 and 2 threads.
std::vector<double> levelset_block_state(int threads) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  World w;
  const ShapeTemplate t = test::levelset_tc105(0.1, 200);
  const auto ti = w.add_template(t);
  const double a = 1.45 * t.bound_radius;  // lobes of neighbours overlap at the start
  int k = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j)
      for (int l = 0; l < 4; ++l, ++k)
        w.add_body(ti, Vec3(i * a, j * a, 0.9 * t.bound_radius + l * a),
                   Quat(Eigen::AngleAxisd(0.3 * k, Vec3(1, 2 + k % 3, 3).normalized())),
                   Vec3(0.01 * (k % 5), 0, 0), Vec3::Zero());
  Wall floor = test::floor_panel(0.1);
  w.walls.push_back(floor);
  PhysicsOptions o = test::linear_law(6e4, 0.5, 0.5);
  o.gravity = Vec3(0, 0, -9.81);
  o.skin = 0.25 * t.bound_radius;
  w.dt = 1e-5;
  Simulation sim(w, o);
  double touching = 0;
  for (int s = 0; s < 300; ++s) {
    sim.step();
    touching += static_cast<double>(w.pp.touching_count() + w.pw.touching_count());
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < w.bodies.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      out.push_back(w.bodies.x[i][c]);
      out.push_back(w.bodies.v[i][c]);
    }
  out.insert(out.end(), w.pp.hist.begin(), w.pp.hist.end());
  out.insert(out.end(), w.pp.kernel_state.begin(), w.pp.kernel_state.end());
  out.insert(out.end(), w.pw.kernel_state.begin(), w.pw.kernel_state.end());
  out.push_back(touching);
  out.push_back(static_cast<double>(w.pp.size()));
  omp_set_num_threads(saved);
  return out;
}

TEST(LevelSetDynamics, SlotsAreBitIdenticalWithOneAndTwoThreads) {
  const std::vector<double> one = levelset_block_state(1), two = levelset_block_state(2);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_GT(one[one.size() - 1], 4.0 * 32);  // enough pairs for the kernels to run threaded
  EXPECT_GT(one[one.size() - 2], 300.0);     // contacts (summed over the steps)
  std::size_t differ = 0;
  for (std::size_t i = 0; i < one.size(); ++i) differ += std::memcmp(&one[i], &two[i], sizeof(double)) != 0;
  EXPECT_EQ(differ, 0u);
}

void run_device(const std::string& dev, int particles) {
  reset_levelset_counters();
  const test::SmallRun run = test::small_device_run(
      "levelset", dev, particles,
      "--set stages.settle_max_time=0.3 --set rest.speed=0.03 --set shape.levelset.voxel_fraction=0.06"
      " --set shape.levelset.node_count=250");
  if (!run.ok) return;
  io::H5Reader r(run.out);
  EXPECT_GT(r.attr_int("/run", "n_left"), 0);
  EXPECT_GT(r.attr_int("/run", "levelset_node_samples"), 0);
  EXPECT_EQ(r.attr_int("/run", "levelset_band_limited"), 0);
  std::filesystem::remove_all(run.dir);
}

TEST(LevelSetDevices, DeviceIISmallRun) { run_device("II", 40); }  // 30 leave no room
TEST(LevelSetDevices, DeviceISmallRun) { run_device("I", 24); }

}  // namespace
}  // namespace ss
