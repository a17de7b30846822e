// Group 14's approach: single spheres with rolling resistance. On a small Device II run the heap
// of spheres without rolling resistance (mu_r = 0) is flatter than with it.
#include "io/h5file.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace ss {
namespace {

double sphere_heap_aor(double mu_r, const std::string& dir) {
  const std::string out = dir + "/mu" + std::to_string(mu_r) + ".h5";
  std::string log;
  const std::string mr = std::to_string(mu_r);
  const std::string cmd = std::string(SS_APP) +
                          " --device II --shape sphere --particles 200 --seed 4 --quiet --out " + out +
                          " --set stages.settle_max_time=1.0" +
                          " --set contact.rolling=epsd --set contact.particle_particle.rolling_friction=" +
                          mr + " --set contact.particle_wall.rolling_friction=" + mr;
  EXPECT_EQ(test::run_command(cmd, &log), 0) << log;
  io::H5Reader r(out);
  EXPECT_EQ(r.attr_int("/run", "n_generated"), r.attr_int("/run", "n_left") + r.attr_int("/run", "n_sunk"));
  // Without rolling resistance almost every sphere rolls off the plate; if none is left there is
  // no heap at all (angle 0).
  if (!r.exists("/measure/aor")) return 0.0;
  return r.attr_double("/measure/aor", "theta_body_deg");
}

TEST(EndToEnd, RollingResistanceSteepensSphereHeap) {
  const std::string dir = test::temp_dir("heap");
  const double flat = sphere_heap_aor(0.0, dir);
  const double steep = sphere_heap_aor(0.3, dir);
  EXPECT_TRUE(std::isfinite(flat));
  EXPECT_TRUE(std::isfinite(steep));
  EXPECT_LT(flat + 3.0, steep) << "mu_r = 0: " << flat << " deg, mu_r = 0.3: " << steep << " deg";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ss
