// A run interrupted at a checkpoint and resumed ends bit-for-bit where the uninterrupted run ends:
// the clump, and the potential particle, whose kernels read the rotation matrices the solver keeps
// per body (BodyArrays::R, rebuilt from the orientations a checkpoint holds).
#include "scene/case.h"
#include "scene/runner.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace ss {
namespace {

CaseSetup small_case(const std::string& shape = "clump") {
  CaseOverrides o;
  o.shape = shape;
  o.device = "II";
  o.particles = 120;
  o.seed = 5;
  return resolve_case(o);
}

class CheckpointShape : public ::testing::TestWithParam<const char*> {};

TEST_P(CheckpointShape, ResumeMatchesUninterruptedRun) {
  const CaseSetup c = small_case(GetParam());
  // Cross a stage boundary: the hopper settles in about 0.3 s (2e4 steps at 1.57e-5 s).
  const std::int64_t n_mid = 9000, n_end = 30000;
  Trial a(c);
  RunControl rc;
  rc.stop_after_steps = n_end;
  ASSERT_FALSE(a.run(rc));

  const std::string dir = test::temp_dir(std::string("ckpt_") + GetParam());
  const std::string ck = dir + "/c.ckpt";
  {
    Trial b(c);
    RunControl rb;
    rb.stop_after_steps = n_mid;
    rb.checkpoint_path = ck;
    ASSERT_FALSE(b.run(rb));
    ASSERT_TRUE(std::filesystem::exists(ck));
    EXPECT_FALSE(std::filesystem::exists(ck + ".tmp"));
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
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Checkpoint, CheckpointShape, ::testing::Values("clump", "potential"));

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

}  // namespace
}  // namespace ss
