// Broad phase (cell grid + Verlet skin): the candidate lists are compared with a brute-force
// O(n^2) search written here; history survives rebuilds; dead bodies are dropped; the rebuild
// criterion fires at half the skin, or at a loose element's own allowance, and no touching pair
// is ever missing from the lists; a run ends on the same bits with and without the loose
// allowance, and with 1 and 2 threads.
#include "contact/wall.h"
#include "solver/broadphase.h"
#include "solver/integrator.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/levelset_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <map>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

namespace {

using ss::Quat;
using ss::Vec3;
using Pair = std::pair<std::uint32_t, std::uint32_t>;

/// Sets the OpenMP thread count for a scope (restored on exit).
class Threads {
 public:
  explicit Threads(int n) : saved_(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~Threads() { omp_set_num_threads(saved_); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;

 private:
  int saved_;
};

/// A two-sphere clump (members at +-0.6 r along the body x axis, radius r). The mass properties
/// are a plausible approximation: the broad phase does not use them.
ss::ShapeTemplate dimer(double r, double rho) {
  ss::ShapeTemplate t;
  t.representation = "clump";
  t.density = rho;
  t.volume = 2 * 4.0 / 3.0 * ss::kPi * r * r * r;
  t.mass = rho * t.volume;
  t.inertia = t.mass * r * r * Vec3(0.4, 0.76, 0.76);
  t.isotropic = false;
  t.elements.push_back({ss::kElemSphere, Vec3(-0.6 * r, 0, 0), r});
  t.elements.push_back({ss::kElemSphere, Vec3(0.6 * r, 0, 0), r});
  t.bound_radius = t.lever_arm = 1.6 * r;
  return t;
}

constexpr double kR = 1e-3;

/// n dimers (250: 500 spheres) of two sizes at random positions and orientations in a box of side
/// 20 r (n / 250)^(1/3) above a panel at z = 0 (the lowest ones within the skin of it), with random
/// velocities.
void random_cloud(ss::World& w, std::uint64_t seed, int n = 250) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double side = 20 * kR * std::cbrt(n / 250.0);
  ss::Wall floor;
  floor.kind = ss::kWallPanel;
  floor.origin = Vec3(side / 2, side / 2, 0);
  floor.normal = Vec3::UnitZ();
  floor.u = Vec3::UnitX();
  floor.v = Vec3::UnitY();
  floor.half_u = floor.half_v = 0.75 * side;
  w.walls.push_back(floor);
  const auto t0 = w.add_template(dimer(kR, 2500)), t1 = w.add_template(dimer(0.6 * kR, 2500));
  for (int i = 0; i < n; ++i) {
    const Vec3 x = side * Vec3(U(rng), U(rng), U(rng)) + Vec3(0, 0, 0.9 * kR);
    Quat qr(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    qr.normalize();
    const Vec3 v = 0.05 * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    w.add_body(i % 3 == 0 ? t1 : t0, x, qr, v, 20.0 * Vec3(U(rng) - 0.5, U(rng) - 0.5, 0));
  }
}

/// Brute force: element pairs (i < j) of different live bodies within r_i + r_j + skin, with
/// the same strict comparison of squared distances as a contact-range test.
std::vector<Pair> brute_pairs(const ss::World& w, double skin) {
  std::vector<Pair> out;
  const auto& E = w.elems;
  for (std::uint32_t i = 0; i < E.size(); ++i)
    for (std::uint32_t j = i + 1; j < E.size(); ++j) {
      if (!E.alive[i] || !E.alive[j] || E.body[i] == E.body[j]) continue;
      const double rs = (E.radius[i] + skin) + E.radius[j];
      if ((E.pos[j] - E.pos[i]).squaredNorm() < rs * rs) out.emplace_back(i, j);
    }
  return out;
}

std::vector<Pair> brute_walls(const ss::World& w, double skin) {
  std::vector<Pair> out;
  for (std::uint32_t i = 0; i < w.elems.size(); ++i)
    for (std::uint32_t k = 0; k < w.walls.size(); ++k)
      if (w.elems.alive[i] && ss::wall_distance(w.walls[k], w.elems.pos[i]) < w.elems.radius[i] + skin)
        out.emplace_back(i, k);
  return out;
}

std::vector<Pair> candidates(const ss::ContactSet& s) {
  std::vector<Pair> out;
  for (std::size_t k = 0; k < s.size(); ++k) out.emplace_back(s.a[k], s.b[k]);
  return out;
}

ss::PhysicsOptions options() {
  ss::PhysicsOptions o;
  o.law.normal = "linear";
  o.law.damping = "viscous";
  o.law.tangential = "spring";
  o.particle_particle = ss::test::params(50, 0.5, 0.5);
  o.particle_wall = o.particle_particle;
  o.skin = 0.3 * kR;
  return o;
}

// The grid finds exactly the brute-force candidate set, in (a, b) order, with no pair of one
// body, and the wall candidates are the elements within r + skin of the wall.
// The build is threaded by element ranges: done with 2 threads (and 1, further down).
TEST(BroadPhase, CandidatesEqualTheBruteForceList) {
  ss::World w;
  random_cloud(w, 7);
  ASSERT_EQ(w.elems.size(), 500u);
  const ss::PhysicsOptions o = options();
  ss::Simulation sim(w, o);
  {
    const Threads two(2);
    sim.broad_phase().rebuild(w);
  }
  const std::vector<Pair> got = candidates(w.pp), want = brute_pairs(w, o.skin);
  ASSERT_GT(want.size(), 200u);  // a dense cloud: the test means something
  EXPECT_EQ(got, want);          // same pairs, same (a, b) order
  for (std::size_t k = 0; k < w.pp.size(); ++k)
    EXPECT_NE(w.elems.body[w.pp.a[k]], w.elems.body[w.pp.b[k]]) << k;
  const std::vector<Pair> wall_want = brute_walls(w, o.skin);
  ASSERT_GT(wall_want.size(), 5u);
  std::vector<Pair> wall_got = candidates(w.pw);
  std::sort(wall_got.begin(), wall_got.end());
  EXPECT_EQ(wall_got, wall_want);
  // After the bodies move (200 steps), a rebuild still matches the brute force.
  const Threads one(1);
  sim.run_steps(200);
  sim.broad_phase().rebuild(w);
  EXPECT_EQ(candidates(w.pp), brute_pairs(w, o.skin));
}

// History of a candidate that persists across a rebuild stays attached to its (a, b); a new
// candidate starts with zero history.
TEST(BroadPhase, HistoryOfAPersistingPairSurvivesARebuild) {
  ss::World w;
  random_cloud(w, 11);
  const ss::PhysicsOptions o = options();
  ss::Simulation sim(w, o);
  ss::BroadPhase& bp = sim.broad_phase();
  bp.rebuild(w);
  const int st = w.pp.stride;
  ASSERT_EQ(st, 3);
  // Tag every candidate's history with its own (a, b, k).
  std::set<Pair> before;
  for (std::size_t k = 0; k < w.pp.size(); ++k) {
    w.pp.hist[k * st + 0] = w.pp.a[k];
    w.pp.hist[k * st + 1] = w.pp.b[k];
    w.pp.hist[k * st + 2] = 1000.0 + static_cast<double>(k);
    before.insert({w.pp.a[k], w.pp.b[k]});
  }
  for (std::size_t k = 0; k < w.pw.size(); ++k) w.pw.hist[k * st] = 7.0 + w.pw.a[k];
  // Move every body a little (random, up to 0.4 skin): some pairs leave, some come.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (std::uint32_t b = 0; b < w.bodies.size(); ++b) {
    w.bodies.x[b] += 0.4 * o.skin / std::sqrt(3.0) * Vec3(U(rng), U(rng), U(rng));
    w.update_elements(b);
  }
  bp.invalidate();
  ASSERT_TRUE(bp.needs_rebuild(w));
  bp.rebuild(w);
  ASSERT_EQ(candidates(w.pp), brute_pairs(w, o.skin));
  std::size_t kept = 0, fresh = 0;
  std::set<double> tags;
  for (std::size_t k = 0; k < w.pp.size(); ++k) {
    const Pair p{w.pp.a[k], w.pp.b[k]};
    if (before.count(p)) {
      ++kept;
      EXPECT_EQ(w.pp.hist[k * st + 0], p.first);
      EXPECT_EQ(w.pp.hist[k * st + 1], p.second);
      EXPECT_GE(w.pp.hist[k * st + 2], 1000.0);
      tags.insert(w.pp.hist[k * st + 2]);
    } else {
      ++fresh;
      for (int c = 0; c < st; ++c) EXPECT_EQ(w.pp.hist[k * st + c], 0.0);
    }
  }
  EXPECT_EQ(tags.size(), kept);  // each old history went to exactly one new candidate
  EXPECT_GT(kept, 100u);
  EXPECT_GT(fresh + (before.size() - kept), 0u);  // the list did change
  for (std::size_t k = 0; k < w.pw.size(); ++k) {
    if (w.pw.hist[k * st] != 0.0) {
      EXPECT_EQ(w.pw.hist[k * st], 7.0 + w.pw.a[k]);
    }
  }
}

// Sub-contact slots: a level-set pair (levelset-levelset, sphere-levelset, levelset-wall) is
// kLevelSetSlots consecutive rows with the same (a, b), sphere pairs one row; after a rebuild each
// persisting pair's rows are again consecutive, and the history and kernel state of each slot row
// went to the same slot of the same pair (not shuffled between slots); every row is in the gather
// lists of its bodies.
TEST(BroadPhase, SlotRowsKeepTheirHistoryAcrossARebuild) {
  constexpr int K = ss::pairs::kLevelSetSlots;
  ss::World w;
  const ss::ShapeTemplate ls = ss::test::levelset_tc105(0.2, 100);
  const auto tl = w.add_template(ls), ts = w.add_template(ss::test::sphere_template(2e-3, 1000));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double side = 6 * ls.bound_radius;
  for (int i = 0; i < 40; ++i) {
    Quat q(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    q.normalize();
    w.add_body(i % 4 == 3 ? ts : tl, side * Vec3(U(rng), U(rng), U(rng)), q);
  }
  ss::Wall floor = ss::test::floor_panel(side);
  floor.origin = Vec3(0.5 * side, 0.5 * side, 0.3 * ls.bound_radius);
  w.walls.push_back(floor);
  ss::PhysicsOptions o = options();
  o.skin = 0.3 * ls.bound_radius;
  ss::Simulation sim(w, o);
  ss::BroadPhase& bp = sim.broad_phase();
  bp.rebuild(w);
  const int st = w.pp.stride, ks = w.pp.kernel_stride;
  ASSERT_EQ(st, 3);
  ASSERT_GE(ks, ss::pairs::kLevelSetSlotState);
  ASSERT_GE(w.pw.kernel_stride, ss::pairs::kLevelSetSlotState);
  // Runs of equal (a, b): K rows unless both are spheres.
  auto check_runs = [&](const ss::ContactSet& s, bool wall_set, std::size_t* n_multi) {
    for (std::size_t i = 0; i < s.size();) {
      std::size_t j = i;
      while (j < s.size() && s.a[j] == s.a[i] && s.b[j] == s.b[i]) ++j;
      const bool multi = w.elems.kind[s.a[i]] == ss::kElemLevelSet ||
                         (!wall_set && w.elems.kind[s.b[i]] == ss::kElemLevelSet);
      EXPECT_EQ(j - i, multi ? static_cast<std::size_t>(K) : 1u) << i;
      *n_multi += multi;
      i = j;
    }
  };
  std::size_t multi_pp = 0, multi_pw = 0;
  check_runs(w.pp, false, &multi_pp);
  check_runs(w.pw, true, &multi_pw);
  ASSERT_GT(multi_pp, 10u);
  ASSERT_GT(multi_pw, 3u);
  // Tag each row: (a, b, slot index within its pair) in the history, a unique tag in the state.
  std::set<Pair> before;
  auto tag = [&](ss::ContactSet& s, double base, std::set<Pair>* keys) {
    for (std::size_t k = 0; k < s.size(); ++k) {
      const std::size_t slot = k > 0 && s.a[k - 1] == s.a[k] && s.b[k - 1] == s.b[k]
                                   ? static_cast<std::size_t>(s.hist[(k - 1) * st + 2]) + 1
                                   : 0;
      s.hist[k * st + 0] = s.a[k];
      s.hist[k * st + 1] = s.b[k];
      s.hist[k * st + 2] = static_cast<double>(slot);
      s.kernel_state[k * static_cast<std::size_t>(s.kernel_stride)] = base + static_cast<double>(k);
      if (keys) keys->insert({s.a[k], s.b[k]});
    }
  };
  tag(w.pp, 1000.0, &before);
  tag(w.pw, 5000.0, nullptr);
  // Old state per (a, b, slot), to compare after the rebuild.
  std::map<std::tuple<std::uint32_t, std::uint32_t, int>, double> old_pp, old_pw;
  for (std::size_t k = 0; k < w.pp.size(); ++k)
    old_pp[{w.pp.a[k], w.pp.b[k], static_cast<int>(w.pp.hist[k * st + 2])}] = w.pp.kernel_state[k * ks];
  for (std::size_t k = 0; k < w.pw.size(); ++k)
    old_pw[{w.pw.a[k], w.pw.b[k], static_cast<int>(w.pw.hist[k * st + 2])}] =
        w.pw.kernel_state[k * static_cast<std::size_t>(w.pw.kernel_stride)];
  // Move every body a little: some pairs leave, some come.
  for (std::uint32_t b = 0; b < w.bodies.size(); ++b) {
    w.bodies.x[b] += 0.4 * o.skin / std::sqrt(3.0) * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    w.update_elements(b);
  }
  bp.invalidate();
  bp.rebuild(w);
  std::size_t m2 = 0, m3 = 0;
  check_runs(w.pp, false, &m2);
  check_runs(w.pw, true, &m3);
  auto verify = [&](const ss::ContactSet& s, const std::map<std::tuple<std::uint32_t, std::uint32_t, int>, double>& old,
                    std::size_t* kept) {
    const auto kst = static_cast<std::size_t>(s.kernel_stride);
    std::size_t run = 0;  // first row of the current pair
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (k == 0 || s.a[k - 1] != s.a[k] || s.b[k - 1] != s.b[k]) run = k;
      const int slot = static_cast<int>(k - run);
      const auto it = old.find({s.a[k], s.b[k], slot});
      if (it == old.end()) {
        for (int c = 0; c < st; ++c) EXPECT_EQ(s.hist[k * st + c], 0.0) << k;
        EXPECT_EQ(s.kernel_state[k * kst], 0.0) << k;
        continue;
      }
      ++*kept;
      EXPECT_EQ(s.hist[k * st + 0], s.a[k]);
      EXPECT_EQ(s.hist[k * st + 1], s.b[k]);
      EXPECT_EQ(s.hist[k * st + 2], slot) << "slot history moved to another slot";
      EXPECT_EQ(s.kernel_state[k * kst], it->second) << "slot state moved to another slot";
    }
  };
  std::size_t kept_pp = 0, kept_pw = 0;
  verify(w.pp, old_pp, &kept_pp);
  verify(w.pw, old_pw, &kept_pw);
  EXPECT_GT(kept_pp, 4u * K);
  EXPECT_GT(kept_pw, 2u * K);
  // Gather lists: every row once from A and (pairs) once from B.
  std::vector<int> seen_a(w.pp.size(), 0), seen_b(w.pp.size(), 0);
  for (const std::int32_t e : w.pp.gather_entry) (e >= 0 ? seen_a[static_cast<std::size_t>(e)] : seen_b[static_cast<std::size_t>(-e - 1)])++;
  for (std::size_t k = 0; k < w.pp.size(); ++k) {
    EXPECT_EQ(seen_a[k], 1);
    EXPECT_EQ(seen_b[k], 1);
  }
  std::vector<int> seen_w(w.pw.size(), 0);
  for (const std::int32_t e : w.pw.gather_entry) seen_w[static_cast<std::size_t>(e)]++;
  for (std::size_t k = 0; k < w.pw.size(); ++k) EXPECT_EQ(seen_w[k], 1);
}

// A killed body's elements appear in no candidate (pairs or walls), and the rest of the list is
// the brute force over the live elements.
TEST(BroadPhase, KilledBodyLeavesTheCandidateLists) {
  ss::World w;
  random_cloud(w, 5);
  const ss::PhysicsOptions o = options();
  ss::Simulation sim(w, o);
  sim.broad_phase().rebuild(w);
  // Kill the body with the most candidates, and one touching the floor.
  std::vector<int> count(w.bodies.size(), 0);
  for (std::size_t k = 0; k < w.pp.size(); ++k) {
    ++count[w.elems.body[w.pp.a[k]]];
    ++count[w.elems.body[w.pp.b[k]]];
  }
  const auto victim =
      static_cast<std::uint32_t>(std::max_element(count.begin(), count.end()) - count.begin());
  ASSERT_GT(count[victim], 0);
  ASSERT_GT(w.pw.size(), 0u);
  const std::uint32_t floor_victim = w.elems.body[w.pw.a[0]];
  const Threads one(1);
  w.kill_body(victim);
  w.kill_body(floor_victim);
  sim.broad_phase().invalidate();
  sim.step();  // rebuilds, and a step with dead bodies runs
  for (std::size_t k = 0; k < w.pp.size(); ++k) {
    EXPECT_NE(w.elems.body[w.pp.a[k]], victim);
    EXPECT_NE(w.elems.body[w.pp.b[k]], victim);
    EXPECT_NE(w.elems.body[w.pp.a[k]], floor_victim);
    EXPECT_NE(w.elems.body[w.pp.b[k]], floor_victim);
  }
  for (std::size_t k = 0; k < w.pw.size(); ++k) {
    EXPECT_NE(w.elems.body[w.pw.a[k]], victim);
    EXPECT_NE(w.elems.body[w.pw.a[k]], floor_victim);
  }
  sim.broad_phase().rebuild(w);
  EXPECT_EQ(candidates(w.pp), brute_pairs(w, o.skin));
  // The dead bodies take no force and do not move.
  const Vec3 xv = w.bodies.x[victim];
  sim.run_steps(5);
  EXPECT_EQ(w.bodies.x[victim], xv);
  EXPECT_EQ(w.bodies.f[victim], Vec3::Zero());
}

// The lists cover every contact as long as no element moved more than skin / 2 (two elements
// approaching each other close the skin between them), or an element plus a wall more than the
// skin: just below stays valid, just above needs a rebuild.
TEST(BroadPhase, NeedsRebuildOnceAnElementMovedHalfTheSkin) {
  ss::World w;
  random_cloud(w, 9);
  const ss::PhysicsOptions o = options();
  ss::Simulation sim(w, o);
  ss::BroadPhase& bp = sim.broad_phase();
  bp.rebuild(w);
  EXPECT_FALSE(bp.needs_rebuild(w));
  const double s = o.skin;
  const Vec3 dir = Vec3(1, -2, 2) / 3.0;
  const std::uint32_t b = 17;
  const Vec3 x0 = w.bodies.x[b];
  w.bodies.x[b] = x0 + 0.49 * s * dir;
  w.update_elements(b);
  EXPECT_FALSE(bp.needs_rebuild(w));
  w.bodies.x[b] = x0 + 0.51 * s * dir;
  w.update_elements(b);
  EXPECT_TRUE(bp.needs_rebuild(w));
  // A rotation moves the elements too (members at 0.6 r from the centre).
  w.bodies.x[b] = x0;
  w.update_elements(b);
  EXPECT_FALSE(bp.needs_rebuild(w));
  const Quat q0 = w.bodies.q[b];
  const double lever = w.templates[w.bodies.tmpl[b]].elements[0].local.norm();
  const double chord = 0.6 * s;  // > skin / 2
  w.bodies.q[b] = Quat(Eigen::AngleAxisd(2 * std::asin(0.5 * chord / lever),
                                         q0 * Vec3::UnitZ())) * q0;
  w.update_elements(b);
  EXPECT_TRUE(bp.needs_rebuild(w));
  w.bodies.q[b] = q0;
  w.update_elements(b);
  EXPECT_FALSE(bp.needs_rebuild(w));
  // Walls: a wall moved by 0.6 skin alone is fine; with an element moved 0.45 skin it is not.
  w.walls[0].origin += Vec3(0, 0, 0.6 * s);
  EXPECT_FALSE(bp.needs_rebuild(w));
  w.bodies.x[b] = x0 + 0.45 * s * dir;
  w.update_elements(b);
  EXPECT_TRUE(bp.needs_rebuild(w));
  // After the rebuild the references are the new positions.
  bp.rebuild(w);
  EXPECT_FALSE(bp.needs_rebuild(w));
}

// Two dimers in line, no pair within the skin: every element is loose. The nearest two elements
// are a gap g = 1.0 r apart (centre distance less both radii and the skin), so each may move
// (s + g) / 2. Both moving 0.99 of that toward each other leaves them apart (the tight case of
// the bound); one moving 1.01 of it calls for a rebuild. A wall nearer than g lowers it.
TEST(BroadPhase, LooseElementMayMoveByItsClearance) {
  ss::World w;
  const auto t = w.add_template(dimer(kR, 2500));
  const ss::PhysicsOptions o = options();
  const double s = o.skin, g = 1.0 * kR;
  const double D = 1.2 * kR + 2 * kR + s + g;  // centre distance of the bodies
  w.add_body(t, Vec3::Zero(), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  w.add_body(t, Vec3(D, 0, 0), Quat::Identity(), Vec3::Zero(), Vec3::Zero());
  ss::Simulation sim(w, o);
  ss::BroadPhase& bp = sim.broad_phase();
  bp.rebuild(w);
  EXPECT_EQ(w.pp.size(), 0u);
  EXPECT_EQ(bp.loose(), 4u);
  const double a = 0.5 * (s + g);
  ASSERT_GT(a, 0.5 * s);
  auto place = [&](double xa, double xb) {
    w.bodies.x[0] = Vec3(xa, 0, 0);
    w.bodies.x[1] = Vec3(xb, 0, 0);
    w.update_elements(0);
    w.update_elements(1);
  };
  place(0.99 * a, D);
  EXPECT_FALSE(bp.needs_rebuild(w));
  place(1.01 * a, D);
  EXPECT_TRUE(bp.needs_rebuild(w));
  place(0.99 * a, D - 0.99 * a);
  EXPECT_FALSE(bp.needs_rebuild(w));
  const double gap_left = (w.elems.pos[2] - w.elems.pos[1]).norm() - 2 * kR;
  EXPECT_GT(gap_left, 0.0);        // still apart: the missing pair was safe to miss
  EXPECT_LT(gap_left, 0.02 * kR);  // and the bound is tight
  // The plain rule (clearance off) allows half the skin only.
  place(0, D);
  bp.set_clearance(false);
  bp.rebuild(w);
  EXPECT_EQ(bp.loose(), 0u);
  place(0.51 * s, D);
  EXPECT_TRUE(bp.needs_rebuild(w));
  // A panel 0.4 r below the elements' reach (r + s): the clearance becomes 0.4 r.
  bp.set_clearance(true);
  ss::Wall floor;
  floor.kind = ss::kWallPanel;
  floor.origin = Vec3(0, 0, -(kR + s + 0.4 * kR));
  floor.half_u = floor.half_v = 20 * kR;
  w.walls.push_back(floor);
  place(0, D);
  bp.rebuild(w);
  EXPECT_EQ(w.pw.size(), 0u);
  EXPECT_EQ(bp.loose(), 4u);
  const double aw = 0.5 * (s + 0.4 * kR);
  w.bodies.x[0] = Vec3(0, 0, -0.99 * aw);
  w.update_elements(0);
  EXPECT_FALSE(bp.needs_rebuild(w));
  w.bodies.x[0] = Vec3(0, 0, -1.01 * aw);
  w.update_elements(0);
  EXPECT_TRUE(bp.needs_rebuild(w));
  // An element near its allowance with the wall coming up: a rebuild.
  w.bodies.x[0] = Vec3(0, 0, -0.9 * aw);
  w.update_elements(0);
  EXPECT_FALSE(bp.needs_rebuild(w));
  w.walls[0].origin.z() += 0.6 * s;
  EXPECT_TRUE(bp.needs_rebuild(w));
}

/// 80 dimers in flight through a box of side 60 r onto a panel, fast (0.3 m/s) so that many
/// are loose and the lists are rebuilt often; `clearance` on or off.
struct DiluteRun {
  std::vector<double> state;
  std::int64_t rebuilds = 0;
  std::size_t checked = 0, missing = 0, beyond_half_skin = 0, touching = 0;
};
DiluteRun dilute_run(bool clearance, bool check) {
  const Threads one(1);
  ss::World w;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  ss::Wall floor;
  floor.kind = ss::kWallPanel;
  floor.origin = Vec3(30 * kR, 30 * kR, 0);
  floor.half_u = floor.half_v = 60 * kR;
  w.walls.push_back(floor);
  const auto t0 = w.add_template(dimer(kR, 2500));
  for (int i = 0; i < 80; ++i) {
    const Vec3 x = 60 * kR * Vec3(U(rng), U(rng), 0.5 * U(rng)) + Vec3(0, 0, 2 * kR);
    Quat qr(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    qr.normalize();
    const Vec3 v = 0.3 * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.8);
    w.add_body(t0, x, qr, v, 50.0 * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5));
  }
  w.dt = 2e-5;
  ss::PhysicsOptions o = options();
  o.gravity = Vec3(0, 0, -9.81);
  ss::Simulation sim(w, o);
  ss::BroadPhase& bp = sim.broad_phase();
  bp.set_clearance(clearance);
  DiluteRun r;
  for (int k = 0; k < 3000; ++k) {
    sim.step();
    r.touching += w.pp.touching_count();
    if (!check || bp.needs_rebuild(w)) continue;  // the next step rebuilds before its contacts
    // The lists stand for the next contact pass: every touching pair and wall contact is in them.
    const std::vector<Pair> have = candidates(w.pp);
    const std::set<Pair> pairs(have.begin(), have.end());
    const std::vector<Pair> have_w = candidates(w.pw);
    const std::set<Pair> walls(have_w.begin(), have_w.end());
    // Touching: the brute-force lists with no skin.
    for (const auto& [i, j] : brute_pairs(w, 0.0)) {
      ++r.checked;
      r.missing += pairs.count({i, j}) == 0 && pairs.count({j, i}) == 0;
    }
    for (const Pair& p : brute_walls(w, 0.0)) {
      ++r.checked;
      r.missing += walls.count(p) == 0;
    }
    const auto& E = w.elems;
    for (std::uint32_t i = 0; i < E.size(); ++i)
      r.beyond_half_skin += E.alive[i] && (E.pos[i] - bp.elem_ref()[i]).norm() > 0.5 * o.skin;
  }
  r.rebuilds = bp.rebuilds();
  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    for (int c = 0; c < 3; ++c) r.state.push_back(w.bodies.x[i][c]);
    for (int c = 0; c < 3; ++c) r.state.push_back(w.bodies.v[i][c]);
    for (int c = 0; c < 3; ++c) r.state.push_back(w.bodies.w[i][c]);
    for (int c = 0; c < 4; ++c) r.state.push_back(w.bodies.q[i].coeffs()[c]);
  }
  return r;
}

// Whenever the broad phase says its lists still stand, they hold every touching pair and wall
// contact, while loose elements move up to their own allowance (brute force after every step).
TEST(BroadPhase, NoTouchingPairIsMissingWhileLooseElementsMoveFarther) {
  const DiluteRun r = dilute_run(true, true);
  EXPECT_GT(r.touching, 1000u);          // bodies collide: there are contacts to miss
  EXPECT_GT(r.checked, 1000u);
  EXPECT_GT(r.beyond_half_skin, 1000u);  // loose elements used their larger allowance
  EXPECT_EQ(r.missing, 0u);
}

// Which candidates the lists hold does not change a result: the run ends on the same bits with
// the loose allowance and with the plain half-skin rule, in fewer rebuilds.
TEST(BroadPhase, LooseAllowanceChangesRebuildsNotResults) {
  const DiluteRun on = dilute_run(true, false), off = dilute_run(false, false);
  EXPECT_GT(on.touching, 1000u);
  ASSERT_EQ(on.state.size(), off.state.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < on.state.size(); ++i)
    differ += std::memcmp(&on.state[i], &off.state[i], sizeof(double)) != 0;
  EXPECT_EQ(differ, 0u);
  EXPECT_LT(on.rebuilds, off.rebuilds);
  RecordProperty("rebuilds_with_clearance", static_cast<int>(on.rebuilds));
  RecordProperty("rebuilds_plain", static_cast<int>(off.rebuilds));
}

/// Positions and orientations after 200 steps of a cloud of n dimers falling on the panel under
/// gravity.
std::vector<double> falling_cloud_state(int threads, int n = 250) {
  const Threads t(threads);
  ss::World w;
  random_cloud(w, 21, n);
  w.dt = 2e-6;
  ss::PhysicsOptions o = options();
  o.gravity = Vec3(0, 0, -9.81);
  ss::Simulation sim(w, o);
  std::size_t touching_steps = 0;
  for (int k = 0; k < 200; ++k) {
    sim.step();
    touching_steps += w.pp.touching_count() > 0 && w.pw.touching_count() > 0;
  }
  EXPECT_EQ(touching_steps, 200u);  // contacts (pairs and wall) all along: the forces matter
  std::vector<double> out;
  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    for (int c = 0; c < 3; ++c) out.push_back(w.bodies.x[i][c]);
    for (int c = 0; c < 3; ++c) out.push_back(w.bodies.v[i][c]);
    for (int c = 0; c < 4; ++c) out.push_back(w.bodies.q[i].coeffs()[c]);
  }
  for (const double h : w.pp.hist) out.push_back(h);
  return out;
}

