// Google Benchmark kernels: the hot loops one at a time, on a dense random packing of TC105
// clumps (members overlapping their neighbours as in a settled pile); whole steps of the level
// set against the clump in that pile.
#include "contact/law/law.h"
#include "contact/pair_table.h"
#include "contact/pairs/levelset_contact.h"
#include "contact/pairs/sphere_sphere.h"
#include "core/config.h"
#include "core/rng.h"
#include "scene/case.h"
#include "shapes/levelset/levelset_geometry.h"
#include "shapes/potential/potential_geometry.h"
#include "solver/integrator.h"
#include "solver/simulation.h"

#include "packing.h"

#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <memory>

namespace {

using ss::bench::Packing;

void set_threads(benchmark::State& st) { omp_set_num_threads(static_cast<int>(st.range(1))); }

void BM_NarrowSphereSphere(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  const ss::PairTable& tab = ss::pair_table();
  const ss::NarrowInput in = ss::narrow_input(p.w);
  for (auto _ : st) {
    tab.pp[ss::kElemSphere][ss::kElemSphere](in, p.w.pp, 0, p.w.pp.size());
    benchmark::ClobberMemory();
  }
  st.counters["candidates"] = static_cast<double>(p.w.pp.size());
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.pp.size()));
}

void BM_LawLinearSpring(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  ss::LawChoice lc;
  const ss::LawFn law = ss::select_law(lc);
  const ss::LawInput in = ss::law_input(p.w);
  const ss::PairParams pp = p.sim->options().particle_particle;
  for (auto _ : st) {
    law(in, pp, p.w.pp, false, 0, p.w.pp.size());
    benchmark::ClobberMemory();
  }
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.pp.size()));
}

void BM_BroadPhaseRebuild(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    p.sim->broad_phase().rebuild(p.w);
    benchmark::ClobberMemory();
  }
  st.counters["elements"] = static_cast<double>(p.w.elems.size());
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.elems.size()));
}

void BM_GatherForces(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    ss::gather_contact_forces(p.w);
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.bodies.size()));
}

// The one-thread form of the same sums: one pass over the rows (the same bits, see
// scatter_contact_forces); the thread argument is ignored.
void BM_ScatterForces(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    ss::scatter_contact_forces(p.w);
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.bodies.size()));
}

void BM_Integrate(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  p.w.dt = 1e-12;  // keep the state fixed while timing
  for (auto _ : st) {
    ss::integrate_bodies(p.w);
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.bodies.size()));
}

// Potential-potential narrow phase on the same lattice of TC105 potential particles (one element
// per body, the iterative solve with warm starts from the previous call).
void BM_NarrowPotential(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)), "spring", "potential");
  const ss::PairTable& tab = ss::pair_table();
  const ss::NarrowInput in = ss::narrow_input(p.w);
  for (auto _ : st) {
    tab.pp[ss::kElemPotential][ss::kElemPotential](in, p.w.pp, 0, p.w.pp.size());
    benchmark::ClobberMemory();
  }
  st.counters["candidates"] = static_cast<double>(p.w.pp.size());
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.pp.size()));
}

// The same lattice with every warm start discarded before each pass: the cost of a contact's
// first step (cold start), against the warm steady state above.
void BM_NarrowPotentialCold(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)), "spring", "potential");
  const ss::PairTable& tab = ss::pair_table();
  const ss::NarrowInput in = ss::narrow_input(p.w);
  ss::reset_kernel_counters();
  for (auto _ : st) {
    std::fill(p.w.pp.kernel_state.begin(), p.w.pp.kernel_state.end(), 0.0);
    tab.pp[ss::kElemPotential][ss::kElemPotential](in, p.w.pp, 0, p.w.pp.size());
    benchmark::ClobberMemory();
  }
  // Fallbacks and iterations per solve.
  const auto counters = ss::read_kernel_counters();
  double solves = 0;
  for (const auto& [name, v] : counters)
    if (name == "potential_solves") solves = static_cast<double>(v);
  for (const auto& [name, v] : counters)
    if (name.rfind("potential_", 0) == 0 && name != "potential_solves" && solves > 0)
      st.counters[name.substr(10) + "/solve"] = static_cast<double>(v) / solves;
  st.counters["candidates"] = static_cast<double>(p.w.pp.size());
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(p.w.pp.size()));
}

