// Batch kernels of the level-set element: levelset-levelset, sphere-levelset (canonical order:
// a = the sphere element, b = the level set) and levelset against each wall kind.
//
// Sub-contact slots: every candidate pair of these cells is kLevelSetSlots consecutive rows of
// the candidate list (PairTable::pp_slots / pw_slots, expanded by the broad phase), and a kernel
// walks its batch one pair (kLevelSetSlots rows) at a time; the pair's patches
// (levelset_contact.h) keep their rows from step to step (slots.h, within the patch radius rho).
#include "contact/pair_table.h"
#include "contact/pairs/levelset_contact.h"
#include "contact/pairs/slots.h"
#include "core/error.h"

#include <algorithm>
#include <atomic>
#include <string>

namespace ss {

namespace {

constexpr int K = pairs::kLevelSetSlots;

std::atomic<std::uint64_t> g_contacts{0}, g_samples{0}, g_band{0}, g_fallbacks{0}, g_merges{0}, g_lists{0};

void add(const pairs::LevelSetStats& s) {
  g_contacts.fetch_add(s.contacts, std::memory_order_relaxed);
  g_samples.fetch_add(s.node_samples, std::memory_order_relaxed);
  g_band.fetch_add(s.band_limited, std::memory_order_relaxed);
  g_fallbacks.fetch_add(s.sphere_fallbacks, std::memory_order_relaxed);
  g_merges.fetch_add(s.patch_merges, std::memory_order_relaxed);
  g_lists.fetch_add(s.list_builds, std::memory_order_relaxed);
}

pairs::PosedLevelSet posed(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  const auto* g =
      &in.templates[in.body_tmpl[body]].geometry.as<LevelSetGeometry>();
  return pairs::posed_levelset(*g, in.body_x[body], in.body_R[body]);
}

void check_batch(const ContactSet& s, std::size_t begin, std::size_t end) {
  pairs::check_slot_batch<K>(s, begin, end, "level-set");
}

void clear_rows(ContactSet& s, std::size_t i0) { pairs::clear_slot_rows<K>(s, i0); }

void assign_slots(const pairs::LevelSetContacts& pc, ContactSet& s, std::size_t i0, const Vec3& xa,
                  const Mat3& Ra, double rho) {
  pairs::assign_slots<K>(pc.c, pc.n, s, i0, xa, Ra, rho);
}

double patch_radius(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  return in.templates[in.body_tmpl[body]].geometry.as<LevelSetGeometry>().curvature_radius;
}

template <bool kSphereA>
void batch_pair(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  check_batch(s, begin, end);
  pairs::LevelSetStats total;
  // The pair's node lists live in its rows' kernel state after the slot state.
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  const bool keep = !kSphereA && ks >= pairs::kLevelSetSlotState + pairs::kLevelSetListState;
  for (std::size_t i = begin; i < end; i += K) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    // Bounding-sphere rejection before any pose is built.
    const double rs = in.elem_radius[a] + in.elem_radius[b];
    if ((in.elem_pos[a] - in.elem_pos[b]).squaredNorm() >= rs * rs) {
      clear_rows(s, i);
      continue;
    }
    pairs::LevelSetStats st;
    pairs::LevelSetContacts pc;
    const pairs::PosedLevelSet B = posed(in, b);
    double rho;
    if constexpr (kSphereA) {
      pairs::sphere_levelset(in.elem_pos[a], in.elem_radius[a], B, pc, st);
      rho = pairs::levelset_patch_radius(in.elem_radius[a], B.g->curvature_radius);
    } else {
      pairs::LevelSetLists lists;
      if (keep)
        for (int k = 0; k < K; ++k)
          lists.row[k] = &s.kernel_state[(i + static_cast<std::size_t>(k)) * ks + pairs::kLevelSetSlotState];
      pairs::levelset_levelset(posed(in, a), B, pc, st, keep ? &lists : nullptr);
      rho = pairs::levelset_patch_radius(patch_radius(in, a), B.g->curvature_radius);
    }
    const std::uint32_t ba = in.elem_body[a];
    // The slots live in a's body frame. A sphere's body may keep no rotation matrix (a lone
    // sphere: BodyArrays::R is NaN), so its frame is made here.
    if constexpr (kSphereA)
      assign_slots(pc, s, i, in.body_x[ba], in.body_q[ba].toRotationMatrix(), rho);
    else
      assign_slots(pc, s, i, in.body_x[ba], in.body_R[ba], rho);
    total += st;
  }
  add(total);
}

void batch_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  check_batch(s, begin, end);
  pairs::LevelSetStats total;
  for (std::size_t i = begin; i < end; i += K) {
    const std::uint32_t a = s.a[i];
    const Wall& w = in.walls[s.b[i]];
    if (!wall_within(w, in.elem_pos[a], in.elem_radius[a])) {
      clear_rows(s, i);
      continue;
    }
    pairs::LevelSetStats st;
    pairs::LevelSetContacts pc;
    const pairs::PosedLevelSet A = posed(in, a);
    pairs::levelset_wall(A, w, pc, st);
    const double rc = A.g->curvature_radius;
    assign_slots(pc, s, i, A.x, A.R, pairs::levelset_patch_radius(rc, rc));
    total += st;
  }
  add(total);
}

}  // namespace

