// Broad phase: a uniform cell grid over element bounding spheres with a Verlet skin. Candidate
// lists (element pairs and element-wall pairs) are rebuilt only when some element has moved more
// than half the skin (or an element plus a wall more than the skin) since the last build; history
// is carried over from the old lists by a merge of the sorted keys.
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
  /// The largest squared displacement of a live element from its reference position, measured by
  /// the integrator's pass over the bodies, valid while w.pose_epoch stays `epoch`.
  void note_displacement(double max_disp2, std::uint64_t epoch) {
    disp2_ = max_disp2;
    disp_epoch_ = epoch;
    disp_valid_ = max_disp2 >= 0;
  }
  /// Rebuilds both candidate lists of w, keeping history of persisting candidates.
  void rebuild(World& w);
  std::int64_t rebuilds() const { return rebuilds_; }
  /// Forces a rebuild at the next check (bodies added or removed).
  void invalidate() {
    valid_ = false;
    disp_valid_ = false;
  }
  /// Reference positions (checkpointing keeps them so a resumed run rebuilds at the same steps).
  const std::vector<Vec3>& elem_ref() const { return elem_ref_; }
  const std::vector<Vec3>& wall_ref() const { return wall_ref_; }
  void restore(std::vector<Vec3> elem_ref, std::vector<Vec3> wall_ref, std::int64_t rebuilds);

 private:
  void build_pairs(World& w, std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb);
  void build_walls(World& w, std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb);
  double skin_;
  bool valid_ = false;
  bool disp_valid_ = false;
  double disp2_ = 0;
  std::uint64_t disp_epoch_ = 0;
  std::int64_t rebuilds_ = 0;
  std::vector<Vec3> elem_ref_, wall_ref_;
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

/// Carries history from the old candidate arrays into a set whose (a, b) were just replaced, then
/// rebuilds batches and gather lists. `key_kind_b` gives the b-kind of a candidate (element kind
/// or wall kind). Exposed for tests.
void merge_candidates(ContactSet& s, std::vector<std::uint32_t>&& na, std::vector<std::uint32_t>&& nb,
                      const std::vector<std::uint8_t>& kind_a, const std::vector<std::uint8_t>& kind_b,
                      const std::vector<std::uint32_t>& elem_body, std::size_t n_bodies, bool wall_set);

}  // namespace ss
