// How many OpenMP threads a run uses, and how they wait.
//
// On a machine that other work shares, a thread team is only as fast as its slowest thread: a
// team of two on two cores with a third process beside them waits at every barrier for the
// thread the scheduler has set aside. So the default is chosen by measurement, not assumed: the
// governor times the steps at the current thread count, now and then times a short window at
// another count (one thread, all threads), and keeps whichever was faster. Results do not depend
// on the thread count (forces are gathered per body in a fixed order), so switching changes
// nothing but the time. A count the user gives (--threads N, OMP_NUM_THREADS) is kept fixed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ss {

/// CPUs this process may run on (its affinity mask), at least 1.
int usable_cpus();

/// Sets the OpenMP waiting policy for this process unless the user set one (OMP_WAIT_POLICY or
/// GOMP_SPINCOUNT in the environment): threads spin briefly at a barrier, then sleep, so that a
/// thread waiting for a descheduled partner gives its core back. libgomp reads the policy when
/// it loads, so this re-executes the program once with the variables set (argv unchanged); call
/// it first thing in main. Returns only when nothing had to change or the re-exec failed.
void apply_wait_policy(char** argv);

/// The policy in effect, for the record ("OMP_WAIT_POLICY=passive (user)", ...).
std::string wait_policy_description();

class ThreadGovernor {
 public:
  /// `max_threads`: the most threads to use (>= 1). `adaptive`: choose by measurement among
  /// 1, max/2 (4 or more) and max; else always max_threads.
  ThreadGovernor(int max_threads, bool adaptive);

  /// Before a step: sets the OpenMP thread count the step will use.
  void begin_step();
  /// After it: its wall time in seconds; `counted` false for a step whose time says nothing about
  /// the thread count (a neighbour-list rebuild, an output).
  void end_step(double seconds, bool counted);

  int current() const { return cur_; }
  int max_threads() const { return max_; }
  bool adaptive() const { return adaptive_; }
  /// Steps run at each thread count (index = threads), probes tried and switches made.
  const std::vector<std::int64_t>& steps_at() const { return steps_at_; }
  int probes() const { return probes_; }
  int switches() const { return switches_; }
  /// One line: policy, counts used and their share of steps, probes, switches.
  std::string summary() const;

  // Tuning constants (documented in docs/architecture.md, "Threads").
  static constexpr int kMinWindowSteps = 8;
  static constexpr double kMinWindowSeconds = 0.02;
  static constexpr int kMaxWindowSteps = 4096;
  static constexpr double kFirstInterval = 0.25;  ///< s of wall time between probes, at first
  static constexpr double kMaxInterval = 4.0;     ///< ... doubling up to this while nothing changes
  static constexpr double kSwitchGain = 0.95;     ///< switch when the probe is at least 5 % faster
  static constexpr double kSlowdown = 1.3;        ///< a window this much slower than the best: probe now

 private:
  struct Window {
    int n = 0;
    double sum = 0;
    void add(double s) {
      ++n;
      sum += s;
    }
    double mean() const { return n ? sum / n : 0.0; }
    bool full() const {
      return n >= kMaxWindowSteps || (n >= kMinWindowSteps && sum >= kMinWindowSeconds);
    }
  };
  void set_threads(int n);
  int next_candidate();

  int max_ = 1;
  bool adaptive_ = false;
  std::vector<int> candidates_;
  int cur_ = 1;
  int applied_ = 0;
  bool probing_ = false;
  int probe_ = 1;
  std::size_t next_cand_ = 0;
  Window win_, probe_win_;
  double ref_ = 0;      ///< mean step time of the last full window at cur_
  double best_ = 0;     ///< best window mean at cur_ since the last probe
  double since_probe_ = 0, interval_ = kFirstInterval;
  std::vector<std::int64_t> steps_at_;
  int probes_ = 0, switches_ = 0;
};

}  // namespace ss
