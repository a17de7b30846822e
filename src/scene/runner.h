// Runs one trial of a case: builds the world, runs the device's stages with their end conditions,
// sinks particles that left, samples the series, checkpoints, measures the AOR.
#pragma once

#include "io/results.h"
#include "scene/case.h"
#include "scene/devices.h"
#include "solver/simulation.h"

#include <chrono>
#include <functional>
#include <memory>
#include <string>

namespace ss {

struct RunControl {
  int threads = 1;                  ///< the most OpenMP threads
  bool adaptive_threads = false;    ///< choose 1..threads by measurement (ThreadGovernor)
  bool progress = false;            ///< progress line on stderr (only on a terminal)
  std::string checkpoint_path;      ///< where checkpoints go (empty: none)
  std::string resume_path;          ///< resume from this checkpoint
  std::int64_t stop_after_steps = -1;  ///< stop (after a checkpoint) at this step: tests, batch limits
  std::string frames_dir;           ///< folder of the frame files (output.frame_interval > 0)
};

/// The state of a run (everything a checkpoint holds besides the world).
struct RunState {
  int stage = 0;
  bool stage_begun = false;
  double stage_start = 0;
  double motions_end = -1;          ///< time all motions of the stage stopped (-1: moving)
  std::vector<Vec3> motion_start;
  std::vector<std::uint8_t> motion_active;
  double next_check = 0, next_series = 0;
  std::vector<double> stage_end_time;
  io::Series series;
  std::string warnings;
  std::vector<double> prof_begin;   ///< StepProfile::flat() when the current stage began
  std::vector<double> stage_prof;   ///< per ended stage, its StepProfile::flat() delta
  std::vector<double> stage_wall;   ///< per ended stage, its wall time (s)
  double stage_wall_begin = 0;      ///< trial wall time when the current stage began
  double energy_start = 0;          ///< kinetic + potential + elastic energy at the start (J)
  double energy_scale = 0;          ///< size of the energies of the scene (J), for the tolerance
  double energy_removed = 0;        ///< kinetic + potential energy of the bodies sunk (J)
  double wall_work = 0;             ///< work of the moving walls (Simulation::wall_work) (J)
  double next_frame = 0;            ///< simulated time of the next frame
  std::int64_t frames = 0;          ///< frames written
};

/// Limits of a run that goes wrong (docs/reliability.md): beyond them the trial stops with an
/// UnstableError.
struct RunLimits {
  /// A body's fastest point may move at most this fraction of the smallest element radius in one
  /// step (more can pass through a wall or a particle without a contact).
  static constexpr double kMaxStepFraction = 0.25;
  /// Energy may exceed what the start, gravity and the walls supplied by this fraction of the
  /// scene's energy scale (integration error is far smaller; a blow-up far larger).
  static constexpr double kEnergyTolerance = 0.05;
  /// Placed bodies (custom scenes) may overlap at the start by at most this fraction of the
  /// contact radius.
  static constexpr double kMaxInitialOverlap = 0.05;
};

class Trial {
 public:
  explicit Trial(const CaseSetup& c);
  /// Runs to the end (or to stop_after_steps). Returns true when all stages completed.
  bool run(const RunControl& rc);
  /// The record of the trial (after a completed run; after a failed one, with status "failed"
  /// and the reason given to mark_failed).
  io::TrialRecord record() const;
  /// Frame files written so far (in RunControl::frames_dir), in order.
  std::vector<std::string> frame_files() const;
  /// Marks the trial failed (an UnstableError stopped it) with the reason.
  void mark_failed(const std::string& why) { failure_ = why; }
  World& world() { return world_; }
  Simulation& simulation() { return *sim_; }
  const DeviceScene& device() const { return *device_; }
  /// Writes a checkpoint now.
  void checkpoint(const std::string& path);
  /// Restores the state of a checkpoint written by a trial of the same case.
  void resume(const std::string& path);

 private:
  bool at_rest() const;
  /// Kinetic + gravitational potential energy of the live bodies (J).
  double mechanical_energy() const;
  /// Kinetic + potential energy of body b (J).
  double body_energy(std::uint32_t b) const;
  /// Throws UnstableError when energy, overlap or speed went beyond what the run allows.
  void check_physics();
  /// Refuses a custom scene whose placed bodies overlap deeply or move too fast for the step.
  void check_initial_state();
  double min_element_radius_ = 0;
  void begin_stage(const StageDef& s);
  void write_frame();
  std::string frames_dir_;
  /// Wall time of the trial so far, across resumes.
  double wall_now() const;
  CaseSetup c_;
  World world_;
  std::unique_ptr<DeviceScene> device_;
  std::unique_ptr<Simulation> sim_;
  std::vector<StageDef> stages_;
  RunState st_;
  io::BodySnapshot initial_;
  std::int64_t generated_ = 0;
  double wall_time_ = 0;
  std::chrono::steady_clock::time_point run_t0_{};
  double run_wall0_ = 0;
  std::string start_time_, end_time_;
  int threads_ = 1;
  std::unique_ptr<ThreadGovernor> gov_;
  bool done_ = false;
  std::string failure_;
};

/// Current UTC time, ISO 8601.
std::string now_iso8601();

}  // namespace ss
