// The body pass's two forms, one body at a time and 8 at once (AVX-512 lanes, for chunks whose
// live bodies are all awake and isotropic), give the same bits: spheres, TC105 clumps and
// isotropic one-element potentials under random contact forces and torques, gravity and local
// damping, with velocity components that are exactly zero (damping's sign test), rotation
// increments from 1e-13 to 0.05, on both sides of the increment's series switch and far above it, a
// chunk with one dead body (the lanes leave it as the one-at-a-time form does), one with most of
// its bodies dead and one with a sleeping body (both the one-at-a-time form), and a last chunk
// that ends inside a lane group.
#include "contact/contact_set.h"
#include "core/lanes.h"
#include "shapes/clump/clump_shape.h"
#include "shapes/potential/potential_shape.h"
#include "solver/integrator.h"
#include "solver/world.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using ss::Quat;
using ss::Vec3;

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

Vec3 random_vec(std::mt19937_64& g, double scale) {
  std::normal_distribution<double> n(0, scale);
  return Vec3(n(g), n(g), n(g));
}

// 700 bodies (5 full chunks of 128 and one of 60) in a row, cycling sphere, clump, potential
// (`only` < 0), or all of one of them (0, 1, 2; chunks of spheres have their elements placed in
// lanes too).
ss::World random_world(std::mt19937_64& g, int only = -1) {
  ss::World w;
  const auto ts = w.add_template(ss::test::sphere_template(1e-3, 1000));
  ss::Config cfg = ss::test::tc105_case();
  const auto tc = w.add_template(ss::build_clump(cfg));
  const auto tp = w.add_template(
      ss::potential_template(ss::test::cube_spec(2e-3, 0.5e-3, 0.05), 1000.0, 1e-3, 1e-6, {}));
  const std::uint16_t kinds[3] = {ts, tc, tp};
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 700; ++i) {
    Vec3 v = random_vec(g, 0.1), om = random_vec(g, 20.0);
    if (i % 7 == 0) v.x() = 0;       // damping leaves a component with zero velocity alone
    if (i % 11 == 0) om.y() = 0;
    // |w| dt = 1e-13 and 1e-8 (slow spins of a settled pile), about 3e-4 (the rest), on both
    // sides of the rotation increment's series switch (1/128 at |w| = 781.25 rad/s) and far
    // above it (0.05: sin and cos one body at a time).
    if (i % 5 == 0) om *= i % 10 == 0 ? 1e-9 : 1e-4;
    if (i % 13 == 0) om = om.normalized() * (i % 39 == 0 ? 5000.0 : i % 2 ? 775.0 : 787.0);
    const Quat q = Quat(Eigen::AngleAxisd(6.0 * u(g), random_vec(g, 1.0).normalized()));
    w.add_body(kinds[only < 0 ? i % 3 : only], Vec3(0.01 * i, 0.001 * (i % 13), 0), q, v, om);
  }
  EXPECT_TRUE(w.bodies.isotropic[0] && w.bodies.isotropic[1] && w.bodies.isotropic[2]);
  w.kill_body(200);  // chunk 1: one dead body among the lanes
  for (int i = 512; i < 640; ++i)  // chunk 4: most bodies dead (one at a time), as after a pile sank
    if (i % 9 != 0) w.kill_body(static_cast<std::uint32_t>(i));
  w.dt = 1e-5;
  // Rows that carry random forces and torques into the sums (body i against body i + 1).
  ss::ContactSet& S = w.pp;
  const std::size_t n = w.bodies.size() - 1;
  S.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    S.a[p] = w.bodies.elem_begin[p];
    S.b[p] = w.bodies.elem_begin[p + 1];
  }
  S.gather_offset.assign(w.bodies.size() + 1, 0);
  return w;
}

void random_forces(std::mt19937_64& g, ss::World& w) {
  ss::ContactSet& S = w.pp;
  for (std::size_t p = 0; p < S.size(); ++p) {
    S.touching[p] = p % 9 != 0;
    S.force[p] = random_vec(g, 1e-3);
    // No torque on every fifth body, so that its slow spin stays slow.
    if (p % 5 == 0 || (p + 1) % 5 == 0) S.force[p].setZero();
    S.geom[p].point = w.elems.pos[S.a[p]] + random_vec(g, 1e-3);
  }
}

class BodyLanes : public ::testing::TestWithParam<int> {};

