// Deactivation of bodies at rest (solver/sleep.h): a resting layer falls asleep, stays where it
// is and costs no contact rows; a sleeper wakes when a falling body hits it, when the wall under
// it starts to move, and when the body it rests on is removed; a body touching a moving wall never
// sleeps; with deactivation off nothing changes; the decisions are the same on one and two
// threads.
#include "contact/wall.h"
#include "solver/integrator.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <cstring>
#include <numeric>
#include <vector>

namespace {

using ss::Vec3;

constexpr double kR = 1e-3;

ss::PhysicsOptions options(bool sleep, double speed = 1e-3, std::int64_t steps = 200) {
  ss::PhysicsOptions o;
  o.law.normal = "linear";
  o.law.damping = "viscous";
  o.law.tangential = "spring";
  o.particle_particle = ss::test::params(200, 0.5, 0.3);
  o.particle_wall = o.particle_particle;
  o.skin = 0.3 * kR;
  o.gravity = Vec3(0, 0, -9.81);
  o.sleep.on = sleep;
  o.sleep.speed = speed;
  o.sleep.steps = steps;
  return o;
}

/// A square layer of n x n spheres of radius r resting just above a floor panel, 2.2 r apart
/// (each touches only the floor), and the step.
void layer(ss::World& w, int n) {
  w.walls.push_back(ss::test::floor_panel(0.05));
  const auto t = w.add_template(ss::test::sphere_template(kR, 2500));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      w.add_body(t, Vec3(2.2 * kR * i, 2.2 * kR * j, 0.999 * kR), ss::Quat::Identity());
  w.dt = 1e-5;
}

std::int64_t rows(const ss::Simulation& s) {
  const auto& r = s.profile().cell_rows;
  return std::accumulate(r.begin(), r.end(), std::int64_t{0});
}

std::size_t asleep(const ss::Simulation& s) { return s.sleep().sleeping(); }

// Spheres settle on the floor, fall asleep once they stayed slower than the sleep speed for the
// sleep time, then keep their positions bit for bit and the contact pass computes no row.
TEST(Sleep, RestingLayerFallsAsleepStaysPutAndCostsNoRows) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 4);
  ss::Simulation sim(w, options(true));
  int steps = 0;
  while (asleep(sim) < w.bodies.size() && steps < 20000) {
    sim.step();
    ++steps;
  }
  ASSERT_EQ(asleep(sim), w.bodies.size()) << "the layer did not fall asleep in " << steps << " steps";
  EXPECT_GT(steps, 200);  // at least the sleep time
  EXPECT_EQ(w.pw.touching_count(), w.bodies.size());  // each rests on the floor
  const std::vector<Vec3> x = w.bodies.x;
  const std::vector<Vec3> f = w.pw.force;
  const Vec3 load = w.walls[0].force;
  const std::int64_t r0 = rows(sim);
  const auto rebuilds = sim.broad_phase().rebuilds();
  for (int k = 0; k < 500; ++k) {
    // A rebuild on the way (the lists are made anew, which zeroes every row's force and touching
    // flag): the frozen rows must keep theirs across it.
    if (k == 200) sim.broad_phase().invalidate();
    sim.step();
  }
  EXPECT_GT(sim.broad_phase().rebuilds(), rebuilds);
  EXPECT_EQ(rows(sim), r0) << "rows were computed between sleepers and a wall at rest";
  EXPECT_EQ(w.bodies.x, x);
  EXPECT_EQ(w.pw.force, f);  // the frozen rows keep their force (the wall's load stays)
  EXPECT_EQ(w.walls[0].force, load);
  EXPECT_EQ(w.pw.touching_count(), w.bodies.size());
  for (std::size_t i = 0; i < w.bodies.size(); ++i) EXPECT_EQ(w.bodies.v[i], Vec3::Zero());
  EXPECT_GE(sim.profile().asleep_body_steps, 500 * static_cast<std::int64_t>(w.bodies.size()));
  // The floor's load is the layer's weight: the frozen forces are those of bodies at rest, up to
  // the damping part of bodies slower than the sleep speed (here below 1 %).
  const double weight = 16 * w.bodies.mass[0] * 9.81;
  EXPECT_NEAR(-w.walls[0].force.z(), weight, 1e-2 * weight);
}