// Determinism: every reduction is in a fixed order (per-body sums in row order, candidate lists
// concatenated by thread ranges in element order), so 1 and 2 threads give bit-identical results.
// (Fewer bodies than ss::kOmpMinBodies: the body pass is serial on both counts and the threads take
// the contact chunks as they come; the next test takes both passes by parts.)
/// The same bytes, and no value differs.
void expect_bit_identical(const std::vector<double>& one, const std::vector<double>& two) {
  ASSERT_EQ(one.size(), two.size());
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < one.size(); ++i) differ += one[i] != two[i];
  EXPECT_EQ(differ, 0u);
}

TEST(BroadPhase, RunIsBitIdenticalWithOneAndTwoThreads) {
  const int n = static_cast<int>(ss::kOmpMinBodies) - 28;
  expect_bit_identical(falling_cloud_state(1, n), falling_cloud_state(2, n));
}

// Above ss::kOmpMinBodies bodies each thread sums the rows of its part of the bodies
// (BodyPartition) while one thread sums them in one pass over all rows (scatter_contact_forces):
// the same bits still, with two threads and with more threads than cores (three and four parts,
// each thread runs its part's chunks of the contact pass too).
TEST(BroadPhase, RunIsBitIdenticalWithOneAndTwoThreadsAboveTheParallelBodyCount) {
  const int n = static_cast<int>(ss::kOmpMinBodies) + 88;
  const std::vector<double> one = falling_cloud_state(1, n);
  expect_bit_identical(one, falling_cloud_state(2, n));
  expect_bit_identical(one, falling_cloud_state(3, n));
  expect_bit_identical(one, falling_cloud_state(4, n));
}

