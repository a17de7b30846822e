// A run interrupted at a checkpoint and resumed ends bit-for-bit where the uninterrupted run ends:
// the clump, and the potential particle, whose kernels read the rotation matrices the solver keeps
// per body (BodyArrays::R, rebuilt from the orientations a checkpoint holds).
#include "scene/case.h"
#include "scene/runner.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <utility>

namespace ss {
namespace {

CaseSetup small_case(const std::string& shape = "clump", int particles = 120,
                     std::vector<std::string> sets = {}) {
  CaseOverrides o;
  o.sets = std::move(sets);
  o.shape = shape;
  o.device = "II";
  o.particles = particles;
  o.seed = 5;
  return resolve_case(o);
}

// Sizes per shape: the clump crosses a stage boundary (the hopper settles in about 0.3 s, 2e4
// steps at 1.57e-5 s); the potential, some 30 times dearer per contact, runs a shorter stretch of
// the fill, 9000 + 4000 steps, in which its pile starts to form (about 10 touching pairs at the
// checkpoint, 50 at the end), so that the test stays well inside the sanitizer build's time limit.
struct CheckpointSize {
  const char* shape;
  int particles;
  std::int64_t n_mid, n_end;
};

void PrintTo(const CheckpointSize& s, std::ostream* os) {
  *os << s.shape << ", " << s.particles << " particles, " << s.n_mid << " + " << s.n_end - s.n_mid
      << " steps";
}

class CheckpointShape : public ::testing::TestWithParam<CheckpointSize> {};

// Runs case c to n_end without a break, and again stopped at n_mid with a checkpoint and
// resumed to n_end; `at_checkpoint` checks the stopped trial, `at_end` the two that ran to the
// end (after the common checks: the same steps, bodies, walls, rebuilds and series).
void expect_resume_matches(const CaseSetup& c, std::int64_t n_mid, std::int64_t n_end,
                           const std::string& name, const std::function<void(Trial&)>& at_checkpoint,
                           const std::function<void(Trial&, Trial&)>& at_end) {
  Trial a(c);
  RunControl rc;
  rc.stop_after_steps = n_end;
  ASSERT_FALSE(a.run(rc));
  EXPECT_GT(a.world().pp.touching_count(), 0u) << "no particle contact at the end: test too short";

  const std::string dir = test::temp_dir(name);
  const std::string ck = dir + "/c.ckpt";
  {
    Trial b(c);
    RunControl rb;
    rb.stop_after_steps = n_mid;
    rb.checkpoint_path = ck;
    ASSERT_FALSE(b.run(rb));
    ASSERT_TRUE(std::filesystem::exists(ck));
    EXPECT_FALSE(std::filesystem::exists(ck + ".tmp"));
    EXPECT_GT(b.world().pp.touching_count(), 0u) << "no particle contact at the checkpoint";
    at_checkpoint(b);
  }
  Trial r(c);
  RunControl rr;
  rr.resume_path = ck;
  rr.stop_after_steps = n_end;
  ASSERT_FALSE(r.run(rr));

  const World& wa = a.world();
  const World& wr = r.world();
  ASSERT_EQ(wa.step, wr.step);
  ASSERT_EQ(wa.bodies.size(), wr.bodies.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < wa.bodies.size(); ++i) {
    differ += wa.bodies.x[i] != wr.bodies.x[i];
    differ += wa.bodies.q[i].coeffs() != wr.bodies.q[i].coeffs();
    differ += wa.bodies.v[i] != wr.bodies.v[i];
    differ += wa.bodies.L[i] != wr.bodies.L[i];
  }
  EXPECT_EQ(differ, 0u) << "state differs after resume";
  for (std::size_t k = 0; k < wa.walls.size(); ++k) EXPECT_EQ(wa.walls[k].origin, wr.walls[k].origin);
  EXPECT_EQ(a.simulation().broad_phase().rebuilds(), r.simulation().broad_phase().rebuilds());
  // The series continues seamlessly.
  EXPECT_EQ(a.record().series.time.size(), r.record().series.time.size());
  at_end(a, r);
  std::filesystem::remove_all(dir);
}

TEST_P(CheckpointShape, ResumeMatchesUninterruptedRun) {
  const CheckpointSize& p = GetParam();
  expect_resume_matches(small_case(p.shape, p.particles), p.n_mid, p.n_end,
                        std::string("ckpt_") + p.shape, [](Trial&) {}, [](Trial&, Trial&) {});
}

INSTANTIATE_TEST_SUITE_P(Checkpoint, CheckpointShape,
                         ::testing::Values(CheckpointSize{"clump", 120, 9000, 30000},
                                           CheckpointSize{"potential", 120, 9000, 13000}),
                         [](const ::testing::TestParamInfo<CheckpointSize>& tp) { return std::string(tp.param.shape); });

// The force and touching flag of every candidate that touches or holds a force, by (a, b).
std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::array<double, 3>, int>> forces_by_pair(
    const ContactSet& s) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<std::array<double, 3>, int>> m;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.touching[i] || !s.force[i].isZero(0.0))
      m[{s.a[i], s.b[i]}] = {{s.force[i].x(), s.force[i].y(), s.force[i].z()}, s.touching[i]};
  return m;
}