// On with a sleep speed of zero nothing can sleep: the run takes every new path (speeds written,
// sleep flags read, the rest counts kept) and ends on the bits of a run with deactivation off.
TEST(Sleep, NothingAsleepGivesTheBitsOfDeactivationOff) {
  const ss::test::OneThread one;
  ss::World a, b;
  layer(a, 3);
  layer(b, 3);
  // A sphere dropped on the layer, so that contacts come and go.
  for (ss::World* w : {&a, &b}) w->add_body(0, Vec3(kR, 0, 4 * kR), ss::Quat::Identity(), Vec3(0, 0, -0.1));
  ss::Simulation sa(a, options(false)), sb(b, options(true, 0.0));
  for (int k = 0; k < 3000; ++k) {
    sa.step();
    sb.step();
  }
  EXPECT_GT(b.pp.touching_count(), 0u);
  EXPECT_TRUE(b.pp.frozen.empty());
  EXPECT_TRUE(b.pw.frozen.empty());
  EXPECT_EQ(asleep(sb), 0u);
  EXPECT_EQ(a.bodies.x, b.bodies.x);
  EXPECT_EQ(a.bodies.v, b.bodies.v);
  EXPECT_EQ(a.bodies.L, b.bodies.L);
  EXPECT_EQ(a.pp.hist, b.pp.hist);
  EXPECT_EQ(sb.profile().asleep_body_steps, 0);
}

// A sleeper's displacement since the lists were built still counts towards the next rebuild
// (a wall moving on would otherwise close on it unseen): the body pass reports it.
TEST(Sleep, ASleepersDisplacementStillDecidesTheRebuild) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 2);
  std::vector<Vec3> ref = w.elems.pos;
  ref[0] -= Vec3(0.1 * kR, 0, 0);  // body 0 moved 0.1 r since the build
  const std::vector<double> inv_allow2(w.elems.size(), 1.0 / (0.15 * kR * 0.15 * kR));
  std::vector<std::uint8_t> slept(w.bodies.size(), 0);
  std::vector<double> speed(w.bodies.size(), 0.0);
  slept[0] = 1;
  ss::BodyStepOptions o;
  o.asleep = slept.data();
  o.speed = speed.data();
  const ss::BodyStepResult r = ss::step_bodies(w, o, &ref, &inv_allow2);
  EXPECT_NEAR(r.max_ratio2, (0.1 / 0.15) * (0.1 / 0.15), 1e-12);
  EXPECT_EQ(speed[0], 0.0);
}

/// Runs until every body of w sleeps (at most `limit` steps); returns the steps taken.
int until_asleep(ss::Simulation& sim, int limit = 20000) {
  int k = 0;
  while (asleep(sim) < sim.world().alive_count() && k < limit) {
    sim.step();
    ++k;
  }
  return k;
}

// A sphere dropped on a sleeping one wakes it at the impact; the sleeper then moves (it is
// pushed into the floor) and the pair's rows are computed again.
TEST(Sleep, AFallingBodyWakesTheSleeperItHits) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 1);
  ss::Simulation sim(w, options(true));
  until_asleep(sim);
  ASSERT_EQ(asleep(sim), 1u);
  const Vec3 x0 = w.bodies.x[0];
  // A second sphere 3 r above the first, falling from rest (it arrives in about 2500 steps).
  // Adding a body wakes every sleeper (the lists do not know it yet); the first sphere, at rest
  // and touching nothing that moves, sleeps again before the second arrives.
  w.add_body(0, x0 + Vec3(0, 0, 5 * kR), ss::Quat::Identity());
  sim.broad_phase().invalidate();
  sim.step();
  EXPECT_FALSE(sim.sleep().asleep()[0]);
  for (int k = 0; k < 1000 && !sim.sleep().asleep()[0]; ++k) sim.step();
  ASSERT_TRUE(sim.sleep().asleep()[0]) << "the first sphere did not sleep again";
  ASSERT_EQ(w.pp.touching_count(), 0u);
  bool woke = false;
  for (int k = 0; k < 5000 && !woke; ++k) {
    sim.step();
    woke = !sim.sleep().asleep()[0];
  }
  ASSERT_TRUE(woke) << "the sleeper did not wake when hit";
  EXPECT_GT(w.pp.touching_count(), 0u);  // it woke at the impact
  for (int k = 0; k < 50; ++k) sim.step();
  EXPECT_NE(w.bodies.x[0], x0) << "the woken sphere did not move";
}