TEST_P(BodyLanes, BothFormsGiveTheSameBits) {
  if (!ss::cpu_has_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: the lanes never run";
  const ss::test::OneThread one;
  std::mt19937_64 g(12);
  ss::World a = random_world(g, GetParam());
  ss::World b = a;
  std::vector<std::uint8_t> asleep(a.bodies.size(), 0);
  asleep[400] = 1;  // chunk 3 takes the one-at-a-time form
  const std::vector<Vec3> x0 = a.bodies.x;
  const std::vector<Quat> q0 = a.bodies.q;
  std::vector<Vec3> ref = a.elems.pos;
  std::vector<double> ia2(ref.size(), 1e4);
  std::vector<double> speed_a(a.bodies.size()), speed_b(a.bodies.size());
  ss::BodyStepOptions o;
  o.gravity = Vec3(0, 0, -9.81);
  o.global_damping = 0.3;
  o.asleep = asleep.data();
  for (int step = 0; step < 20; ++step) {
    std::mt19937_64 ga(100 + step), gb(100 + step);
    random_forces(ga, a);
    random_forces(gb, b);
    o.lanes = true;
    o.speed = speed_a.data();
    // Every fifth step with no displacement to measure (the broad phase asked for none).
    const bool measure = step % 5 != 4;
    const ss::BodyStepResult ra = ss::step_bodies(a, o, measure ? &ref : nullptr, measure ? &ia2 : nullptr);
    o.lanes = false;
    o.speed = speed_b.data();
    const ss::BodyStepResult rb = ss::step_bodies(b, o, measure ? &ref : nullptr, measure ? &ia2 : nullptr);
    ASSERT_EQ(std::memcmp(&ra.max_ratio2, &rb.max_ratio2, sizeof(double)), 0) << "step " << step;
    ASSERT_EQ(std::memcmp(&ra.max_speed, &rb.max_speed, sizeof(double)), 0) << "step " << step;
    ASSERT_EQ(ra.finite, rb.finite);
    ASSERT_TRUE(ra.finite);
    ASSERT_TRUE(same_bits(speed_a, speed_b)) << "step " << step;
  }
  EXPECT_TRUE(same_bits(a.bodies.x, b.bodies.x));
  EXPECT_TRUE(same_bits(a.bodies.v, b.bodies.v));
  EXPECT_TRUE(same_bits(a.bodies.L, b.bodies.L));
  EXPECT_TRUE(same_bits(a.bodies.w, b.bodies.w));
  EXPECT_TRUE(same_bits(a.bodies.f, b.bodies.f));
  EXPECT_TRUE(same_bits(a.bodies.t, b.bodies.t));
  EXPECT_TRUE(same_bits(a.bodies.q, b.bodies.q));
  EXPECT_TRUE(same_bits(a.bodies.R, b.bodies.R));
  EXPECT_TRUE(same_bits(a.elems.pos, b.elems.pos));
  // The bodies moved and turned (a fast spin by much more than a slow one).
  EXPECT_GT((a.bodies.x[1] - x0[1]).norm(), 1e-9);
  EXPECT_GT(a.bodies.q[1].angularDistance(q0[1]), 1e-4);
  EXPECT_LT(a.bodies.q[10].angularDistance(q0[10]), 1e-9);
}

// Mixed chunks; then piles of one template: spheres (their elements placed in lanes), TC105
// clumps and potentials.
std::string pile_name(const ::testing::TestParamInfo<int>& info) {
  static const char* const names[] = {"Mixed", "Spheres", "Clumps", "Potentials"};
  return names[info.param + 1];
}
// A body that went wrong is reported by both forms, in a chunk that runs in lanes (chunk 0: all
// alive; in a pile of spheres its elements and checks are in lanes too) and in one with a dead
// body (chunk 1): an infinite velocity, a position that is not a number, a speed of 1e301.
TEST_P(BodyLanes, BothFormsReportABodyThatWentWrong) {
  if (!ss::cpu_has_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: the lanes never run";
  const ss::test::OneThread one;
  std::mt19937_64 g(12);
  const ss::World w0 = random_world(g, GetParam());
  ss::BodyStepOptions o;
  o.gravity = Vec3(0, 0, -9.81);
  std::vector<Vec3> ref = w0.elems.pos;
  std::vector<double> ia2(ref.size(), 1e4);
  for (const std::uint32_t body : {5u, 131u})
    for (int how = 0; how < 3; ++how) {
      for (const bool lanes : {true, false}) {
        ss::World w = w0;
        std::mt19937_64 gf(7);
        random_forces(gf, w);
        if (how == 0) w.bodies.v[body].y() = std::numeric_limits<double>::infinity();
        if (how == 1) w.bodies.x[body].z() = std::numeric_limits<double>::quiet_NaN();
        if (how == 2) w.bodies.v[body].x() = 1e301;
        o.lanes = lanes;
        const ss::BodyStepResult r = ss::step_bodies(w, o, &ref, &ia2);
        EXPECT_FALSE(r.finite) << "body " << body << ", case " << how << (lanes ? ", lanes" : ", one at a time");
      }
      // The same world with nothing wrong passes.
      ss::World w = w0;
      std::mt19937_64 gf(7);
      random_forces(gf, w);
      o.lanes = true;
      EXPECT_TRUE(ss::step_bodies(w, o, &ref, &ia2).finite);
    }
}

INSTANTIATE_TEST_SUITE_P(BodyLanes, BodyLanes, ::testing::Values(-1, 0, 1, 2), pile_name);

}  // namespace
