// Whole-run benchmark: the full-size TC105 Device II clump fill (2700 clumps, 10,800 member
// spheres). The scene is first run until the particles have settled in the hopper (the first
// stage's end condition), then a fixed number of steps is timed at each thread count. Prints
// member-sphere-steps per second, body-steps per second and the peak resident memory.
//
//   ss_bench_run [--device II] [--shape clump] [--particles N] [--steps K] [--threads 1,2]
//                [--no-settle]
#include "contact/pair_table.h"
#include "scene/case.h"
#include "scene/runner.h"

#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  ss::CaseOverrides o;
  o.device = "II";
  o.shape = "clump";
  std::int64_t steps = 2000;
  std::vector<int> threads = {1, 2};
  bool settle = true;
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
    else if (a == "--set") o.sets.push_back(next());
    else if (a == "--threads") {
      threads.clear();
      std::stringstream s(next());
      std::string t;
      while (std::getline(s, t, ',')) threads.push_back(std::stoi(t));
    } else {
      std::fprintf(stderr, "usage: %s [--device I|II] [--shape S] [--particles N] [--steps K] "
                           "[--threads 1,2] [--no-settle] [--set key=value]\n", argv[0]);
      return 2;
    }
  }
  try {
    const ss::CaseSetup c = ss::resolve_case(o);
    ss::Trial trial(c);
    auto& w = trial.world();
    const auto t_set0 = std::chrono::steady_clock::now();
    if (settle) {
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
    const double n_bodies = static_cast<double>(w.alive_count());
    double n_spheres = 0;
    for (std::size_t e = 0; e < w.elems.size(); ++e) n_spheres += w.elems.alive[e];
    std::printf("scene: device %s, shape %s, %.0f bodies, %.0f elements, settled to t = %.3f s in %.1f s "
                "wall (%lld steps), dt = %.4g s\n",
                c.device.c_str(), c.shape.c_str(), n_bodies, n_spheres, w.time, settle_s,
                static_cast<long long>(w.step), w.dt);
    std::printf("contacts: %zu touching of %zu candidates (particle-particle), %zu of %zu (wall)\n",
                w.pp.touching_count(), w.pp.size(), w.pw.touching_count(), w.pw.size());
    for (int t : threads) {
      omp_set_num_threads(t);
      trial.simulation().run_steps(50);  // warm caches at this thread count
      const std::int64_t reb0 = trial.simulation().broad_phase().rebuilds();
      ss::reset_kernel_counters();
      const auto t0 = std::chrono::steady_clock::now();
      trial.simulation().run_steps(steps);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // The narrow-phase kernels' own counters over the timed steps (e.g. an iterative solver's
      // solves and fallbacks), only those that are not zero.
      std::string counters;
      for (const auto& [name, v] : ss::read_kernel_counters())
        if (v != 0) counters += " " + name + "=" + std::to_string(v);
      if (!counters.empty()) std::printf("kernel counters over the timed steps:%s\n", counters.c_str());
      std::printf("threads %d: %lld steps in %.3f s: %.3g sphere-steps/s, %.3g body-steps/s, "
                  "%.3f ms/step, %lld neighbour rebuilds\n",
                  t, static_cast<long long>(steps), s, n_spheres * static_cast<double>(steps) / s,
                  n_bodies * static_cast<double>(steps) / s, 1e3 * s / static_cast<double>(steps),
                  static_cast<long long>(trial.simulation().broad_phase().rebuilds() - reb0));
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