// Each thread's working time in the two passes is kept per thread (the diagnostic of how evenly
// they share a step): on two threads above kOmpMinBodies both threads work in both passes, and
// no thread works longer than the steps took; on one thread only thread 0 does.
TEST(BroadPhase, ThreadsWorkingTimeIsKeptPerThread) {
  const int n = static_cast<int>(ss::kOmpMinBodies) + 88;
  for (int threads : {1, 2}) {
    const Threads t(threads);
    ss::World w;
    random_cloud(w, 21, n);
    w.dt = 2e-6;
    ss::Simulation sim(w, options());
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 50; ++k) sim.step();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const ss::Simulation::ThreadBusy& b = sim.thread_busy();
    ASSERT_GE(b.threads(), static_cast<std::size_t>(threads));
    for (std::size_t k = 0; k < b.threads(); ++k) {
      const bool works = k < static_cast<std::size_t>(threads);
      EXPECT_EQ(b.contacts(k) > 0, works) << threads << " threads, thread " << k;
      EXPECT_EQ(b.bodies(k) > 0, works) << threads << " threads, thread " << k;
      EXPECT_LE(b.contacts(k) + b.bodies(k), wall) << threads << " threads, thread " << k;
    }
    EXPECT_LE(b.contacts(0), sim.profile().contacts_s);
    EXPECT_LE(b.bodies(0), sim.profile().bodies_s);
  }
}

