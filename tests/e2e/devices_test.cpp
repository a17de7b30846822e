// Small end-to-end runs of both devices: every stage runs, the AOR is finite and in a physical
// range, nothing is lost (generated = left + sunk), and the result file holds the layout.
#include "io/h5file.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace ss {
namespace {

void run_device(const std::string& dev, int particles) {
  const std::string dir = test::temp_dir("e2e" + dev);
  const std::string out = dir + "/r.h5";
  std::string log;
  const std::string cmd = std::string(SS_APP) + " --device " + dev + " --particles " +
                          std::to_string(particles) + " --seed 2 --quiet --out " + out;
  ASSERT_EQ(test::run_command(cmd, &log), 0) << log;
  io::H5Reader r(out);
  const std::int64_t gen = r.attr_int("/run", "n_generated");
  const std::int64_t left = r.attr_int("/run", "n_left");
  const std::int64_t sunk = r.attr_int("/run", "n_sunk");
  EXPECT_EQ(gen, particles);
  EXPECT_EQ(gen, left + sunk);
  EXPECT_GT(left, particles / 5);  // a pile remains
  EXPECT_GT(sunk, 0);              // and some flowed away
  const double theta = r.attr_double("/measure/aor", "theta_deg");
  EXPECT_TRUE(std::isfinite(theta));
  EXPECT_GT(theta, 10.0);
  EXPECT_LT(theta, 70.0);
  EXPECT_EQ(r.attr_string("/run", "device"), dev);
  // The reduced device still fills above 0.9 L (Device I), and every stage ended at rest.
  EXPECT_EQ(r.attr_string("/run", "warnings"), "");
  EXPECT_EQ(r.attr_string("/run", "shape"), "clump");
  EXPECT_NE(r.attr_string("/run", "case_toml").find("[contact]"), std::string::npos);
  std::vector<std::size_t> dims;
  const auto spheres = r.read_doubles("/spheres/final", &dims);
  ASSERT_EQ(dims.size(), 2u);
  EXPECT_EQ(dims[0], static_cast<std::size_t>(4 * left));
  if (dev == "II") {
    const auto th = r.read_doubles("/measure/aor/theta_i_deg");
    ASSERT_EQ(th.size(), 360u);
    double mx = -1e9, mn = 1e9;
    for (double t : th) {
      mx = std::max(mx, t);
      mn = std::min(mn, t);
    }
    EXPECT_NEAR(theta, 0.5 * (mx + mn), 1e-9);  // Eq. 2
  }
  // Where the time went: a row per stage whose steps add up to the trial's, and the kernel
  // families of the scene (sphere-sphere at least) with their rows.
  const auto steps = r.read_doubles("/profile/steps");
  double sum = 0;
  for (double s : steps) sum += s;
  EXPECT_EQ(steps.size(), 3u);  // both devices have three stages
  EXPECT_EQ(static_cast<std::int64_t>(sum), r.attr_int("/run", "steps"));
  EXPECT_GT(r.read_doubles("/profile/kernels/sphere-sphere/rows")[0], 0.0);
  const auto wall = r.read_doubles("/profile/wall_s");
  const auto contacts_s = r.read_doubles("/profile/contacts_s");
  for (std::size_t k = 0; k < wall.size(); ++k) EXPECT_LE(contacts_s[k], wall[k]);
  EXPECT_NE(r.attr_string("/run", "thread_policy").find("wait policy"), std::string::npos);
  const auto ke = r.read_doubles("/series/kinetic_energy");
  ASSERT_FALSE(ke.empty());
  for (double e : ke) ASSERT_TRUE(std::isfinite(e));
  // The CSV export of the round robin's format.
  ASSERT_EQ(test::run_command(std::string(SS_APP) + " report " + out + " --csv " + dir + "/s.csv", &log), 0) << log;
  EXPECT_TRUE(std::filesystem::exists(dir + "/s.csv"));
  std::filesystem::remove_all(dir);
}

TEST(EndToEnd, DeviceIIClump) { run_device("II", 250); }
TEST(EndToEnd, DeviceIClump) { run_device("I", 250); }

}  // namespace
}  // namespace ss
