// The pair table: one batch kernel per (element kind, element kind) and per (element kind, wall
// kind). Kinds register their own cells (src/contact/register_all.cpp); an empty cell is a pair
// that cannot collide and is refused when a scene needs it. Kernels see the canonical order
// kind_a <= kind_b; the broad phase flips pairs once when it makes them.
#pragma once

#include "contact/contact_set.h"
#include "contact/wall.h"
#include "shapes/shape.h"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace ss {

/// What narrow-phase kernels may read.
struct NarrowInput {
  const Vec3* elem_pos = nullptr;
  const double* elem_radius = nullptr;
  const std::uint32_t* elem_body = nullptr;
  const Vec3* body_x = nullptr;
  const Quat* body_q = nullptr;
  /// body_q's rotation matrices (BodyArrays::R: NaN for a body that is one sphere at its centre).
  const Mat3* body_R = nullptr;
  const std::uint16_t* body_tmpl = nullptr;
  const ShapeTemplate* templates = nullptr;
  const Wall* walls = nullptr;
};

/// Computes geom/touching for candidates [begin, end) of a set. Serial: the solver runs ranges of
/// a batch on its threads (a range of a K-slot cell is made of whole K-row pairs).
using BatchKernel = void (*)(const NarrowInput& in, ContactSet& s, std::size_t begin,
                             std::size_t end);

/// Process-wide counters a kernel family keeps (e.g. an iterative solver's fallbacks), read into
/// every result file as `<family>_<name>` and reported as a warning when a flagged one is not 0.
struct KernelCounters {
  const char* family = "";
  std::vector<std::string> names;
  std::vector<bool> warn_if_nonzero;
  std::vector<std::uint64_t> (*read)() = nullptr;
  void (*reset)() = nullptr;
};

struct PairTable {
  BatchKernel pp[kMaxElemKinds][kMaxElemKinds] = {};
  BatchKernel pw[kMaxElemKinds][kNumWallKinds] = {};
  const char* pp_name[kMaxElemKinds][kMaxElemKinds] = {};
  const char* pw_name[kMaxElemKinds][kNumWallKinds] = {};
  const char* elem_name[kMaxElemKinds] = {};
  /// Doubles of kernel state per candidate a cell needs between steps (ContactSet::kernel_state).
  int pp_state[kMaxElemKinds][kMaxElemKinds] = {};
  int pw_state[kMaxElemKinds][kNumWallKinds] = {};
  /// Sub-contact slots per candidate pair (0: 1). A cell with K > 1 gets every candidate pair as
  /// K consecutive rows with the same (a, b); its kernel fills up to K contacts of the pair, one
  /// per row, and each row keeps its own law history, force and gather entries.
  int pp_slots[kMaxElemKinds][kMaxElemKinds] = {};
  int pw_slots[kMaxElemKinds][kNumWallKinds] = {};
  int pp_slot_count(int a, int b) const { return pp_slots[a][b] > 0 ? pp_slots[a][b] : 1; }
  int pw_slot_count(int a, int w) const { return pw_slots[a][w] > 0 ? pw_slots[a][w] : 1; }
  /// Rows per unit of parallel work (0: kDefaultChunkRows), a multiple of the cell's slot count:
  /// the solver hands a batch to its threads in chunks of this many rows, each chunk through the
  /// kernel and then the law, so a chunk should cost some tens of microseconds.
  int pp_chunk[kMaxElemKinds][kMaxElemKinds] = {};
  int pw_chunk[kMaxElemKinds][kNumWallKinds] = {};
  static constexpr int kDefaultChunkRows = 512;
  int pp_chunk_rows(int a, int b) const { return pp_chunk[a][b] > 0 ? pp_chunk[a][b] : kDefaultChunkRows; }
  int pw_chunk_rows(int a, int w) const { return pw_chunk[a][w] > 0 ? pw_chunk[a][w] : kDefaultChunkRows; }
  /// Counter families registered by element kinds.
  std::vector<KernelCounters> counters;
  /// Claims row/column k for an element kind (its kernels' registration calls it first); a value
  /// another kind already holds, or one beyond the table, is a std::logic_error.
  void add_element_kind(ElemKind k, const char* name);
};

/// Resets every registered kernel counter.
void reset_kernel_counters();
/// (name, value) of every registered kernel counter, names as `<family>_<name>`; `warnings` gets a
/// line for each flagged counter that is not zero.
std::vector<std::pair<std::string, std::int64_t>> read_kernel_counters(std::string* warnings = nullptr);

/// The filled table (built once, thread-safe).
const PairTable& pair_table();

/// Name of a wall kind.
const char* wall_kind_name(WallKind k);

}  // namespace ss