// A cloud of 300 dimers with its candidate rows made and their geometry computed (the partition
// tests' scene: more than 500 particle rows).
struct RefreshedCloud {
  ss::World w;
  ss::Simulation sim;
  explicit RefreshedCloud(std::uint64_t seed) : sim(cloud(w, seed), options()) {
    sim.refresh_forces();
    EXPECT_GT(w.pp.size(), 500u);
  }
  static ss::World& cloud(ss::World& w, std::uint64_t seed) {
    random_cloud(w, seed, 300);
    return w;
  }
};

// The partition of the bodies: contiguous parts that cover every body once, and per part exactly
// the rows that involve one of its bodies, each once, in row order, whichever side of the row
// the body is on (a row's b may belong to a lower body than its a: mixed-kind rows are ordered by
// kind first). It no longer fits once the rows are made anew.
TEST(BroadPhase, BodyPartitionListsEveryRowOfEachPartInRowOrder) {
  RefreshedCloud c(33);
  ss::World& w = c.w;
  ss::Simulation& sim = c.sim;
  ASSERT_GT(w.pw.size(), 4u);
  // A few rows turned round (b's body below a's), as mixed-kind categories hold them.
  for (std::size_t p = 0; p < w.pp.size(); p += 7) std::swap(w.pp.a[p], w.pp.b[p]);
  for (int parts : {1, 2, 3, 5}) {
    ss::BodyPartition P;
    ss::plan_body_partition(w, parts, P);
    ASSERT_TRUE(P.fits(w, parts));
    EXPECT_FALSE(P.fits(w, parts + 1));
    ASSERT_EQ(P.lo.size(), static_cast<std::size_t>(parts) + 1);
    EXPECT_EQ(P.lo.front(), 0u);
    EXPECT_EQ(P.lo.back(), w.bodies.size());
    for (int k = 0; k < parts; ++k) {
      EXPECT_LT(P.lo[k], P.lo[k + 1]) << "part " << k << " of " << parts << " is empty";
      for (std::uint32_t i = P.lo[k]; i < P.lo[k + 1]; ++i) EXPECT_EQ(P.owner[i], k);
    }
    auto check = [&](const ss::ContactSet& S, bool wall_set, const std::vector<std::uint32_t>& off,
                     const std::vector<std::uint32_t>& rows) {
      for (int k = 0; k < parts; ++k) {
        std::vector<std::uint32_t> expect;
        for (std::uint32_t p = 0; p < S.size(); ++p) {
          const auto in = [&](std::uint32_t e) {
            const std::uint32_t b = w.elems.body[e];
            return b >= P.lo[k] && b < P.lo[k + 1];
          };
          if (in(S.a[p]) || (!wall_set && in(S.b[p]))) expect.push_back(p);
        }
        const std::vector<std::uint32_t> got(rows.begin() + off[k], rows.begin() + off[k + 1]);
        EXPECT_EQ(got, expect) << (wall_set ? "wall" : "particle") << " rows of part " << k << " of " << parts;
      }
    };
    check(w.pp, false, P.pp_off, P.pp_rows);
    check(w.pw, true, P.pw_off, P.pw_rows);
    // The crossing rows: those whose bodies lie in two parts, in row order.
    std::vector<std::uint32_t> cross;
    for (std::uint32_t p = 0; p < w.pp.size(); ++p)
      if (P.owner[w.elems.body[w.pp.a[p]]] != P.owner[w.elems.body[w.pp.b[p]]]) cross.push_back(p);
    EXPECT_EQ(P.cross_rows, cross) << parts << " parts";
    if (parts > 1) {
      EXPECT_FALSE(cross.empty());
    }
  }
  // The rows made anew (a rebuild): a partition of the old ones no longer fits.
  for (std::size_t p = 0; p < w.pp.size(); p += 7) std::swap(w.pp.a[p], w.pp.b[p]);
  ss::BodyPartition P;
  ss::plan_body_partition(w, 2, P);
  ASSERT_TRUE(P.fits(w, 2));
  w.bodies.x[0].z() += 1.0;  // beyond the skin: the next refresh rebuilds the lists
  w.update_elements(0);
  sim.refresh_forces();
  EXPECT_FALSE(P.fits(w, 2));
}

