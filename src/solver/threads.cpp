#include "solver/threads.h"

#include <omp.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace ss {

namespace {
// The spin count set when the user set no policy: about 10-30 us of spinning at a barrier
// (libgomp's default is 300000, a few hundred microseconds, and "active" spins forever), then a
// futex sleep. Measured in docs/results.md ("Threads under load").
constexpr const char* kSpinCount = "10000";
constexpr const char* kMarker = "SS_WAIT_POLICY_SET";
}  // namespace

int usable_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

void apply_wait_policy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT") || std::getenv(kMarker))
    return;
  setenv("GOMP_SPINCOUNT", kSpinCount, 1);
  setenv(kMarker, "1", 1);
  execv("/proc/self/exe", argv);
  // The re-exec failed (no /proc): run on with libgomp's default policy; the governor still
  // guards the thread count.
  unsetenv("GOMP_SPINCOUNT");
}

std::string wait_policy_description() {
  std::string s;
  const bool ours = std::getenv(kMarker) != nullptr;
  if (const char* p = std::getenv("OMP_WAIT_POLICY")) s += std::string("OMP_WAIT_POLICY=") + p + " ";
  if (const char* p = std::getenv("GOMP_SPINCOUNT")) s += std::string("GOMP_SPINCOUNT=") + p + " ";
  if (s.empty()) return "libgomp default";
  s.pop_back();
  return s + (ours ? " (set by shapestudy)" : " (set by the user)");
}

ThreadGovernor::ThreadGovernor(int max_threads, bool adaptive)
    : max_(std::max(1, max_threads)), adaptive_(adaptive && max_threads > 1), cur_(max_),
      steps_at_(static_cast<std::size_t>(max_) + 1, 0) {
  candidates_.push_back(1);
  if (max_ >= 4) candidates_.push_back(max_ / 2);
  if (max_ > 1) candidates_.push_back(max_);
}

void ThreadGovernor::set_threads(int n) {
  if (n != applied_) {
    omp_set_num_threads(n);
    applied_ = n;
  }
}

int ThreadGovernor::next_candidate() {
  for (std::size_t k = 0; k < candidates_.size(); ++k) {
    const int c = candidates_[next_cand_ % candidates_.size()];
    ++next_cand_;
    if (c != cur_) return c;
  }
  return cur_;
}

void ThreadGovernor::begin_step() { set_threads(probing_ ? probe_ : cur_); }

void ThreadGovernor::end_step(double seconds, bool counted) {
  ++steps_at_[static_cast<std::size_t>(probing_ ? probe_ : cur_)];
  if (!adaptive_) return;
  since_probe_ += seconds;
  if (!counted) return;
  if (probing_) {
    probe_win_.add(seconds);
    // A probe much slower than the current count ends at once: it costs a step or a few.
    const bool terrible = seconds > 10.0 * ref_;
    const bool worse = probe_win_.n >= 4 && probe_win_.mean() > 1.5 * ref_;
    if (!terrible && !worse && !probe_win_.full()) return;
    ++probes_;
    probing_ = false;
    since_probe_ = 0;
    if (!terrible && !worse && probe_win_.mean() < kSwitchGain * ref_) {
      cur_ = probe_;
      ++switches_;
      ref_ = best_ = probe_win_.mean();
      interval_ = kFirstInterval;
    } else {
      interval_ = std::min(2.0 * interval_, kMaxInterval);
    }
    win_ = Window{};
    return;
  }
  win_.add(seconds);
  if (!win_.full()) return;
  ref_ = win_.mean();
  best_ = best_ > 0 ? std::min(best_, ref_) : ref_;
  win_ = Window{};
  const bool slowed = ref_ > kSlowdown * best_;
  if (since_probe_ >= interval_ || slowed) {
    probe_ = next_candidate();
    if (probe_ == cur_) return;
    probing_ = true;
    probe_win_ = Window{};
    best_ = ref_;
    if (slowed) interval_ = kFirstInterval;
  }
}

std::string ThreadGovernor::summary() const {
  std::ostringstream s;
  std::int64_t total = 0;
  for (auto n : steps_at_) total += n;
  s << (adaptive_ ? "adaptive, 1 to " : "fixed, ") << max_ << " thread" << (max_ > 1 ? "s" : "");
  if (total > 0) {
    s << "; steps at";
    for (std::size_t k = 1; k < steps_at_.size(); ++k)
      if (steps_at_[k] > 0) {
        char buf[64];
        std::snprintf(buf, sizeof buf, " %zu: %.1f %%", k,
                      100.0 * static_cast<double>(steps_at_[k]) / static_cast<double>(total));
        s << buf;
      }
  }
  if (adaptive_) s << "; " << probes_ << " probes, " << switches_ << " switches";
  s << "; wait policy " << wait_policy_description();
  return s.str();
}

}  // namespace ss