// A wall that starts to move wakes every sleeper (a stage begins); while the floor moves, the
// bodies on it stay awake; once it stops, they sleep again.
TEST(Sleep, AMovingWallWakesTheBodiesAndKeepsThemAwake) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 2);
  // The sleep speed is ten times the floor's: the dragged bodies stay slower than it (their
  // fastest points move at about the floor's speed), so only the moving wall keeps them awake.
  ss::PhysicsOptions o = options(true, 5e-3);
  o.moving_walls = true;
  ss::Simulation sim(w, o);
  until_asleep(sim);
  ASSERT_EQ(asleep(sim), 4u);
  // The floor slides sideways, slower than the sleep speed: friction drags the bodies, which
  // must not sleep while they touch a moving wall even though they are slow.
  w.walls[0].velocity = Vec3(0.5e-3, 0, 0);
  const double x_before = w.bodies.x[0].x();
  for (int k = 0; k < 3000; ++k) {
    sim.step();
    ASSERT_EQ(asleep(sim), 0u) << "a body slept on a moving wall at step " << k;
  }
  EXPECT_GT(w.bodies.x[0].x() - x_before, 1e-6) << "the bodies were not dragged";
  w.walls[0].velocity.setZero();
  const int k = until_asleep(sim);
  EXPECT_EQ(asleep(sim), 4u) << "not asleep again " << k << " steps after the floor stopped";
}

// A wall at rest within the skin of a sleeper starts to move towards it: the sleeper must be
// pushed, not passed through (its candidate with the wall is no longer frozen once the wall
// moves, although they did not touch when it started).
TEST(Sleep, AWallThatStartsToMoveTowardsASleeperPushesIt) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 1);
  // A vertical panel 0.2 r from the sphere's surface (the skin is 0.3 r), facing it.
  ss::Wall side;
  side.kind = ss::kWallPanel;
  side.origin = Vec3(-1.2 * kR, 0, kR);
  side.normal = Vec3::UnitX();
  side.u = Vec3::UnitY();
  side.v = Vec3::UnitZ();
  side.half_u = side.half_v = 0.01;
  w.walls.push_back(side);
  ss::PhysicsOptions o = options(true);
  o.moving_walls = true;
  ss::Simulation sim(w, o);
  until_asleep(sim);
  ASSERT_EQ(asleep(sim), 1u);
  ASSERT_EQ(w.pw.size(), 2u);  // the floor and the side panel are candidates
  const double x0 = w.bodies.x[0].x();
  // 0.2 m/s: it touches after 100 steps; 130 steps take it 0.26 r, less than the skin, so no
  // rebuild comes between (a rebuild would unfreeze the rows by itself).
  w.walls[1].velocity = Vec3(0.2, 0, 0);
  const auto rebuilds = sim.broad_phase().rebuilds();
  for (int k = 0; k < 130; ++k) sim.step();
  ASSERT_EQ(sim.broad_phase().rebuilds(), rebuilds);
  EXPECT_FALSE(sim.sleep().asleep()[0]);
  EXPECT_GT(w.bodies.x[0].x() - x0, 1e-3 * kR) << "the wall passed into the sleeper";
}

/// Two spheres stacked on a floor panel, the upper one resting on the lower one only.
void stack(ss::World& w) {
  w.walls.push_back(ss::test::floor_panel(0.05));
  const auto t = w.add_template(ss::test::sphere_template(kR, 2500));
  w.add_body(t, Vec3(0, 0, 0.999 * kR), ss::Quat::Identity());
  w.add_body(t, Vec3(0, 0, 2.998 * kR), ss::Quat::Identity());
  w.dt = 1e-5;
}

// Two spheres stacked on the floor sleep; a rebuild of the lists (which zeroes every row's
// touching flag and force) leaves their particle and wall contacts as they were.
TEST(Sleep, FrozenContactsKeepTheirStateAcrossARebuild) {
  const ss::test::OneThread one;
  ss::World w;
  stack(w);
  ss::Simulation sim(w, options(true));
  until_asleep(sim);
  ASSERT_EQ(asleep(sim), 2u);
  ASSERT_EQ(w.pp.touching_count(), 1u);
  const std::vector<Vec3> fp = w.pp.force, fw = w.pw.force;
  const std::vector<std::uint8_t> tp = w.pp.touching;
  const auto rebuilds = sim.broad_phase().rebuilds();
  sim.broad_phase().invalidate();
  for (int k = 0; k < 10; ++k) sim.step();
  ASSERT_GT(sim.broad_phase().rebuilds(), rebuilds);
  EXPECT_EQ(w.pp.touching, tp);
  EXPECT_EQ(w.pp.force, fp);
  EXPECT_EQ(w.pw.force, fw);
  EXPECT_LT(w.pp.force[0].z(), 0.0);  // the upper sphere presses on the lower one (A)
  EXPECT_EQ(asleep(sim), 2u);
}

