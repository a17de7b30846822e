// Whole-run benchmark: the full-size TC105 Device II clump fill (2700 clumps, 10,800 member
// spheres). The scene is first run until the particles have settled in the hopper (the first
// stage's end condition), then a fixed number of steps is timed at each thread count. Prints
// member-sphere-steps per second, body-steps per second and the peak resident memory.
//
//   ss_bench_run [--device II] [--shape clump] [--particles N] [--steps K] [--threads 1,2,auto]
//                [--no-settle] [--state FILE] [--load] [--repeat R]
//
// --threads: the thread counts to time, in turn; "auto" is the program's default (the governor
//   choosing between one thread and all, src/solver/threads.h).
// --state FILE: resume the settled scene from FILE if it exists, else settle and write it there
//   (a checkpoint), so repeated timings skip the settling.
// --load: time every thread setting twice, on an idle machine and with one busy process (a spin
//   loop at normal priority) beside it, and print both figures.
// --repeat R: time the list R times over, alternating (A B A B ...), for ratios.
// Each timing prints wall ms/step and, in brackets, the CPU time the process used per step (all
// its threads): on a shared machine the second moves much less with what else runs.
// --frame FILE: also write one frame of the settled scene (io/frames.h) to FILE, 5 times, and
//   print its size and the time to write it.
#include "contact/pair_table.h"
#include "io/frames.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "solver/threads.h"

#include <omp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace {

/// CPU time used by the whole process so far (every thread), s.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A busy process beside the benchmark: a spin loop at normal priority, killed on stop().
struct BusyCore {
  pid_t pid = -1;
  void start() {
    pid = fork();
    if (pid == 0) {
      volatile unsigned long x = 0;
      for (;;) x = x + 1;
    }
    usleep(200000);  // let the scheduler see it
  }
  void stop() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    pid = -1;
  }
  ~BusyCore() { stop(); }
};

}  // namespace

