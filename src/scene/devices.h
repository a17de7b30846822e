// The two TC105 devices as scenes: their walls, where particles are generated, the stages of the
// procedure with their wall motions, the sinks and the AOR measure. DESIGN section 6; the
// dimensions and every ASSUMED value come from the case file's [device] table.
#pragma once

#include "core/config.h"
#include "core/rng.h"
#include "measure/aor.h"
#include "solver/world.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace ss {

/// A wall motion of a stage: `wall` moves at `velocity` until it has travelled `distance`
/// (or, with until_clear, until the device says it has cleared the pile).
struct StageMotion {
  std::size_t wall = 0;
  Vec3 velocity = Vec3::Zero();
  double distance = 0;
  bool until_clear = false;
  /// The until_clear rule of custom scenes: the wall's lowest point `clearance` above the top of
  /// every element whose centre lies in [x_min, x_max, y_min, y_max] widened by its radius.
  std::array<double, 4> clear_region{0, 0, 0, 0};
  double clearance = 0;
};

/// One stage of a procedure. It ends when every motion has stopped, it has lasted
/// settle_min_time, and the particles are at rest (or after settle_max_time, with a warning).
struct StageDef {
  std::string name;
  std::vector<StageMotion> motions;
  double duration = -1;  ///< >= 0: the stage ends after this time, at rest or not
};

/// Both AOR values of a run.
struct AorMeasure {
  measure::AorResult ref;   ///< from the reference sphere centres (the paper's definition)
  measure::AorResult body;  ///< from body centres
  /// From the tops of the reference spheres (centres raised by their radius): the paper's Device
  /// II text measures theta_i to "the top of the sphere element"; Device I uses the centroid.
  measure::AorResult top;
};

class DeviceScene {
 public:
  virtual ~DeviceScene() = default;
  /// "I" or "II".
  virtual std::string name() const = 0;
  /// Reads the [device] keys, scales lengths by `scale`, checks them against the particle size.
  virtual void configure(Config& cfg, double scale, const ShapeTemplate& t) = 0;
  /// Adds walls and generates `n` particles of template `tmpl` without overlap, with random
  /// orientations.
  virtual void build(World& w, std::uint16_t tmpl, std::int64_t n, Rng& rng) const = 0;
  virtual std::vector<StageDef> stages() const = 0;
  /// True when body b can no longer touch the pile (removed and counted).
  virtual bool should_sink(const World& w, std::uint32_t b) const = 0;
  /// For until_clear motions.
  virtual bool cleared(const World& w, const StageMotion& m) const = 0;
  virtual AorMeasure measure(const World& w) const = 0;
  /// Lines for `info`: dimensions after scaling.
  virtual std::vector<std::string> describe() const = 0;
  /// Checks after stage k has ended; returns a warning for the result file, or "".
  virtual std::string check_after_stage(int /*k*/, const World& /*w*/) const { return ""; }
  /// Whether measure() gives an AOR (a custom scene may have none).
  virtual bool has_measure() const { return true; }
  /// Number of particles the scene itself defines (custom scenes), or -1: the case's count.
  virtual std::int64_t particle_count() const { return -1; }
  /// Bodies placed explicitly (custom scenes: the first ones built); only they are held to the
  /// initial-overlap rule (generated bodies may touch a wall by the lattice jitter).
  virtual std::size_t placed_count() const { return 0; }
};

/// Applies an AOR measure `f(points, body_of)` to the reference points and to the body centres of
/// the live bodies of w.
template <class F>
AorMeasure measure_world(const World& w, F f) {
  std::vector<Vec3> ref, bodies;
  std::vector<int> ref_of, body_of;
  w.live_reference_points(ref, ref_of);
  for (std::uint32_t b = 0; b < w.bodies.size(); ++b) {
    if (!w.bodies.alive[b]) continue;
    bodies.push_back(w.bodies.x[b]);
    body_of.push_back(static_cast<int>(b));
  }
  const double r = w.templates.empty() ? 0.0 : w.templates.front().reference_radius;
  std::vector<Vec3> tops = ref;
  for (Vec3& p : tops) p.z() += r;
  return {f(ref, ref_of), f(bodies, body_of), f(tops, ref_of)};
}

/// "I", "II" or "custom" (walls, bodies, generation and stages from [scene]); nullptr otherwise.
std::unique_ptr<DeviceScene> make_device(const std::string& name);

/// Lattice sites for n non-overlapping bodies of bounding radius rb: layers of a square lattice of
/// spacing 2 rb (1 + gap) from z0 upward, restricted to the footprint `inside(x, y)`.
/// Throws if a layer holds no site.
std::vector<Vec3> lattice_sites(std::int64_t n, double rb, double gap, double z0, double xmin,
                                double xmax, double ymin, double ymax,
                                bool (*inside)(double, double, const double*), const double* arg);

}  // namespace ss
