// The result of one trial and its HDF5 layout (docs/output.md):
//   <root>/run            attributes: version, resolved case, seed, shape, device, timing, dt ...
//   <root>/bodies/{initial,final}/{position,quaternion,velocity,angular_velocity,alive}
//   <root>/spheres/final  reference sphere centres of every particle (round-robin format), + body
//   <root>/measure/aor    attributes theta_deg, theta_body_deg, apex; Device II: theta_i_deg
//   <root>/series/{time,kinetic_energy,contacts,bodies,stage}
// <root> is "/" for a single run and "/trials/NNN" in a file of several trials.
#pragma once

#include "io/h5file.h"
#include "measure/aor.h"
#include "solver/simulation.h"
#include "solver/world.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace ss::io {

struct BodySnapshot {
  std::vector<double> position, quaternion, velocity, angular_velocity;  // N x 3 / N x 4 (w,x,y,z)
  std::vector<std::int32_t> alive;
  std::size_t n = 0;
  static BodySnapshot of(const World& w);
};

struct Series {
  std::vector<double> time, kinetic_energy, contacts, bodies, stage;
  /// Force the particles exert on each wall at each sample (samples x walls x 3, N).
  std::vector<double> wall_force;
  void sample(double t, double ke, double nc, double nb, double st) {
    time.push_back(t);
    kinetic_energy.push_back(ke);
    contacts.push_back(nc);
    bodies.push_back(nb);
    stage.push_back(st);
  }
};

/// Where one device stage's time went (Trial): the step profile of its steps, its wall time,
/// and the mean bodies alive and touching contacts over its series samples.
struct StageProfile {
  std::string name;
  StepProfile p;
  double wall_s = 0;
  double mean_bodies = 0, mean_contacts = 0;
};

struct TrialRecord {
  std::string code_version, library_versions, case_toml, case_source, shape, device, label;
  std::string start_time, end_time, pipeline, warnings;
  std::string thread_policy;  ///< how the thread count was chosen and what it was (ThreadGovernor)
  std::string status = "completed";  ///< "completed" or "failed" (the run went unstable)
  std::string failure;               ///< why it failed (empty when completed)
  std::int64_t seed = 0, threads = 0, steps = 0, n_generated = 0, n_left = 0, n_sunk = 0;
  std::int64_t rebuilds = 0;
  /// Counters of the kernel families in the scene (e.g. potential_solves, potential_fallbacks).
  std::vector<std::pair<std::string, std::int64_t>> kernel_counters;
  double wall_time_s = 0, dt = 0, dt_cr = 0, dt_stable = 0, scale = 1, sim_time = 0;
  double mass = 0, volume = 0;
  std::vector<double> inertia;
  std::vector<std::string> stage_names;
  std::vector<double> stage_end_time;
  BodySnapshot initial, final_state;
  std::vector<double> spheres;          // M x 3 reference sphere centres
  std::vector<std::int32_t> sphere_body;
  bool has_aor = false;
  measure::AorResult aor, aor_body, aor_top;
  Series series;
  std::vector<StageProfile> profile;  ///< per stage that ended
  std::vector<std::string> wall_names;
  std::vector<std::string> frame_files;  ///< copied into /frames/NNNNN (output.frame_interval)
};

/// The profile as a table (shapestudy --profile): per stage, steps, rebuilds, bodies, contacts
/// and wall time per phase; per kernel family, CPU time and cost per row.
std::string format_profile(const TrialRecord& r);

/// Writes one trial under `root` ("/" or "/trials/000").
void write_trial(H5Writer& w, const std::string& root, const TrialRecord& r);

/// Reference sphere centres of every live body (the round-robin submission format).
void reference_spheres(const World& w, std::vector<double>& xyz, std::vector<std::int32_t>& body);

/// Writes /spheres/final of `file` (or of each trial) as CSV: trial, body, x, y, z (m).
void export_spheres_csv(const std::string& h5_path, const std::string& csv_path);

}  // namespace ss::io