pairs::LevelSetStats levelset_counters() {
  return {g_contacts.load(), g_samples.load(), g_band.load(), g_fallbacks.load(), g_merges.load(), g_lists.load()};
}

void reset_levelset_counters() {
  g_contacts = 0;
  g_samples = 0;
  g_band = 0;
  g_fallbacks = 0;
  g_merges = 0;
  g_lists = 0;
}

void register_levelset_pairs(PairTable& t) {
  t.add_element_kind(kElemLevelSet, "levelset");
  t.pp[kElemLevelSet][kElemLevelSet] = &batch_pair<false>;
  t.pp_name[kElemLevelSet][kElemLevelSet] = "levelset-levelset";
  t.pp[kElemSphere][kElemLevelSet] = &batch_pair<true>;
  t.pp_name[kElemSphere][kElemLevelSet] = "sphere-levelset";
  t.pp_slots[kElemLevelSet][kElemLevelSet] = t.pp_slots[kElemSphere][kElemLevelSet] = K;
  t.pp_state[kElemLevelSet][kElemLevelSet] = pairs::kLevelSetSlotState + pairs::kLevelSetListState;
  t.pp_state[kElemSphere][kElemLevelSet] = pairs::kLevelSetSlotState;
  // A few microseconds per pair: 8 pairs (8 K rows) per unit of parallel work.
  t.pp_chunk[kElemLevelSet][kElemLevelSet] = t.pp_chunk[kElemSphere][kElemLevelSet] = 8 * K;
  for (int wk = 0; wk < kNumWallKinds; ++wk) {
    t.pw[kElemLevelSet][wk] = &batch_wall;
    t.pw_chunk[kElemLevelSet][wk] = 8 * K;
    t.pw_slots[kElemLevelSet][wk] = K;
    t.pw_state[kElemLevelSet][wk] = pairs::kLevelSetSlotState;
  }
  t.pw_name[kElemLevelSet][kWallPanel] = "levelset-panel";
  t.pw_name[kElemLevelSet][kWallDisk] = "levelset-disk";
  t.pw_name[kElemLevelSet][kWallCylinder] = "levelset-cylinder";
  t.pw_name[kElemLevelSet][kWallMesh] = "levelset-mesh";
  KernelCounters c;
  c.family = "levelset";
  c.names = {"contacts", "node_samples", "band_limited", "sphere_fallbacks", "patch_merges", "list_builds"};
  // band_limited: an overlap deeper than the stored band (depth clamped): increase
  // shape.levelset.band_width. patch_merges: more separate contacts than slots (information).
  // list_builds: node lists made (information: how often the relative motion left the margin).
  c.warn_if_nonzero = {false, false, true, false, false, false};
  c.read = [] {
    const pairs::LevelSetStats s = levelset_counters();
    return std::vector<std::uint64_t>{s.contacts, s.node_samples, s.band_limited,
                                      s.sphere_fallbacks, s.patch_merges, s.list_builds};
  };
  c.reset = &reset_levelset_counters;
  t.counters.push_back(c);
}

}  // namespace ss
