// Bad input gets a clear error: the source, the key, the value and what is allowed; the program
// exits non-zero and never crashes.
#include "core/error.h"
#include "scene/case.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace ss {
namespace {

CaseOverrides with_sets(std::vector<std::string> sets) {
  CaseOverrides o;
  o.device = "II";
  o.particles = 300;
  o.sets = std::move(sets);
  return o;
}

// Resolves and returns the ConfigError's message (fails the test when none is thrown).
std::string error_of(const CaseOverrides& o) {
  try {
    (void)resolve_case(o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError thrown";
  return "";
}

TEST(ConfigErrors, BuiltInCasesResolve) {
  for (const char* dev : {"I", "II"}) {
    CaseOverrides o;
    o.device = dev;
    const CaseSetup c = resolve_case(o);
    EXPECT_EQ(c.device, dev);
    EXPECT_GT(c.dt, 0.0);
    EXPECT_LE(c.dt, c.ts.dt_stable);
  }
}

TEST(ConfigErrors, UnknownKeyListsAllowedKeys) {
  const std::string m = error_of(with_sets({"contact.frction_deg=30"}));
  EXPECT_NE(m.find("contact.frction_deg"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown key"), std::string::npos) << m;
  EXPECT_NE(m.find("tangential"), std::string::npos) << m;  // an allowed key of [contact]
  EXPECT_NE(m.find("--set"), std::string::npos) << m;        // where it came from
}

TEST(ConfigErrors, UnknownTopLevelTable) {
  const std::string m = error_of(with_sets({"partcle.density=1000"}));
  EXPECT_NE(m.find("partcle.density"), std::string::npos) << m;
}

TEST(ConfigErrors, WrongType) {
  const std::string m = error_of(with_sets({"particle.density=\"heavy\""}));
  EXPECT_NE(m.find("particle.density"), std::string::npos) << m;
  EXPECT_NE(m.find("heavy"), std::string::npos) << m;
  EXPECT_NE(m.find("expected a number"), std::string::npos) << m;
}

TEST(ConfigErrors, NegativeRadius) {
  const std::string m = error_of(with_sets({"particle.sphere_radius=-0.003"}));
  EXPECT_NE(m.find("particle.sphere_radius"), std::string::npos) << m;
  EXPECT_NE(m.find("-0.003"), std::string::npos) << m;
  EXPECT_NE(m.find("[1e-09, 1000]"), std::string::npos) << m;  // the allowed range
}

TEST(ConfigErrors, UnknownModelName) {
  const std::string m = error_of(with_sets({"contact.normal=\"hooke\""}));
  EXPECT_NE(m.find("contact.normal"), std::string::npos) << m;
  EXPECT_NE(m.find("linear"), std::string::npos) << m;
  EXPECT_NE(m.find("hertz"), std::string::npos) << m;
}

TEST(ConfigErrors, UnknownShape) {
  CaseOverrides o = with_sets({});
  o.shape = "cube";
  const std::string m = error_of(o);
  EXPECT_NE(m.find("run.shape"), std::string::npos) << m;
  EXPECT_NE(m.find("clump"), std::string::npos) << m;
}

TEST(ConfigErrors, TimeStepAboveStableRefusedUnlessForced) {
  // dt = 1.0 sqrt(M/K_n) is above sqrt(m_eff/k) for the TC105 clump (m_eff = 0.237 M).
  CaseOverrides o = with_sets({"time.dt_fraction=1.0"});
  const std::string m = error_of(o);
  EXPECT_NE(m.find("time.dt_fraction"), std::string::npos) << m;
  EXPECT_NE(m.find("stable"), std::string::npos) << m;
  EXPECT_NE(m.find("--force"), std::string::npos) << m;
  o.force = true;
  const CaseSetup c = resolve_case(o);
  EXPECT_GT(c.dt, c.ts.dt_stable);
}

TEST(ConfigErrors, MissingFile) {
  CaseOverrides o;
  o.case_path = "/nonexistent/dir/case.toml";
  const std::string m = error_of(o);
  EXPECT_NE(m.find("/nonexistent/dir/case.toml"), std::string::npos) << m;
  EXPECT_NE(m.find("cannot open"), std::string::npos) << m;
}

TEST(ConfigErrors, SyntaxErrorNamesLine) {
  const std::string dir = test::temp_dir("cfg");
  const std::string path = dir + "/bad.toml";
  std::ofstream(path) << "[run]\ndevice = \"II\"\nshape = clump\n";
  CaseOverrides o;
  o.case_path = path;
  const std::string m = error_of(o);
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("line 3"), std::string::npos) << m;
  std::filesystem::remove_all(dir);
}

TEST(ConfigErrors, BadBenchmarkReference) {
  const std::string m = error_of(with_sets({"particle.density=\"tc105:particle.densty\""}));
  EXPECT_NE(m.find("particle.densty"), std::string::npos) << m;
  EXPECT_NE(m.find("data/tc105.toml"), std::string::npos) << m;
}

TEST(ConfigErrors, MalformedOverride) {
  CaseOverrides o = with_sets({"no-equals-sign"});
  const std::string m = error_of(o);
  EXPECT_NE(m.find("key=value"), std::string::npos) << m;
}

TEST(ConfigErrors, RestitutionOutOfRange) {
  const std::string m = error_of(with_sets({"contact.particle_wall.restitution=1.5"}));
  EXPECT_NE(m.find("contact.particle_wall.restitution"), std::string::npos) << m;
  EXPECT_NE(m.find("(0, 1]"), std::string::npos) << m;
}

// Through the program: non-zero exit, message on stderr, no crash (exit code 2, not a signal).
TEST(ConfigErrors, ProgramExitsWithMessage) {
  std::string out;
  const int rc = test::run_command(std::string(SS_APP) + " info --set contact.frction_deg=30", &out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("contact.frction_deg"), std::string::npos) << out;
  const int rc2 = test::run_command(std::string(SS_APP) + " --case /nonexistent.toml", &out);
  EXPECT_EQ(rc2, 2) << out;
  EXPECT_NE(out.find("/nonexistent.toml"), std::string::npos) << out;
  const int rc3 = test::run_command(std::string(SS_APP) + " info --device III", &out);
  EXPECT_EQ(rc3, 2) << out;
  EXPECT_NE(out.find("I, II"), std::string::npos) << out;
}

// The info command prints the pipeline: effects that are off have no stage.
TEST(ConfigErrors, InfoShowsOnlyRequestedEffects) {
  std::string out;
  ASSERT_EQ(test::run_command(std::string(SS_APP) + " info --particles 300", &out), 0) << out;
  EXPECT_NE(out.find("gravity"), std::string::npos);
  EXPECT_EQ(out.find("global damping"), std::string::npos);
  EXPECT_EQ(out.find("deactivation: a body sleeps"), std::string::npos);
  EXPECT_NE(out.find("history 3 doubles"), std::string::npos);
  ASSERT_EQ(test::run_command(std::string(SS_APP) +
                                  " info --particles 300 --set contact.tangential=none"
                                  " --set solver.global_damping=0.1"
                                  " --set solver.deactivation=true",
                              &out),
            0)
      << out;
  EXPECT_NE(out.find("history 0 doubles"), std::string::npos) << out;
  EXPECT_NE(out.find("global damping"), std::string::npos) << out;
  EXPECT_NE(out.find("deactivation: a body sleeps"), std::string::npos) << out;
}

// The sleep speed and time are checked: the key, the value and the range.
TEST(ConfigErrors, SleepParametersOutOfRange) {
  std::string m = error_of(with_sets({"solver.deactivation=true", "solver.sleep_speed=-1"}));
  EXPECT_NE(m.find("solver.sleep_speed"), std::string::npos) << m;
  EXPECT_NE(m.find("-1"), std::string::npos) << m;
  m = error_of(with_sets({"solver.deactivation=true", "solver.sleep_time=0"}));
  EXPECT_NE(m.find("solver.sleep_time"), std::string::npos) << m;
  EXPECT_NE(m.find("at least one time step"), std::string::npos) << m;
  m = error_of(with_sets({"solver.deactivation=\"yes\""}));
  EXPECT_NE(m.find("solver.deactivation"), std::string::npos) << m;
}

}  // namespace
}  // namespace ss

namespace ss {
namespace {

// A representation's table in a case file is optional: its keys have defaults in the
// representation's own reader, so adding a representation needs no edit of existing case files.
// Without the table the template is the one the built-in table's defaults give.
TEST(ConfigErrors, ARepresentationsTableIsOptional) {
  const std::string full = builtin_case_text("device2");
  for (const char* shape : {"hull", "sphere", "clump"}) {
    const std::string head = std::string("[shape.") + shape + "]";
    const auto a = full.find(head);
    ASSERT_NE(a, std::string::npos) << shape;
    const auto b = full.find("\n[", a + 1);
    ASSERT_NE(b, std::string::npos);
    CaseOverrides o;
    o.case_text = full.substr(0, a) + full.substr(b + 1);
    o.case_text_source = std::string("device2 without ") + head;
    o.shape = shape;
    o.particles = 300;
    const CaseSetup without = resolve_case(o);
    CaseOverrides w;
    w.device = "II";
    w.shape = shape;
    w.particles = 300;
    const CaseSetup with = resolve_case(w);
    EXPECT_EQ(without.tmpl.mass, with.tmpl.mass) << shape;
    EXPECT_EQ(without.tmpl.elements.size(), with.tmpl.elements.size()) << shape;
    EXPECT_EQ(without.dt, with.dt) << shape;
  }
}

}  // namespace
}  // namespace ss