// Each part of the body pass sums its own bodies' rows, the run of rows of one body as A in
// registers: a row turned round (its B the body of the run, its A in another part, as mixed-kind
// categories hold them) must go into the run's sums, not into memory that the run's store then
// overwrites. By parts, the same bits as the one pass over all rows, for every partition.
TEST(BroadPhase, ContactSumsByPartsEqualTheOnePassWithRowsTurnedRound) {
  RefreshedCloud c(33);
  ss::World& w = c.w;
  // Turned round: every row that crosses the parts of a partition in two and three.
  for (int parts : {2, 3}) {
    ss::BodyPartition P;
    ss::plan_body_partition(w, parts, P);
    for (const std::uint32_t p : P.cross_rows) std::swap(w.pp.a[p], w.pp.b[p]);
  }
  // Forces of every size on the rows (the sums' arithmetic is all that is tested), a couple
  // where the set has them.
  std::size_t touching = 0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (ss::ContactSet* S : {&w.pp, &w.pw})
    for (std::size_t p = 0; p < S->size(); ++p) {
      touching += S->touching[p];
      S->force[p] = Vec3(U(rng), U(rng), U(rng));
      if (S->has_couple) S->couple[p] = Vec3(U(rng), U(rng), U(rng));
    }
  ASSERT_GT(touching, 100u);
  ss::scatter_contact_forces(w);
  const std::vector<Vec3> f1 = w.bodies.f, t1 = w.bodies.t;
  for (int parts : {2, 3, 5}) {
    ss::BodyPartition P;
    ss::plan_body_partition(w, parts, P);
    ASSERT_TRUE(P.fits(w, parts));
    // The case is there: a touching row of a part whose A lies outside it and whose B is the
    // body of the part's last touching row as A.
    std::size_t into_run = 0;
    for (int k = 0; k < parts; ++k) {
      std::uint32_t run = ~0u;
      for (std::uint32_t r = P.pp_off[k]; r < P.pp_off[k + 1]; ++r) {
        const std::uint32_t p = P.pp_rows[r];
        if (!w.pp.touching[p]) continue;
        const std::uint32_t ia = w.elems.body[w.pp.a[p]], ib = w.elems.body[w.pp.b[p]];
        if (P.owner[ia] == k) run = ia;
        else into_run += ib == run;
      }
    }
    if (parts < 5) {
      EXPECT_GT(into_run, 0u) << parts << " parts";
    }
    for (auto& f : w.bodies.f) f = Vec3::Constant(1.0);  // stale values must not leak in
    for (auto& t : w.bodies.t) t = Vec3::Constant(1.0);
    ss::scatter_contact_forces_by_parts(w, P);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < w.bodies.size(); ++i)
      for (int k = 0; k < 3; ++k)
        differ += std::memcmp(&f1[i][k], &w.bodies.f[i][k], sizeof(double)) != 0 ||
                  std::memcmp(&t1[i][k], &w.bodies.t[i][k], sizeof(double)) != 0;
    EXPECT_EQ(differ, 0u) << parts << " parts";
  }
}