// Level-set narrow phase on a lattice of 8^3 TC105 level sets, for voxel sizes d/10, d/20, d/50
// (d: the volume-equivalent diameter) and 100 to 2000 surface nodes, one thread. Reports the
// cost per candidate and the memory of one template (dense sampling copy and OpenVDB grid).
void BM_NarrowLevelSet(benchmark::State& st) {
  omp_set_num_threads(1);
  const double voxel = 1.0 / static_cast<double>(st.range(0));
  const std::vector<std::string> sets = {"shape.levelset.voxel_fraction=" + std::to_string(voxel),
                                         "shape.levelset.node_count=" + std::to_string(st.range(1))};
  Packing p(8, "spring", "levelset", sets);
  const ss::PairTable& tab = ss::pair_table();
  const ss::NarrowInput in = ss::narrow_input(p.w);
  for (auto _ : st) {
    tab.pp[ss::kElemLevelSet][ss::kElemLevelSet](in, p.w.pp, 0, p.w.pp.size());
    benchmark::ClobberMemory();
  }
  const auto& g = p.w.templates[0].geometry.as<ss::LevelSetGeometry>();
  // Candidate pairs (each is kLevelSetSlots rows of the list) and touching patches.
  const auto pairs = static_cast<std::int64_t>(p.w.pp.size()) / ss::pairs::kLevelSetSlots;
  st.counters["candidates"] = static_cast<double>(pairs);
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  st.counters["dense_MB"] = static_cast<double>(g.grid.bytes()) / 1e6;
  st.counters["vdb_MB"] = static_cast<double>(g.vdb_bytes) / 1e6;
  st.SetItemsProcessed(st.iterations() * pairs);
}

// A whole step of the packed scene (no rebuild is due: the packing is static at dt ~ 0).
void BM_FullStep(benchmark::State& st) {
  set_threads(st);
  Packing p(static_cast<int>(st.range(0)));
  p.w.dt = 1e-9;  // keep the packing in place: the rebuild is timed on its own
  for (auto _ : st) p.sim->step();
  st.counters["sphere-steps/s"] = benchmark::Counter(
      static_cast<double>(p.w.elems.size()) * static_cast<double>(st.iterations()),
      benchmark::Counter::kIsRate);
  st.counters["body-steps/s"] = benchmark::Counter(
      static_cast<double>(p.w.bodies.size()) * static_cast<double>(st.iterations()),
      benchmark::Counter::kIsRate);
}

// A whole step per body for the level set against the clump in the same pile (8^3 bodies of the
// lattice above, one thread, no rebuild due: dt ~ 0): voxel d/v (range 0; 0: the clump) and
// node count (range 1). Reports body-steps/s, the touching contacts (level set: patches, up to
// four per pair) and the memory of one template.
void BM_StepLevelSetVsClump(benchmark::State& st) {
  omp_set_num_threads(1);
  const bool clump = st.range(0) == 0;
  std::vector<std::string> sets;
  if (!clump) {
    sets = {"shape.levelset.voxel_fraction=" + std::to_string(1.0 / static_cast<double>(st.range(0))),
            "shape.levelset.node_count=" + std::to_string(st.range(1))};
  }
  Packing p(8, "spring", clump ? "clump" : "levelset", sets);
  p.w.dt = 1e-9;
  for (auto _ : st) p.sim->step();
  st.counters["body-steps/s"] = benchmark::Counter(
      static_cast<double>(p.w.bodies.size()) * static_cast<double>(st.iterations()),
      benchmark::Counter::kIsRate);
  st.counters["touching"] = static_cast<double>(p.w.pp.touching_count());
  if (!clump) {
    const auto& g = p.w.templates[0].geometry.as<ss::LevelSetGeometry>();
    st.counters["dense_MB"] = static_cast<double>(g.grid.bytes()) / 1e6;
    st.counters["vdb_MB"] = static_cast<double>(g.vdb_bytes) / 1e6;
  }
}

// 14^3 = 2744 clumps, about the Device II count; 1 and 2 threads.
#define SS_ARGS ->Args({14, 1})->Args({14, 2})->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_NarrowSphereSphere) SS_ARGS;
BENCHMARK(BM_NarrowPotential) SS_ARGS;
BENCHMARK(BM_NarrowPotentialCold) SS_ARGS;
BENCHMARK(BM_LawLinearSpring) SS_ARGS;
BENCHMARK(BM_BroadPhaseRebuild) SS_ARGS;
BENCHMARK(BM_GatherForces) SS_ARGS;
BENCHMARK(BM_ScatterForces)->Args({14, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Integrate) SS_ARGS;
BENCHMARK(BM_FullStep) SS_ARGS;
BENCHMARK(BM_NarrowLevelSet)
    ->ArgNames({"d_over_voxel", "nodes"})
    ->Args({10, 100})->Args({10, 500})->Args({20, 500})->Args({20, 2000})->Args({50, 2000})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepLevelSetVsClump)
    ->ArgNames({"d_over_voxel", "nodes"})
    ->Args({0, 0})->Args({10, 100})->Args({20, 500})->Args({30, 1000})->Args({50, 2000})
    ->Unit(benchmark::kMillisecond);

}  // namespace
