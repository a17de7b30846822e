// The thread governor (src/solver/threads.h) against synthetic step costs: it must settle on the
// faster thread count, leave a count it was given alone, react when load appears, and pay little
// for probing a count that is much slower.
#include "solver/threads.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <functional>

namespace ss {
namespace {

/// Runs `steps` steps whose cost in seconds is cost(threads, step); returns the total cost.
double drive(ThreadGovernor& g, int steps, const std::function<double(int, int)>& cost) {
  double total = 0;
  for (int k = 0; k < steps; ++k) {
    g.begin_step();
    const double s = cost(omp_get_max_threads(), k);
    total += s;
    g.end_step(s, true);
  }
  return total;
}

struct RestoreThreads {
  int saved = omp_get_max_threads();
  ~RestoreThreads() { omp_set_num_threads(saved); }
};

TEST(ThreadGovernor, FixedCountIsNeverChanged) {
  RestoreThreads r;
  ThreadGovernor g(3, false);
  drive(g, 5000, [](int n, int) { return n == 3 ? 1e-2 : 1e-4; });
  EXPECT_EQ(g.current(), 3);
  EXPECT_EQ(g.probes(), 0);
  EXPECT_EQ(g.steps_at()[3], 5000);
}

TEST(ThreadGovernor, KeepsTheFasterCountOnAnIdleMachine) {
  RestoreThreads r;
  ThreadGovernor g(2, true);
  // Two threads twice as fast: it stays at 2 and probes one thread rarely.
  const double t = drive(g, 200000, [](int n, int) { return n == 2 ? 0.5e-3 : 1e-3; });
  EXPECT_EQ(g.current(), 2);
  EXPECT_EQ(g.switches(), 0);
  EXPECT_GT(g.probes(), 0);
  const double ideal = 200000 * 0.5e-3;
  EXPECT_LT(t, 1.02 * ideal) << g.summary();  // probing costs under 2 %
}

TEST(ThreadGovernor, MovesToOneThreadWhenTheTeamIsSlower) {
  RestoreThreads r;
  ThreadGovernor g(2, true);
  // A busy core beside: two threads 60 % slower than one (as measured, docs/results.md).
  const double t = drive(g, 100000, [](int n, int) { return n == 2 ? 1.6e-3 : 1e-3; });
  EXPECT_EQ(g.current(), 1);
  EXPECT_GT(g.steps_at()[1], 99 * g.steps_at()[2]) << g.summary();
  EXPECT_LT(t, 1.02 * 100000 * 1e-3);  // never much slower than one thread
}

TEST(ThreadGovernor, ReactsWhenLoadAppearsAndGoes) {
  RestoreThreads r;
  ThreadGovernor g(2, true);
  // Idle for 20000 steps, loaded for 20000, idle again.
  auto cost = [](int n, int k) {
    const bool loaded = k >= 20000 && k < 40000;
    if (n == 1) return 1e-3;
    return loaded ? 20e-3 : 0.5e-3;
  };
  drive(g, 20000, cost);
  EXPECT_EQ(g.current(), 2);
  drive(g, 20000, [&](int n, int k) { return cost(n, k + 20000); });
  EXPECT_EQ(g.current(), 1);
  // The loaded stretch cost little more than one thread would have: the slow steps before the
  // switch and the aborted probes of two threads are few.
  const std::int64_t at2 = g.steps_at()[2];
  drive(g, 60000, [&](int n, int k) { return cost(n, k + 40000); });
  EXPECT_EQ(g.current(), 2) << g.summary();
  EXPECT_GT(g.steps_at()[2], at2 + 50000);
}

TEST(ThreadGovernor, AbortsAProbeThatIsMuchSlower) {
  RestoreThreads r;
  ThreadGovernor g(2, true);
  // Start at two threads that are 100 times slower: one window, then one thread for good, with
  // each later probe of two threads ended after its first step.
  drive(g, 50000, [](int n, int) { return n == 2 ? 0.1 : 1e-3; });
  EXPECT_EQ(g.current(), 1);
  EXPECT_LT(g.steps_at()[2], ThreadGovernor::kMinWindowSteps + 2 * g.probes()) << g.summary();
}

TEST(ThreadGovernor, UncountedStepsDoNotDecide) {
  RestoreThreads r;
  ThreadGovernor g(2, true);
  // Rebuild steps (uncounted) are slow at two threads; the counted ones are fast there.
  for (int k = 0; k < 100000; ++k) {
    g.begin_step();
    const int n = omp_get_max_threads();
    const bool rebuild = k % 10 == 0;
    g.end_step(rebuild ? (n == 2 ? 1e-2 : 1e-3) : (n == 2 ? 0.5e-3 : 1e-3), !rebuild);
  }
  EXPECT_EQ(g.current(), 2);
}

TEST(ThreadGovernor, UsableCpusIsPositive) {
  EXPECT_GE(usable_cpus(), 1);
  EXPECT_FALSE(ThreadGovernor(1, true).adaptive());  // one CPU: nothing to choose
}

}  // namespace
}  // namespace ss