// A contact chunk never runs rows of two parts: it ends at the first row whose element a lies in
// the next part (rows ordered by a, as the broad phase makes them).
TEST(BroadPhase, ContactChunksEndWhereTheirPartDoes) {
  RefreshedCloud c(41);
  ss::World& w = c.w;
  for (int parts : {2, 3, 5}) {
    ss::BodyPartition P;
    ss::plan_body_partition(w, parts, P);
    auto owner = [&](const ss::ContactSet& S, std::size_t p) { return P.owner[w.elems.body[S.a[p]]]; };
    for (const ss::ContactSet* S : {&w.pp, &w.pw}) {
      ASSERT_FALSE(S->batches.empty());
      for (const auto& b : S->batches)
      for (std::size_t rows : {1u, 7u, 64u, 512u}) {
        std::size_t splits = 0;
        for (std::size_t i = b.begin; i < b.end;) {
          const std::size_t limit = std::min(b.end, i + rows);
          const std::size_t j = ss::part_chunk_end(w, P, *S, i, limit);
          ASSERT_GT(j, i);
          ASSERT_LE(j, limit);
          for (std::size_t p = i; p < j; ++p) ASSERT_EQ(owner(*S, p), owner(*S, i)) << "row " << p;
          if (j < limit) {
            EXPECT_NE(owner(*S, j), owner(*S, i)) << "chunk at " << i << " ended early";
            ++splits;
          }
          i = j;
        }
        // Each boundary between parts that falls inside a chunk splits it (at most parts - 1 in a
        // batch, whose rows are ordered by a).
        EXPECT_LE(splits, static_cast<std::size_t>(parts - 1));
        if (S == &w.pp && rows == 512u) {
          EXPECT_GT(splits, 0u) << parts << " parts";
        }
      }
    }
  }
}

