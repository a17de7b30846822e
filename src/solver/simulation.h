// The step pipeline. It is assembled once from what the scene asks for: an effect that is off
// has no stage (and, for contact sub-models, no per-contact state). `stages()` lists it; `shapestudy
// info` prints it.
#pragma once

#include "contact/law/law.h"
#include "contact/law/params.h"
#include "contact/pair_table.h"
#include "solver/broadphase.h"
#include "solver/integrator.h"
#include "solver/sleep.h"
#include "solver/threads.h"
#include "solver/world.h"

#include <functional>
#include <string>
#include <vector>

namespace ss {

/// What physics a scene uses.
struct PhysicsOptions {
  LawChoice law;
  PairParams particle_particle;
  PairParams particle_wall;
  Vec3 gravity = Vec3::Zero();
  double global_damping = 0;  ///< Cundall's local non-viscous damping coefficient; 0 = off
  double skin = 0;            ///< Verlet skin, m
  bool moving_walls = false;  ///< some wall has a motion program
  SleepOptions sleep;         ///< deactivation of bodies at rest (off by default)
};

/// Read-only views of a world for the narrow-phase kernels and the contact law (the simulation
/// and the benchmarks build their inputs here).
NarrowInput narrow_input(const World& w);
LawInput law_input(const World& w);

/// Where a simulation's time went, accumulated from its start (wall seconds per phase of the
/// step, CPU seconds per pair-table cell summed over threads). Differences of two snapshots give
/// the profile of a stretch of steps (Trial keeps one per device stage).
struct StepProfile {
  std::int64_t steps = 0, rebuilds = 0;
  double broad_s = 0;     ///< walls, rebuild check and neighbour rebuilds
  double rebuild_s = 0;   ///< of which neighbour rebuilds
  double contacts_s = 0;  ///< the contact pass (narrow phase + law)
  double bodies_s = 0;    ///< the body pass (gather, body forces, integration)
  double post_s = 0;      ///< stages after integration (sinks, scene actions)
  std::int64_t asleep_body_steps = 0;  ///< body-steps skipped because the body slept
  std::vector<double> cell_cpu_s;         ///< per cell (Simulation::cell_name), kernel + law
  std::vector<std::int64_t> cell_rows;    ///< candidate rows processed per cell
  StepProfile operator-(const StepProfile& o) const;
  /// As doubles, for checkpoints (from_flat inverts it; it also reads the older layout without
  /// asleep_body_steps, as 0).
  std::vector<double> flat() const;
  static StepProfile from_flat(const std::vector<double>& v);
};

class Simulation {
 public:
  struct Stage {
    std::string name;
    std::function<void()> run;
  };

  /// Builds the pipeline for world w (which must outlive the simulation).
  Simulation(World& w, const PhysicsOptions& opt);

  /// Advances one time step: walls, broad phase, then one parallel pass over the contacts
  /// (narrow phase and law, chunk by chunk) and one over the bodies (forces, integration).
  void step();
  /// Advances n steps.
  void run_steps(std::int64_t n) {
    for (std::int64_t i = 0; i < n; ++i) step();
  }

  /// Lets `g` choose the thread count of every step from here on (nullptr: leave it alone). The
  /// governor must outlive the simulation or be detached.
  void set_governor(ThreadGovernor* g) { gov_ = g; }
  ThreadGovernor* governor() const { return gov_; }

  /// Appends a stage after integration (sinks, scene actions).
  void add_stage(std::string name, std::function<void()> fn);

  /// The pipeline, one line per stage.
  std::vector<std::string> stages() const;

  World& world() { return w_; }
  const World& world() const { return w_; }
  BroadPhase& broad_phase() { return bp_; }
  const BroadPhase& broad_phase() const { return bp_; }
  const PhysicsOptions& options() const { return opt_; }
  /// Deactivation of bodies at rest (its state is checkpointed by the trial).
  Sleep& sleep() { return sleep_; }
  const Sleep& sleep() const { return sleep_; }
  /// Recomputes the contact geometry for the current positions without advancing (for output).
  void refresh_forces();

  /// Largest |v| + |w| L of a live body after the last step (m/s).
  double max_speed() const { return max_speed_; }
  /// Work the moving walls have done on the particles since the start (J; checkpointed).
  double wall_work() const { return wall_work_; }
  void set_wall_work(double w) { wall_work_ = w; }

  /// The accumulated profile (see StepProfile).
  const StepProfile& profile() const { return prof_; }
  /// Seconds each OpenMP thread worked in the contact pass (its chunks, as timed for the
  /// profile's kernel cells) and in the body pass since the start (a diagnostic of how evenly the
  /// threads share a step, not checkpointed: the time a thread waits at a barrier is the slowest
  /// thread's working time less its own).
  struct ThreadBusy {
    static constexpr std::size_t kStride = 8;  ///< doubles per thread: one cache line each
    std::vector<double> contacts_s, bodies_s;  ///< thread t at [t * kStride]
    std::size_t threads() const { return contacts_s.size() / kStride; }
    double contacts(std::size_t t) const { return t < threads() ? contacts_s[t * kStride] : 0.0; }
    double bodies(std::size_t t) const { return t < threads() ? bodies_s[t * kStride] : 0.0; }
  };
  const ThreadBusy& thread_busy() const { return busy_; }
  void restore_profile(const StepProfile& p) { prof_ = p; }
  /// Number of pair-table cells and their names ("sphere-sphere", "sphere-cylinder", ...).
  static std::size_t cell_count();
  static std::string cell_name(std::size_t cell);

  /// Fewer chunks than this run on one thread (a fork costs more than it saves).
  static constexpr std::ptrdiff_t kMinParallelChunks = 4;

 private:
  /// A unit of parallel work: rows [begin, end) of a batch, through its kernel and then the law.
  struct Chunk {
    ContactSet* set;
    BatchKernel kernel;
    bool wall;
    std::uint16_t cell;
    std::size_t begin, end;
    std::size_t rows_run = 0;  ///< rows the last pass computed (fewer than end - begin when some sleep)
    std::uint16_t part = 0;    ///< the BodyPartition part of its rows' elements a: who runs it
  };
  void narrow_phase();
  void plan_chunks();
  /// The partition for this step's thread count and rows (planned again when either changed).
  void plan_partition();
  void contact_phase();
  World& w_;
  PhysicsOptions opt_;
  BroadPhase bp_;
  LawFn law_ = nullptr;
  BodyStepOptions body_opt_;
  BodyPartition part_;
  Sleep sleep_;
  std::vector<std::string> names_;
  std::vector<Chunk> chunks_;
  std::vector<Stage> post_;
  ThreadGovernor* gov_ = nullptr;
  StepProfile prof_;
  double max_speed_ = 0, wall_work_ = 0;
  std::vector<double> thread_cell_cpu_;  ///< per thread x cell, reduced after each contact pass
  ThreadBusy busy_;
};

}  // namespace ss
