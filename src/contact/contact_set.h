// A set of contact candidates with their history: the Verlet list of the broad phase. A candidate
// exists while two elements are within the skin; it holds the per-contact state of the active
// sub-models (history stride = sum of their sizes, 0 when nothing needs history), so history
// survives every rebuild of the list for as long as the pair stays a candidate.
#pragma once

#include "contact/geom.h"

#include <atomic>
#include <cstdint>
#include <vector>

namespace ss {

struct ContactSet {
  /// Candidates of one pair type form one contiguous batch: one kernel lookup per batch.
  struct Batch {
    std::uint8_t kind_a = 0, kind_b = 0;  ///< element kinds (b: wall kind for wall sets)
    std::size_t begin = 0, end = 0;
  };
  std::vector<std::uint32_t> a, b;   ///< element a; element b or wall index
  std::vector<ContactGeom> geom;     ///< this step's geometry
  std::vector<std::uint8_t> touching;
  std::vector<Vec3> force;           ///< force on A at geom.point, world
  std::vector<Vec3> couple;          ///< extra couple on A (-couple on B); only with rolling
  std::vector<double> hist;          ///< history, `stride` doubles per candidate
  /// 1 while a candidate may hold a force, couple or history that is not zero (set by the law
  /// when it touches, cleared with them): the law reads one byte, not the rows, of the many
  /// candidates that stay apart. Sets without it (tests) have every row checked instead.
  std::vector<std::uint8_t> live;
  /// 1 for a candidate the contact pass skips: both sides asleep (solver/sleep.h), its force,
  /// history, geometry and touching flag kept as they were (merge_candidates carries them).
  /// Empty (nothing skipped) unless some body sleeps; marked again after every rebuild.
  std::vector<std::uint8_t> frozen;
  int stride = 0;
  /// State kept by narrow-phase kernels between steps (e.g. a warm start for an iterative
  /// contact solve), `kernel_stride` doubles per candidate; carried across rebuilds like `hist`.
  /// 0 when no kernel of the scene needs any.
  std::vector<double> kernel_state;
  int kernel_stride = 0;
  /// The arrays a rebuild's merge reads the old rows from (merge_candidates): the last rebuild's
  /// rows, kept with their capacity so that the next rebuild reuses both buffers instead of
  /// allocating fresh ones (a fresh buffer of some megabytes is faulted in page by page, which at
  /// 20 doubles a row cost more than the merge). Their contents mean nothing between rebuilds.
  std::vector<double> spare_hist, spare_kernel_state;
  std::vector<Vec3> spare_couple;
  bool has_couple = false;
  std::vector<Batch> batches;
  /// Per-body gather lists (CSR): entries of body i in [offset[i], offset[i+1]); an entry
  /// e >= 0 is candidate e seen from A, e < 0 is candidate -e-1 seen from B.
  std::vector<std::uint32_t> gather_offset;
  std::vector<std::int32_t> gather_entry;
  /// Changes whenever the rows are made anew (resize): what is planned from the rows (the body
  /// pass's partition) knows when it is stale. Unique across all sets of the process.
  std::uint64_t version = 0;

  std::size_t size() const { return a.size(); }
  std::size_t touching_count() const {
    std::size_t n = 0;
    for (auto t : touching) n += t;
    return n;
  }
  /// Resizes the per-candidate arrays to n (history zero-filled). An array that must grow gets a
  /// quarter more room than asked: while a pile fills, every rebuild has a few more rows than the
  /// last, and each would otherwise take a fresh buffer (faulted in page by page).
  void resize(std::size_t n) {
    version = next_version();
    const std::size_t st = static_cast<std::size_t>(stride), ks = static_cast<std::size_t>(kernel_stride);
    room(geom, n);  // (a and b come in whole from the broad phase's lists)
    room(touching, n);
    room(force, n);
    room(live, n);
    room(hist, n * st);
    room(kernel_state, n * ks);
    a.resize(n);
    b.resize(n);
    geom.resize(n);
    touching.assign(n, 0);
    force.assign(n, Vec3::Zero());
    if (has_couple) {
      room(couple, n);
      couple.assign(n, Vec3::Zero());
    }
    hist.assign(n * st, 0.0);
    live.assign(n, 1);  // history may be carried in: checked once on the next step
    kernel_state.assign(n * ks, 0.0);
    frozen.clear();
  }
  template <class V>
  static void room(V& v, std::size_t n) {
    if (n > v.capacity()) v.reserve(n + n / 4);
  }
  static std::uint64_t next_version() {
    static std::atomic<std::uint64_t> counter{0};
    return ++counter;
  }
};

}  // namespace ss
