// Pieces of the shapestudy program shared by its commands (run, sweep): the options of a run,
// the MPI ranks, running one trial into a result file, the exit codes.
#pragma once

#include "io/results.h"
#include "scene/case.h"

#ifdef SS_HAVE_MPI
#include <mpi.h>
#endif

#include <cstdint>
#include <string>
#include <vector>

namespace app {

struct Options {
  ss::CaseOverrides co;
  std::string out;
  int threads = 0;
  std::int64_t trials = 1;
  bool quiet = false;
  bool profile = false;
  std::string checkpoint;
  std::string resume;
  std::int64_t stop_after = -1;
};

// Under mpirun, trials are spread over the ranks (trial k on rank k mod size); each writes its
// finished trials to the run's parts folder and rank 0 merges them into the one result file.
struct Ranks {
  int rank = 0, size = 1;
  bool mpi = false;
  void barrier() const {
#ifdef SS_HAVE_MPI
    if (mpi) MPI_Barrier(MPI_COMM_WORLD);
#endif
  }
  /// The largest of every rank's value (exit codes).
  int max(int v) const {
#ifdef SS_HAVE_MPI
    int out = v;
    if (mpi) MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return out;
#else
    return v;
#endif
  }
};
extern Ranks g_ranks;

/// Exit codes (README): 0 done, 1 an error while running, 2 bad input, 3 a trial went unstable
/// (its result is marked failed), 4 stopped by --stop-after (resumable from the checkpoint).
constexpr int kExitUnstable = 3, kExitStopped = 4;

/// Default interval of checkpoints when --checkpoint is given without output.checkpoint_interval.
constexpr double kDefaultCheckpointInterval = 300.0;

/// What one trial needs besides its case.
struct TrialPlan {
  std::int64_t index = 0;
  std::string result;      ///< file this trial's result is written to
  std::string root = "/";  ///< group in it
  std::string checkpoint;  ///< "" : none
  std::string resume;      ///< explicit --resume file
};

struct TrialOutcome {
  int code = 0;  ///< 0, kExitUnstable or kExitStopped
  ss::io::TrialRecord record;
  bool kept = false;  ///< finished in an earlier run, not run again
};


/// Runs one trial of case `ck` into p.result (resuming p.checkpoint when it belongs to the same
/// case); an unstable trial is written marked failed (code kExitUnstable).
TrialOutcome run_trial(const Options& o, const ss::CaseSetup& ck, const TrialPlan& p, int threads,
                       bool adaptive);
/// A trial's result from an earlier run: true, with its summary in t, when `file` holds it.
bool kept_part(const std::string& file, const std::string& case_text, TrialOutcome& t);
/// "/trials/NNN".
std::string trial_group(std::int64_t k);
/// DIR/trial-NNN.h5.
std::string part_file(const std::string& dir, std::int64_t k);
/// The XDMF files beside a result whose trials hold frames; returns the files written.
std::vector<std::string> write_xdmf_files(const std::string& out, std::int64_t trials, bool many);

/// `shapestudy sweep FILE` (apps/sweep.cpp).
/// `only`: run just these variations; `seeds`: just these seeds ("N", "A-B" or comma lists of
/// them); the merge waits until every trial is done.
int cmd_sweep(const std::string& file, int workers, bool quiet, bool dry_run,
              const std::vector<std::string>& only, const std::vector<std::string>& seeds,
              char** argv);

}  // namespace app
