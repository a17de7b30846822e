// Broad phase: a uniform cell grid over element bounding spheres with a Verlet skin. Candidate
// lists (element pairs and element-wall pairs) are rebuilt only when some element has moved more
// than its allowance since the last build (half the skin, or more for a loose element: below), or
// an element plus a wall more than the skin; history is carried over from the old lists by a
// merge of the sorted keys.
//
// A loose element (no candidate pair at the build: a particle in flight, one falling off the
// device) may move (s + m) / 2 instead of s / 2, s the skin and m >= 0 its clearance: the smallest
// gap (distance less both radii, the other's taken as the largest, and the skin) to an element of
// another body, searched two cells out and bounded by the grid beyond, and to the walls it is not
// a candidate of. Only the loose elements at least as fast as every element with a pair, and at
// most the 512 fastest of them, are given theirs (any choice is safe; this keeps the search cheap
// while a hopper fills and nearly every element is loose). A pair missing from the list then stays
// apart: two elements moved at most s / 2 + (s + m) / 2 <= s + m, and m is at most the pair's
// gap. Which candidates exist does not change a result (the kernels see
// each touching pair either way, and the gather sums in key order), only how often the lists are
// rebuilt: fewer rebuilds while particles fall off the device.
#pragma once

#include "solver/world.h"

#include <cstdint>
#include <vector>

namespace ss {

class BroadPhase {
 public:
  explicit BroadPhase(double skin = 0) : skin_(skin) {}
  double skin() const { return skin_; }
  /// True when the candidate lists no longer cover every possible contact. Uses the element
  /// displacement noted by the integrator (note_displacement) when it is current, else measures.
  bool needs_rebuild(const World& w) const;
  /// The largest of |x_e - ref_e|^2 / allowance_e^2 over live elements (elem_inv_allow2), measured
  /// by the integrator's pass over the bodies, valid while w.pose_epoch stays `epoch`.
  void note_displacement(double max_ratio2, std::uint64_t epoch) {
    ratio2_ = max_ratio2;
    disp_epoch_ = epoch;
    disp_valid_ = max_ratio2 >= 0;
  }
  /// Rebuilds both candidate lists of w, keeping history of persisting candidates.
  void rebuild(World& w);
  std::int64_t rebuilds() const { return rebuilds_; }
  /// Forces a rebuild at the next check (bodies added or removed).
  void invalidate() {
    valid_ = false;
    disp_valid_ = false;
  }
  /// Reference positions (a checkpoint keeps them, and the wall references).
  const std::vector<Vec3>& elem_ref() const { return elem_ref_; }
  /// 1 / allowance^2 per element (4 / s^2, or less for a loose element; 0 for a dead one).
  const std::vector<double>& elem_inv_allow2() const { return elem_inv_allow2_; }
  /// Loose elements at the last build (those given more than half the skin).
  std::size_t loose() const { return n_loose_; }
  /// Off: every element gets half the skin (the plain Verlet rule), from the next build on. For
  /// tests that compare the two; on by default.
  void set_clearance(bool on) { clearance_ = on; }
  const std::vector<Vec3>& wall_ref() const { return wall_ref_; }
  /// (Every element is given half the skin again: rebuilds may come sooner than in the run that
  /// wrote the checkpoint, which changes no result.)
  void restore(std::vector<Vec3> elem_ref, std::vector<Vec3> wall_ref, std::int64_t rebuilds);

 private:
  void build_pairs(World& w, std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb);
  void build_walls(World& w, std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb);
  /// Allowances from the grid of the last build_pairs (loose_ marks the elements with no pair)
  /// and the walls.
  void set_allowances(const World& w);
  double skin_;
  bool valid_ = false;
  bool disp_valid_ = false;
  double ratio2_ = 0;
  std::uint64_t disp_epoch_ = 0;
  std::int64_t rebuilds_ = 0;
  std::vector<Vec3> elem_ref_, wall_ref_;
  std::vector<double> elem_inv_allow2_;
  std::size_t n_loose_ = 0;
  bool clearance_ = true;
  std::vector<std::uint8_t> loose_;  ///< per element, from build_pairs
  double grid_h_ = 0, grid_rmax_ = 0;  ///< the last build_pairs' cell size and largest radius
  long grid_n_[3] = {0, 0, 0};          ///< its cells per axis (0: no grid, fewer than 2 live)
  std::vector<std::uint32_t> cell_start_, cell_elems_, elem_cell_;
  std::vector<double> packed_x_, packed_y_, packed_z_, packed_r_;  ///< elements in cell order
  std::vector<std::uint32_t> packed_body_;
};

/// Repeats each candidate pair of a category with K sub-contact slots (PairTable::pp_slots,
/// pw_slots) as K consecutive rows with the same (a, b). Applied to fresh lists before
/// merge_candidates (never to a list that is already expanded, e.g. a checkpoint's).
void expand_slots(std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb,
                  const std::vector<std::uint8_t>& kind_a, const std::vector<std::uint8_t>& kind_b,
                  bool wall_set);

/// Carries history from the old candidate arrays into a set whose (a, b) were just replaced (and,
/// for a frozen row, its frozen flag, touching flag, force and geometry), then rebuilds batches
/// and gather lists. `key_kind_b` gives the b-kind of a candidate (element kind
/// or wall kind). Exposed for tests.
void merge_candidates(ContactSet& s, std::vector<std::uint32_t>&& na, std::vector<std::uint32_t>&& nb,
                      const std::vector<std::uint8_t>& kind_a, const std::vector<std::uint8_t>& kind_b,
                      const std::vector<std::uint32_t>& elem_body, std::size_t n_bodies, bool wall_set);

}  // namespace ss
