// The result layout round-trips through HDF5, and a result is never left half-written.
#include "io/h5file.h"
#include "io/results.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace ss {
namespace {

TEST(Results, TrialRoundTrip) {
  World w;
  const auto t = w.add_template(test::sphere_template(0.002, 1000));
  w.add_body(t, Vec3(0.1, 0.2, 0.3), Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())), Vec3(1, 2, 3));
  w.add_body(t, Vec3(-0.1, 0.0, 0.05), Quat::Identity());
  io::TrialRecord r;
  r.code_version = "v-test";
  r.case_toml = "[run]\nseed = 7\n";
  r.shape = "sphere";
  r.device = "II";
  r.seed = 7;
  r.steps = 123;
  r.dt = 1e-5;
  r.dt_cr = 5e-5;
  r.n_generated = 2;
  r.n_left = 2;
  r.initial = io::BodySnapshot::of(w);
  r.final_state = io::BodySnapshot::of(w);
  io::reference_spheres(w, r.spheres, r.sphere_body);
  r.has_aor = true;
  r.aor.theta_deg = 33.5;
  r.aor.apex = Vec3(1, 2, 3);
  r.aor.theta_i_deg.assign(360, 33.0);
  r.aor_body.theta_deg = 32.0;
  r.aor_body.theta_i_deg.assign(360, 32.0);
  r.series.sample(0.0, 1.0, 2, 2, 0);
  r.series.sample(0.1, 0.5, 3, 2, 1);

  const std::string dir = test::temp_dir("res");
  const std::string path = dir + "/r.h5";
  {
    io::H5Writer h(path);
    io::write_trial(h, "/", r);
    EXPECT_FALSE(std::filesystem::exists(path));  // only the temporary exists before commit
    h.commit();
  }
  io::H5Reader in(path);
  EXPECT_EQ(in.attr_string("/run", "code_version"), "v-test");
  EXPECT_EQ(in.attr_string("/run", "case_toml"), r.case_toml);
  EXPECT_EQ(in.attr_int("/run", "seed"), 7);
  EXPECT_DOUBLE_EQ(in.attr_double("/run", "dt_over_dtcr"), 0.2);
  EXPECT_DOUBLE_EQ(in.attr_double("/measure/aor", "theta_deg"), 33.5);
  EXPECT_DOUBLE_EQ(in.attr_double("/measure/aor", "theta_body_deg"), 32.0);
  EXPECT_EQ(in.read_doubles("/measure/aor/theta_i_deg").size(), 360u);
  std::vector<std::size_t> dims;
  const auto pos = in.read_doubles("/bodies/final/position", &dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_DOUBLE_EQ(pos[0], 0.1);
  EXPECT_DOUBLE_EQ(pos[5], 0.05);
  const auto q = in.read_doubles("/bodies/final/quaternion", &dims);
  ASSERT_EQ(dims, (std::vector<std::size_t>{2, 4}));
  EXPECT_NEAR(q[0], std::cos(0.15), 1e-15);
  EXPECT_NEAR(q[2], std::sin(0.15), 1e-15);
  const auto v = in.read_doubles("/bodies/initial/velocity");
  EXPECT_DOUBLE_EQ(v[2], 3.0);
  EXPECT_EQ(in.read_doubles("/series/time").size(), 2u);
  // A sweep file puts each trial under /trials/NNN.
  const std::string sweep = dir + "/s.h5";
  {
    io::H5Writer h(sweep);
    io::write_trial(h, "/trials/000", r);
    io::write_trial(h, "/trials/001", r);
    h.commit();
  }
  io::H5Reader s(sweep);
  EXPECT_EQ(s.children("/trials"), (std::vector<std::string>{"000", "001"}));
  EXPECT_DOUBLE_EQ(s.attr_double("/trials/001/measure/aor", "theta_deg"), 33.5);
  // CSV export.
  io::export_spheres_csv(sweep, dir + "/s.csv");
  EXPECT_TRUE(std::filesystem::exists(dir + "/s.csv"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ss