int main(int argc, char** argv) {
  ss::apply_wait_policy(argv);
  ss::CaseOverrides o;
  o.device = "II";
  o.shape = "clump";
  std::int64_t steps = 2000;
  std::vector<int> threads = {1, 2};  // 0: auto
  bool settle = true, load = false;
  std::string state, frame;
  int repeat = 1;
  int rebuilds = 0;  // > 0: also time this many neighbour-list rebuilds of the state
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--device") o.device = next();
    else if (a == "--shape") o.shape = next();
    else if (a == "--particles") o.particles = std::stoll(next());
    else if (a == "--steps") steps = std::stoll(next());
    else if (a == "--no-settle") settle = false;
    else if (a == "--load") load = true;
    else if (a == "--state") state = next();
    else if (a == "--frame") frame = next();
    else if (a == "--repeat") repeat = std::stoi(next());
    else if (a == "--rebuilds") rebuilds = std::stoi(next());
    else if (a == "--set") o.sets.push_back(next());
    else if (a == "--threads") {
      threads.clear();
      std::stringstream s(next());
      std::string t;
      while (std::getline(s, t, ',')) threads.push_back(t == "auto" ? 0 : std::stoi(t));
    } else {
      std::fprintf(stderr, "usage: %s [--device I|II] [--shape S] [--particles N] [--steps K] "
                           "[--threads 1,2,auto] [--no-settle] [--state FILE] [--load] [--repeat R] "
                           "[--rebuilds K] [--set key=value]\n", argv[0]);
      return 2;
    }
  }
  try {
    const ss::CaseSetup c = ss::resolve_case(o);
    ss::Trial trial(c);
    auto& w = trial.world();
    const auto t_set0 = std::chrono::steady_clock::now();
    const bool have_state = !state.empty() && access(state.c_str(), R_OK) == 0;
    if (have_state) {
      trial.resume(state);
    } else if (settle) {
      // Run the first stage (settling in the hopper / upper box) to its end condition.
      ss::RunControl rc;
      rc.threads = omp_get_max_threads();
      // Step until the first stage has ended: the stage counter is not public, so run in chunks
      // and watch the kinetic energy criterion the stage uses.
      const double rest_ke = 0.5 * c.tmpl.mass * c.rest.speed * c.rest.speed;
      const std::int64_t chunk = 500;
      while (w.time < c.settle_max_time) {
        trial.simulation().run_steps(chunk);
        if (w.time > c.settle_min_time && w.kinetic_energy() / static_cast<double>(w.alive_count()) < rest_ke) break;
      }
    }
    const double settle_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_set0).count();
    if (!state.empty() && !have_state) trial.checkpoint(state);
    const double n_bodies = static_cast<double>(w.alive_count());
    double n_spheres = 0;
    for (std::size_t e = 0; e < w.elems.size(); ++e) n_spheres += w.elems.alive[e];
    std::printf("scene: device %s, shape %s, %.0f bodies, %.0f elements, settled to t = %.3f s in %.1f s "
                "wall (%lld steps), dt = %.4g s\n",
                c.device.c_str(), c.shape.c_str(), n_bodies, n_spheres, w.time, settle_s,
                static_cast<long long>(w.step), w.dt);
    if (!frame.empty()) {
      trial.simulation().run_steps(1);  // contact forces of the current state
      double best = 1e300;
      for (int k = 0; k < 5; ++k) {
        const auto f0 = std::chrono::steady_clock::now();
        ss::io::write_frame(frame, w, 0, true);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - f0).count());
      }
      std::error_code ec;
      const auto bytes = std::filesystem::file_size(frame, ec);
      std::printf("frame: %.1f KiB (%zu bytes), written in %.1f ms (best of 5), %zu touching contacts\n",
                  static_cast<double>(bytes) / 1024.0, static_cast<std::size_t>(bytes), 1e3 * best,
                  w.pp.touching_count() + w.pw.touching_count());
    }
    std::printf("cpus: %d usable; wait policy %s\n", ss::usable_cpus(),
                ss::wait_policy_description().c_str());
    BusyCore busy;
    for (int round = 0; round < repeat; ++round)
      for (int loaded = 0; loaded <= (load ? 1 : 0); ++loaded) {
        if (loaded) busy.start();
        for (int t : threads) {
          // Every setting times the same steps: from the stored state when there is one.
          if (!state.empty()) trial.resume(state);
          ss::ThreadGovernor gov(t > 0 ? t : ss::usable_cpus(), t == 0);
          trial.simulation().set_governor(&gov);
          trial.simulation().run_steps(50);  // warm caches at this thread count
          const std::int64_t reb0 = trial.simulation().broad_phase().rebuilds();
          ss::reset_kernel_counters();
          const ss::StepProfile p0 = trial.simulation().profile();
          const ss::Simulation::ThreadBusy busy0 = trial.simulation().thread_busy();
          const auto t0 = std::chrono::steady_clock::now();
          const double c0 = process_cpu_seconds();
          trial.simulation().run_steps(steps);
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          const double cpu = process_cpu_seconds() - c0;
          trial.simulation().set_governor(nullptr);
          const ss::StepProfile dp = trial.simulation().profile() - p0;
          if (round == 0 && loaded == 0 && t == threads.front())
            std::printf("contacts after the timed steps: %zu touching of %zu candidates "
                        "(particle-particle), %zu of %zu (wall)\n",
                        w.pp.touching_count(), w.pp.size(), w.pw.touching_count(), w.pw.size());
          // The narrow-phase kernels' own counters over the timed steps (e.g. an iterative
          // solver's solves and fallbacks), only those that are not zero.
          std::string counters;
          for (const auto& [name, v] : ss::read_kernel_counters())
            if (v != 0) counters += " " + name + "=" + std::to_string(v);
          if (!counters.empty()) std::printf("kernel counters over the timed steps:%s\n", counters.c_str());
          const std::string label = t > 0 ? std::to_string(t) : "auto";
          std::printf("threads %s%s: %lld steps in %.3f s: %.3g sphere-steps/s, %.3g body-steps/s, "
                      "%.3f ms/step (%.3f ms CPU), %lld neighbour rebuilds%s%s\n",
                      label.c_str(), loaded ? " (one busy core beside)" : "",
                      static_cast<long long>(steps), s, n_spheres * static_cast<double>(steps) / s,
                      n_bodies * static_cast<double>(steps) / s, 1e3 * s / static_cast<double>(steps),
                      1e3 * cpu / static_cast<double>(steps),
                      static_cast<long long>(trial.simulation().broad_phase().rebuilds() - reb0),
                      t == 0 ? "; " : "", t == 0 ? gov.summary().c_str() : "");
          // Where the wall time of those steps went, per step (Simulation's phases).
          const double per = 1e3 / static_cast<double>(std::max<std::int64_t>(1, dp.steps));
          std::printf("  phases, ms/step: rebuilds %.3f, rest of broad phase %.3f, contacts %.3f, "
                      "bodies %.3f, stages %.3f\n",
                      dp.rebuild_s * per, (dp.broad_s - dp.rebuild_s) * per, dp.contacts_s * per,
                      dp.bodies_s * per, dp.post_s * per);
          // How evenly the threads shared the passes: each thread's working time per step (a
          // thread waits at the end of a pass for the slowest one).
          const ss::Simulation::ThreadBusy& busy1 = trial.simulation().thread_busy();
          if (busy1.threads() > 1 && t != 1) {
            std::string in_contacts, in_bodies;
            for (std::size_t k = 0; k < busy1.threads(); ++k) {
              char buf[64];
              std::snprintf(buf, sizeof buf, "%s%.3f", k ? " / " : "", (busy1.contacts(k) - busy0.contacts(k)) * per);
              in_contacts += buf;
              std::snprintf(buf, sizeof buf, "%s%.3f", k ? " / " : "", (busy1.bodies(k) - busy0.bodies(k)) * per);
              in_bodies += buf;
            }
            std::printf("  threads' working time, ms/step: contact pass %s, body pass %s\n", in_contacts.c_str(),
                        in_bodies.c_str());
          }
          std::fflush(stdout);
        }
        if (loaded) busy.stop();
      }
    if (rebuilds > 0) {
      // The broad phase alone: K rebuilds of the same state at each thread count (best and mean).
      for (int t : threads) {
        const int nt = t > 0 ? t : ss::usable_cpus();
        omp_set_num_threads(nt);
        if (!state.empty()) trial.resume(state);
        trial.simulation().broad_phase().rebuild(w);  // warm
        double best = 1e300, sum = 0;
        for (int k = 0; k < rebuilds; ++k) {
          const auto r0 = std::chrono::steady_clock::now();
          trial.simulation().broad_phase().rebuild(w);
          const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
          best = std::min(best, s);
          sum += s;
        }
        std::printf("rebuild, threads %d: %.3f ms best, %.3f ms mean of %d (%zu + %zu candidates)\n",
                    nt, 1e3 * best, 1e3 * sum / rebuilds, rebuilds, w.pp.size(), w.pw.size());
      }
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("peak memory: %.1f MB (max resident set)\n", static_cast<double>(ru.ru_maxrss) / 1024.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ss_bench_run: %s\n", e.what());
    return 1;
  }
  return 0;
}
