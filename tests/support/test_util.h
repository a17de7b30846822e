// Helpers shared by the tests: small worlds with explicit bodies, the TC105 case, temp dirs.
#pragma once

#include "core/config.h"
#include "shapes/shape.h"
#include "solver/simulation.h"
#include "contact/wall.h"
#include "solver/world.h"

#include <omp.h>

#include <cstring>
#include <string>

namespace ss::test {

/// Runs the enclosing scope on one OpenMP thread (tiny worlds: a fork/join per stage costs more
/// than the work); the thread count is restored on exit.
class OneThread {
 public:
  OneThread() : saved_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~OneThread() { omp_set_num_threads(saved_); }
  OneThread(const OneThread&) = delete;
  OneThread& operator=(const OneThread&) = delete;

 private:
  int saved_;
};

/// Whether two values are equal to the bit.
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
inline bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

/// A build with fused multiply-add (-march=native on a CPU with FMA: SS_NATIVE), where Eigen's own
/// products may fuse a multiply and an add: the tests that compare the lanes with the one-pair
/// forms bit for bit skip there.
#ifdef __FMA__
inline constexpr bool kFusedBuild = true;
#else
inline constexpr bool kFusedBuild = false;
#endif

/// A sphere template of radius r and density rho.
ShapeTemplate sphere_template(double r, double rho);
/// A clump template from centres/radii (union mass properties), density rho.
ShapeTemplate clump_template(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                             double rho);
/// A horizontal square panel of half width `half` at z = 0.
Wall floor_panel(double half = 0.2);
/// A horizontal disk of the given radius centred at the origin (normal +z, axes x and y).
Wall floor_disk(double radius);
/// The built-in case of a device with overrides, as a Config.
Config tc105_case(const std::string& device = "II");
/// Pair parameters with given k_n, friction coefficient, restitution (e = 1: no damping).
PairParams params(double kn, double mu, double e, double kt_over_kn = 0.8235);
/// A fresh temporary directory (removed by the caller or left in /tmp).
std::string temp_dir(const std::string& name);
/// Runs a command, returns its exit status; output captured into *out when given.
int run_command(const std::string& cmd, std::string* out = nullptr);

}  // namespace ss::test