// The one-pass sum over the rows gives every body the same force and torque bits as its gather
// list, with particle and wall contacts and a rolling couple on each touching row.
TEST(BroadPhase, ScatteredContactSumsEqualTheGatheredOnes) {
  const ss::test::OneThread one;
  ss::World w;
  random_cloud(w, 21);
  w.dt = 2e-6;
  ss::PhysicsOptions o = options();
  o.law.rolling = "constant_torque";
  o.particle_particle.mu_r = 0.1;
  o.particle_wall = o.particle_particle;
  o.gravity = Vec3(0, 0, -9.81);
  ss::Simulation sim(w, o);
  for (int k = 0; k < 50; ++k) sim.step();
  // The narrow phase and the law again at the current poses: forces, couples and touching flags
  // of one state, which both sums then read.
  sim.refresh_forces();
  ASSERT_TRUE(w.pp.has_couple);
  std::size_t pp_touch = 0, pw_touch = 0, couples = 0;
  for (std::size_t p = 0; p < w.pp.size(); ++p) {
    pp_touch += w.pp.touching[p];
    couples += w.pp.touching[p] && w.pp.couple[p].norm() > 0;
  }
  for (std::size_t p = 0; p < w.pw.size(); ++p) pw_touch += w.pw.touching[p];
  ASSERT_GT(pp_touch, 20u);
  ASSERT_GE(pw_touch, 2u);
  ASSERT_GT(couples, 20u);
  // Some body touches both the wall and another body: its sum mixes the two sets, so the order
  // of the sets matters (a wall pass first fails this test).
  std::vector<int> pp_rows(w.bodies.size(), 0), pw_rows(w.bodies.size(), 0);
  for (std::size_t p = 0; p < w.pp.size(); ++p)
    if (w.pp.touching[p]) {
      ++pp_rows[w.elems.body[w.pp.a[p]]];
      ++pp_rows[w.elems.body[w.pp.b[p]]];
    }
  for (std::size_t p = 0; p < w.pw.size(); ++p)
    if (w.pw.touching[p]) ++pw_rows[w.elems.body[w.pw.a[p]]];
  std::size_t mixed = 0;
  for (std::size_t i = 0; i < w.bodies.size(); ++i) mixed += pp_rows[i] >= 1 && pw_rows[i] >= 1;
  ASSERT_GE(mixed, 1u);
  ss::gather_contact_forces(w);
  const std::vector<Vec3> fg = w.bodies.f, tg = w.bodies.t;
  for (auto& f : w.bodies.f) f = Vec3::Constant(1.0);  // stale values must not leak in
  for (auto& t : w.bodies.t) t = Vec3::Constant(1.0);
  ss::scatter_contact_forces(w);
  std::size_t differ = 0, nonzero = 0;
  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    if (!w.bodies.alive[i]) continue;
    nonzero += fg[i].norm() > 0;
    for (int c = 0; c < 3; ++c)
      differ += std::memcmp(&fg[i][c], &w.bodies.f[i][c], sizeof(double)) != 0 ||
                std::memcmp(&tg[i][c], &w.bodies.t[i][c], sizeof(double)) != 0;
  }
  EXPECT_GT(nonzero, 40u);
  EXPECT_EQ(differ, 0u);
}

}  // namespace
