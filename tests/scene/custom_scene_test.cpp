// Custom scenes from the case file: explicit placement, generation, walls with motion programs,
// timed and rest stages, sinks, and their configuration errors.
#include "core/error.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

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

/// The column with its gate lifted until it clears the box instead of by a distance, written to
/// a scratch folder.
CaseOverrides gate_until_clear(std::vector<std::string> sets = {}, const std::string& motion_extra = "") {
  std::ifstream in(std::string(SS_SOURCE_DIR) + "/cases/custom_column.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string d = "distance = 0.2";
  EXPECT_NE(text.find(d), std::string::npos);
  text.replace(text.find(d), d.size(),
               "until_clear = true\nclear_region = [0.0, 0.04, 0.0, 0.04]\nclearance = 0.01\n" + motion_extra);
  const std::string path = test::temp_dir("custom_clear") + "/case.toml";
  std::ofstream(path) << text;
  CaseOverrides o;
  o.case_path = path;
  o.sets = std::move(sets);
  return o;
}

// until_clear: the gate stops once its lowest point is `clearance` above the top of every element
// whose centre lies in clear_region widened by its radius, and only those count.
TEST(CustomScene, UntilClearStopsWhenTheWallClearsTheRegion) {
  const CaseSetup c = resolve_case(gate_until_clear({"scene.generate.count=0"}));
  Trial t(c);
  World& w = t.world();
  const StageMotion m = t.device().stages()[1].motions[0];
  ASSERT_TRUE(m.until_clear);
  ASSERT_EQ(m.wall, 4u);
  // The one placed body, at (0.02, 0.02, 0.35): all its elements lie in the region.
  double top = -1;
  for (std::size_t e = 0; e < w.elems.size(); ++e) top = std::max(top, w.elems.pos[e].z() + w.elems.radius[e]);
  ASSERT_GT(top, 0.3);
  // The gate is a panel 0.2 m tall; its lowest point is its centre minus 0.1 m.
  auto gate_bottom_at = [&](double z) { w.walls[4].origin.z() = z + 0.1; };
  gate_bottom_at(top + 0.01 - 1e-9);
  EXPECT_FALSE(t.device().cleared(w, m));
  gate_bottom_at(top + 0.01 + 1e-9);
  EXPECT_TRUE(t.device().cleared(w, m));
  // An element whose centre is just outside the region widened by its radius does not count;
  // just inside, it does.
  gate_bottom_at(0.0);
  const double r = w.elems.radius[0];
  for (std::size_t e = 0; e < w.elems.size(); ++e) w.elems.pos[e].x() = 0.04 + w.elems.radius[e] + 1e-6;
  EXPECT_TRUE(t.device().cleared(w, m));
  w.elems.pos[0].x() = 0.04 + r - 1e-6;
  EXPECT_FALSE(t.device().cleared(w, m));
  // And a whole run: the gate stops, the column falls, an AOR is measured.
  const CaseSetup full = resolve_case(gate_until_clear());
  Trial run(full);
  ASSERT_TRUE(run.run(RunControl{}));
  EXPECT_EQ(run.world().walls[4].velocity, Vec3::Zero());
  const double lifted = run.world().walls[4].origin.z() - 0.1;
  EXPECT_GT(lifted, 0.01);
  EXPECT_LT(lifted, 0.2);  // far less than the programmed 0.2 m of the distance rule
  EXPECT_TRUE(run.record().has_aor);
}

TEST(CustomScene, UntilClearConfigErrors) {
  std::string m = error_of(gate_until_clear({}, "distance = 0.1\n"));
  EXPECT_NE(m.find("scene.stages[1].motions[0].distance"), std::string::npos) << m;
  EXPECT_NE(m.find("until_clear"), std::string::npos) << m;
  m = error_of(gate_until_clear({"scene.stages[1].motions[0].clear_region=[0.0, 0.04, 0.0]"}));
  EXPECT_NE(m.find("clear_region"), std::string::npos) << m;
  m = error_of(gate_until_clear({"scene.stages[1].motions[0].clear_region=[0.04, 0.0, 0.0, 0.04]"}));
  EXPECT_NE(m.find("x_max > x_min"), std::string::npos) << m;
  m = error_of(column({"scene.stages[1].motions[0].clearance=0.01"}));
  EXPECT_NE(m.find("only used with until_clear"), std::string::npos) << m;
}

// scene.empty_above: a body still above it when the last stage ends is a failed fill (no AOR).
TEST(CustomScene, EmptyAboveFailsAFillThatJammed) {
  const CaseSetup c = resolve_case(column({"scene.generate.count=0", "scene.empty_above=0.3"}));
  Trial t(c);  // the placed body is at z = 0.35
  const int last = static_cast<int>(t.device().stages().size()) - 1;
  EXPECT_EQ(t.device().check_after_stage(0, t.world()), "");
  try {
    (void)t.device().check_after_stage(last, t.world());
    ADD_FAILURE() << "no error";
  } catch (const UnstableError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.empty_above"), std::string::npos) << e.what();
  }
  t.world().bodies.x[0].z() = 0.29;
  EXPECT_EQ(t.device().check_after_stage(last, t.world()), "");
  const CaseSetup none = resolve_case(column({"scene.generate.count=0"}));
  Trial u(none);
  EXPECT_EQ(u.device().check_after_stage(last, u.world()), "");
}

}  // namespace
}  // namespace ss
