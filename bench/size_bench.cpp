// Cost against size: the benchmark lattice (bench/packing.h) of n^3 TC105 clumps, its members
// overlapping as in a settled pile. The lattice is held in place (dt = 1e-9 s: released at the
// case's step it would fly apart), so a step and a neighbour-list rebuild are timed apart, each
// against the number of bodies, with the memory the scene takes.
//
//   ss_bench_size --n 46 [--steps K] [--threads T] [--order row|morton] [--pencil P]
//
// --pencil P numbers the lattice in columns of P x P cells (the third index fastest within each):
// a body's neighbours then lie 1, n and P n bodies away instead of 1, n and n^2.
//
// Prints one line of key=value pairs: bodies, spheres, candidates and touching contacts, the
// wall time per step (no rebuild due), body-steps/s and sphere-steps/s, the best of three
// rebuilds, and the resident memory the scene added (bytes per body and per sphere element). One size per process,
// so that each measures its own memory; bench/size_scaling.py runs the sizes and fits the slope.
#include "packing.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

namespace {

double resident_bytes() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, rss = 0;
  f >> pages >> rss;
  return static_cast<double>(rss) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

}  // namespace

int main(int argc, char** argv) {
  int n = 10, threads = 1;
  long steps = 50;
  bool morton = false;
  int pencil = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--n") n = std::stoi(v);
    else if (a == "--steps") steps = std::stol(v);
    else if (a == "--threads") threads = std::stoi(v);
    else if (a == "--order" && (v == "row" || v == "morton")) morton = v == "morton";
    else if (a == "--pencil") pencil = std::stoi(v);
    else {
      std::fprintf(stderr, "usage: %s [--n N] [--steps K] [--threads T] [--order row|morton] [--pencil P]\n", argv[0]);
      return 2;
    }
  }
  if (argc % 2 == 0 || n < 2 || steps < 1 || threads < 1 || pencil < 0 || (morton && pencil > 0)) {
    std::fprintf(stderr, "usage: %s [--n N >= 2] [--steps K >= 1] [--threads T >= 1] [--order row|morton | --pencil P >= 1]\n", argv[0]);
    return 2;
  }
  omp_set_num_threads(threads);
  try {
    ss::CaseOverrides o;  // the template alone, to take the libraries' and the case's memory out
    (void)ss::resolve_case(o);
    const double rss0 = resident_bytes();
    const auto t_build = std::chrono::steady_clock::now();
    ss::bench::Packing p(n, "spring", "clump", {}, morton, pencil);
    const double build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_build).count();
    p.w.dt = 1e-9;  // the packing stays in place: no rebuild falls due
    p.sim->run_steps(3);  // warm
    const std::int64_t reb0 = p.sim->broad_phase().rebuilds();
    const ss::StepProfile prof0 = p.sim->profile();
    const auto t0 = std::chrono::steady_clock::now();
    p.sim->run_steps(steps);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Where a step goes: the contact pass (kernels, law) and the body pass (sums, integration).
    const double contacts_ms = 1e3 * (p.sim->profile().contacts_s - prof0.contacts_s) / static_cast<double>(steps);
    const double bodies_ms = 1e3 * (p.sim->profile().bodies_s - prof0.bodies_s) / static_cast<double>(steps);
    const std::size_t candidates = p.w.pp.size(), touching = p.w.pp.touching_count();
    double rebuild_s = 1e300;
    for (int k = 0; k < 3; ++k) {
      const auto r0 = std::chrono::steady_clock::now();
      p.sim->broad_phase().rebuild(p.w);
      rebuild_s = std::min(rebuild_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count());
    }
    const double added = resident_bytes() - rss0;
    const double bodies = static_cast<double>(p.w.bodies.size());
    const double spheres = static_cast<double>(p.w.elems.size());
    std::printf("n=%d bodies=%.0f spheres=%.0f candidates=%zu touching=%zu threads=%d steps=%ld "
                "ms_per_step=%.6g body_steps_per_s=%.6g sphere_steps_per_s=%.6g rebuilds=%lld "
                "rebuild_ms=%.6g build_s=%.3g bytes_per_body=%.6g bytes_per_sphere=%.6g "
                "contacts_ms=%.6g bodies_ms=%.6g morton=%d pencil=%d\n",
                n, bodies, spheres, candidates, touching, threads, steps,
                1e3 * s / static_cast<double>(steps), bodies * static_cast<double>(steps) / s,
                spheres * static_cast<double>(steps) / s,
                static_cast<long long>(p.sim->broad_phase().rebuilds() - reb0) - 3, 1e3 * rebuild_s, build_s,
                added / bodies, added / spheres, contacts_ms, bodies_ms, morton ? 1 : 0, pencil);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ss_bench_size: %s\n", e.what());
    return 1;
  }
  return 0;
}