// With deactivation the sleepers, their rest counts and the wall velocities they were put to
// sleep under are part of the state: a resume ends on the same bits, with the same sleepers.
TEST(Checkpoint, ResumeWithSleepersMatchesUninterruptedRun) {
  const CaseSetup c = small_case("clump", 120,
                                 {"solver.deactivation=true", "solver.sleep_speed=0.005",
                                  "solver.sleep_time=0.005"});
  expect_resume_matches(
      c, 20000, 30000, "ckpt_sleep",
      [](Trial& b) {
        EXPECT_GT(b.simulation().sleep().sleeping(), 0u) << "no sleeper at the checkpoint: test too short";
      },
      [](Trial& a, Trial& r) {
        EXPECT_EQ(a.simulation().sleep().asleep(), r.simulation().sleep().asleep());
        // The frozen rows' forces and touching flags come back too: the series go on alike.
        EXPECT_EQ(a.record().series.wall_force, r.record().series.wall_force);
        EXPECT_EQ(a.record().series.contacts, r.record().series.contacts);
        // Keyed by pair: which candidates exist may differ (a resume gives every element half
        // the skin again, so its rebuilds may fall on other steps), the forces may not.
        EXPECT_EQ(forces_by_pair(a.world().pw), forces_by_pair(r.world().pw));
        EXPECT_EQ(forces_by_pair(a.world().pp), forces_by_pair(r.world().pp));
        EXPECT_FALSE(forces_by_pair(a.world().pp).empty());
        EXPECT_EQ(a.simulation().profile().asleep_body_steps, r.simulation().profile().asleep_body_steps);
      });
}

TEST(Checkpoint, CorruptFileIsRefused) {
  const std::string dir = test::temp_dir("ckbad");
  const std::string ck = dir + "/bad.ckpt";
  { std::ofstream(ck) << "not a checkpoint"; }
  Trial t(small_case());
  RunControl rc;
  rc.resume_path = ck;
  EXPECT_THROW(t.run(rc), std::exception);
  std::filesystem::remove_all(dir);
}

// A checkpoint made at another time step is refused with both steps in full, even when they differ
// only in the last bit (as they do between builds for different CPUs), and the message names the
// key that resumes it; with time.dt set to the checkpoint's step it resumes.
TEST(Checkpoint, AnotherTimeStepIsRefusedWithBothStepsInFull) {
  const std::string dir = test::temp_dir("ckdt");
  const std::string ck = dir + "/c.ckpt";
  double dt = 0;
  {
    Trial b(small_case("clump", 40));
    RunControl rb;
    rb.stop_after_steps = 200;
    rb.checkpoint_path = ck;
    ASSERT_FALSE(b.run(rb));
    dt = b.world().dt;
  }
  ASSERT_GT(dt, 0);
  auto exact = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  const double other = std::nextafter(dt, 1.0);
  Trial r(small_case("clump", 40, {"time.dt=" + exact(other)}));
  ASSERT_EQ(r.world().dt, other);
  RunControl rr;
  rr.resume_path = ck;
  rr.stop_after_steps = 300;
  try {
    r.run(rr);
    ADD_FAILURE() << "a checkpoint of another time step was resumed";
  } catch (const std::exception& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(exact(dt) + " s"), std::string::npos) << msg;
    EXPECT_NE(msg.find(exact(other) + " s"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--set time.dt=" + exact(dt)), std::string::npos) << msg;
    EXPECT_NE(msg.find(ck), std::string::npos) << msg;
  }
  Trial t(small_case("clump", 40, {"time.dt=" + exact(dt)}));
  RunControl rt;
  rt.resume_path = ck;
  rt.stop_after_steps = 300;
  EXPECT_FALSE(t.run(rt));
  EXPECT_EQ(t.world().step, 300);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ss