// A sleeper whose support is removed (a sink) wakes and falls.
TEST(Sleep, RemovingTheSupportWakesTheSleeper) {
  const ss::test::OneThread one;
  ss::World w;
  // The stack, and a third sphere on the floor beside it (which stays asleep: nothing it
  // touches changes).
  stack(w);
  w.add_body(0, Vec3(5 * kR, 0, 0.999 * kR), ss::Quat::Identity());
  ss::Simulation sim(w, options(true));
  until_asleep(sim);
  ASSERT_EQ(asleep(sim), 3u);
  const double z1 = w.bodies.x[1].z();
  w.kill_body(0);
  sim.broad_phase().invalidate();
  sim.step();
  EXPECT_FALSE(sim.sleep().asleep()[1]) << "the sleeper on the removed body did not wake";
  EXPECT_TRUE(sim.sleep().asleep()[2]) << "a sleeper that touched nothing removed woke";
  for (int k = 0; k < 200; ++k) sim.step();
  EXPECT_LT(w.bodies.x[1].z(), z1 - 1e-5) << "the woken body did not fall";
}

// A body touching a fast one does not fall asleep, even while it is itself slow: a sphere on
// the floor carries a second one exactly on top, spinning about the vertical at 50 rad/s (its
// fastest point at 50 mm/s) without friction, so that nothing drags or tips either of them.
TEST(Sleep, ABodyTouchingAMovingOneDoesNotSleep) {
  const ss::test::OneThread one;
  ss::World w;
  layer(w, 1);
  w.add_body(0, Vec3(0, 0, 2.998 * kR), ss::Quat::Identity(), Vec3::Zero(), Vec3(0, 0, 50));
  ss::PhysicsOptions o = options(true, 1e-3, 100);
  o.particle_particle = ss::test::params(200, 0.0, 0.3);
  o.particle_wall = ss::test::params(200, 0.0, 0.3);
  ss::Simulation sim(w, o);
  for (int k = 0; k < 2000; ++k) sim.step();
  EXPECT_EQ(w.pp.touching_count(), 1u);
  EXPECT_GT(w.bodies.w[1].z(), 49.0);
  EXPECT_LT(w.bodies.v[0].norm(), 1e-4);  // the lower sphere is at rest...
  EXPECT_FALSE(sim.sleep().asleep()[0]);  // ...but touches a moving body
  EXPECT_FALSE(sim.sleep().asleep()[1]);
}

/// Positions after a settling run of 600 dimer-free spheres in a heap on the floor with
/// deactivation on (bodies sleep part of the way), on `threads` threads; and the count asleep.
std::vector<double> settling_state(int threads, std::size_t* n_asleep) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  ss::World w;
  w.walls.push_back(ss::test::floor_panel(0.05));
  const auto t = w.add_template(ss::test::sphere_template(kR, 2500));
  // 600 spheres in two loose layers (above the parallel body count of the body pass).
  for (int i = 0; i < 600; ++i) {
    const int l = i / 300, k = i % 300;
    w.add_body(t, Vec3(2.05 * kR * (k % 20) + (l ? kR : 0), 2.05 * kR * (k / 20) + (l ? kR : 0),
                       0.999 * kR + l * 1.5 * kR),
               ss::Quat::Identity());
  }
  w.dt = 1e-5;
  ss::Simulation sim(w, options(true, 2e-3, 50));
  for (int k = 0; k < 4000; ++k) sim.step();
  *n_asleep = sim.sleep().sleeping();
  std::vector<double> out;
  for (std::size_t i = 0; i < w.bodies.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      out.push_back(w.bodies.x[i][c]);
      out.push_back(w.bodies.v[i][c]);
    }
  for (auto s : sim.sleep().asleep()) out.push_back(s);
  omp_set_num_threads(saved);
  return out;
}

TEST(Sleep, DecisionsAreTheSameOnOneAndTwoThreads) {
  std::size_t n1 = 0, n2 = 0;
  const auto one = settling_state(1, &n1);
  const auto two = settling_state(2, &n2);
  EXPECT_GT(n1, 0u) << "nothing slept: the test does not reach the sleep logic";
  EXPECT_LT(n1, 600u) << "everything slept: the test does not see wakes and rests mixed";
  EXPECT_EQ(n1, n2);
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
}

}  // namespace
