// A sweep: many trials of one base case, in named variations (each a list of `--set`
// overrides) times a list of seeds. `shapestudy sweep FILE` reads the file, checks every
// variation before anything runs, hands the trials out (local worker processes, or MPI ranks with
// rank 0 handing the next trial to whichever rank is free), keeps every finished trial, skips
// them when the same sweep runs again, and merges them into one result file and a CSV summary.
//
//   [sweep]
//   device = "II"                    # the built-in case of a device, or
//   case = "my_case.toml"            # a case file (relative to this file's folder)
//   shape = "clump"                  # optional, as --shape
//   particles = 500                  # optional, as --particles
//   seeds = [1, 2, 3, 4, 5]          # or: seeds = 5 (1 to 5), with seed_start = 1
//   set = ["time.dt_fraction=0.1"]   # overrides of every trial (optional)
//   out = "runs/wall-speed.h5"       # merged result (relative to the current folder)
//   csv = "runs/wall-speed.csv"      # summary (default: out with .csv)
//   threads = 1                      # OpenMP threads per trial
//   workers = 0                      # local worker processes (0: usable CPUs / threads)
//
//   [[variation]]
//   name = "wall 43 mm/s"
//   set = ["device.wall_speed=0.043"]
#pragma once

#include "scene/case.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ss {

struct SweepTrial {
  std::int64_t index = 0;      ///< 0..n-1, variation-major
  std::string variation;       ///< its name
  std::vector<std::string> sets;  ///< the variation's overrides (after the sweep's own)
  std::uint64_t seed = 1;
  CaseOverrides overrides;     ///< everything that resolves this trial's case
  /// The command-line arguments of `shapestudy run` that run this trial (without the program,
  /// --out, --checkpoint): also the trial's identity when a sweep is resumed.
  std::vector<std::string> args;
};

struct SweepPlan {
  std::string file;            ///< the sweep file
  std::string text;            ///< its text (stored in the merged result)
  std::string out, csv;
  int threads = 1;
  int workers = 0;
  std::vector<std::string> variations;
  std::vector<SweepTrial> trials;
};

/// Reads and checks a sweep file (ConfigError naming the file and key); the variations' cases
/// are checked by check_sweep.
SweepPlan read_sweep(const std::string& path);

/// Resolves the first trial of every variation (a bad override names the variation), before
/// anything runs.
void check_sweep(const SweepPlan& plan);

}  // namespace ss
