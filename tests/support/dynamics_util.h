// Helpers of the dynamics tests of every representation: a linear law with damping and friction
// switched off when they are not wanted, the total energy of a world with linear springs, and a
// small run of a device through the program with the checks every such run must pass.
#pragma once

#include "io/h5file.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

namespace ss::test {

/// Linear normal law with stiffness kn, friction coefficient mu (0: no tangential model) and
/// restitution e (1: no damping), the same for particles and walls.
inline PhysicsOptions linear_law(double kn, double mu, double e) {
  PhysicsOptions o;
  o.law.normal = "linear";
  o.law.damping = e < 1 ? "viscous" : "none";
  o.law.tangential = mu > 0 ? "spring" : "none";
  o.law.rolling = "none";
  o.particle_particle = params(kn, mu, e);
  o.particle_wall = params(kn, mu, e);
  return o;
}

/// Kinetic + gravitational + elastic energy (linear springs, k_n delta^2 / 2 per contact).
inline double linear_total_energy(const World& w, const Vec3& g, double kn) {
  double e = w.kinetic_energy();
  for (std::size_t i = 0; i < w.bodies.size(); ++i) e -= w.bodies.mass[i] * g.dot(w.bodies.x[i]);
  for (const ContactSet* s : {&w.pp, &w.pw})
    for (std::size_t i = 0; i < s->size(); ++i)
      if (s->touching[i]) e += 0.5 * kn * s->geom[i].overlap * s->geom[i].overlap;
  return e;
}

/// A small run of a device by the program: the result file in its own folder (remove `dir` when
/// done), `ok` when it ran and passed what every run must: the count generated, generated = left
/// + sunk, the shape recorded and a finite AOR.
struct SmallRun {
  std::string dir, out;
  bool ok = false;
};

inline SmallRun small_device_run(const std::string& shape, const std::string& dev, int particles,
                                 const std::string& extra = "") {
  SmallRun run;
  const ::testing::TestResult* result = ::testing::UnitTest::GetInstance()->current_test_info()->result();
  const int parts_before = result->total_part_count();
  run.dir = temp_dir(shape + dev);
  run.out = run.dir + "/r.h5";
  std::string log;
  const std::string cmd = std::string(SS_APP) + " --shape " + shape + " --device " + dev +
                          " --particles " + std::to_string(particles) +
                          " --seed 2 --quiet --threads 1 " + extra + " --out " + run.out +
                          // a 40-particle hopper is three particles wide and may arch: the
                          // widest hopper the plate allows keeps the run about the shape
                          (dev == "II" ? " --set device.hopper_diameter=0.16" : "");
  const int rc = run_command(cmd, &log);
  EXPECT_EQ(rc, 0) << log;
  if (rc != 0) return run;
  io::H5Reader r(run.out);
  const std::int64_t gen = r.attr_int("/run", "n_generated");
  EXPECT_EQ(gen, particles);
  EXPECT_EQ(gen, r.attr_int("/run", "n_left") + r.attr_int("/run", "n_sunk"));
  EXPECT_EQ(r.attr_string("/run", "shape"), shape);
  EXPECT_TRUE(std::isfinite(r.attr_double("/measure/aor", "theta_deg")));
  // ok: none of this function's own checks failed (an earlier failure of the test does not count)
  run.ok = true;
  for (int i = parts_before; i < result->total_part_count(); ++i)
    if (result->GetTestPartResult(i).failed()) run.ok = false;
  return run;
}

}  // namespace ss::test
