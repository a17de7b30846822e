// Custom scenes from the case file: explicit placement, generation, walls with motion programs,
// timed and rest stages, sinks, and their configuration errors.
#include "core/error.h"
#include "scene/case.h"
#include "scene/runner.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ss {
namespace {

CaseOverrides column(std::vector<std::string> sets = {}) {
  CaseOverrides o;
  o.case_path = std::string(SS_SOURCE_DIR) + "/cases/custom_column.toml";
  o.sets = std::move(sets);
  return o;
}

TEST(CustomScene, RunsItsProgram) {
  const CaseSetup c = resolve_case(column());
  EXPECT_EQ(c.particles, 41);
  Trial t(c);
  // The explicitly placed body is the first one, exactly as written.
  EXPECT_EQ(t.world().bodies.x[0], Vec3(0.02, 0.02, 0.35));
  EXPECT_EQ(t.world().bodies.v[0], Vec3(0.0, 0.0, -0.5));
  EXPECT_NEAR((t.world().bodies.w[0] - Vec3(0.0, 30.0, 0.0)).norm(), 0.0, 1e-12);
  const Vec3 gate0 = t.world().walls[4].origin;
  ASSERT_TRUE(t.run(RunControl{}));
  const io::TrialRecord r = t.record();
  // The gate moved by exactly its programmed distance and stopped.
  EXPECT_NEAR((t.world().walls[4].origin - gate0 - Vec3(0, 0, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_EQ(t.world().walls[4].velocity, Vec3::Zero());
  // The timed stage lasted its duration (to one step).
  ASSERT_EQ(r.stage_end_time.size(), 3u);
  EXPECT_NEAR(r.stage_end_time[2] - r.stage_end_time[1], 0.3, c.dt);
  // The gate stage ends only after the motion (0.2 m at 0.2 m/s = 1 s).
  EXPECT_GE(r.stage_end_time[1] - r.stage_end_time[0], 1.0 - c.dt);
  EXPECT_EQ(r.n_generated, r.n_left + r.n_sunk);
  EXPECT_TRUE(r.has_aor);
  EXPECT_TRUE(std::isfinite(r.aor.theta_deg));
}

std::string error_of(const CaseOverrides& o) {
  try {
    (void)resolve_case(o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CustomScene, ConfigErrors) {
  std::string m = error_of(column({"scene.stages[1].motions[0].wall=\"door\""}));
  EXPECT_NE(m.find("scene.stages[1].motions[0].wall"), std::string::npos) << m;
  EXPECT_NE(m.find("gate"), std::string::npos) << m;  // lists the walls there are
  m = error_of(column({"scene.walls[1].name=\"floor\""}));
  EXPECT_NE(m.find("unique"), std::string::npos) << m;
  m = error_of(column({"scene.walls[0].kind=\"sphere\""}));
  EXPECT_NE(m.find("panel, disk, cylinder"), std::string::npos) << m;
  m = error_of(column({"scene.walls[0].half_size=[0.1]"}));
  EXPECT_NE(m.find("scene.walls[0].half_size"), std::string::npos) << m;
  m = error_of(column({"scene.bodies[0].orientation=[1, 0, 0]"}));
  EXPECT_NE(m.find("quaternion"), std::string::npos) << m;
  m = error_of(column({"scene.walls[0].colour=\"red\""}));
  EXPECT_NE(m.find("scene.walls[0].colour"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key"), std::string::npos) << m;
  m = error_of(column({"run.particles=10"}));
  EXPECT_NE(m.find("custom"), std::string::npos) << m;
  m = error_of(column({"scene.duration=1.0"}));
  EXPECT_NE(m.find("scene.duration"), std::string::npos) << m;
}

}  // namespace
}  // namespace ss
