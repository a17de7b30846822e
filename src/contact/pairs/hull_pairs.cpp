// Batch kernels of the hull element: hull-hull, sphere-hull (canonical order: a = the sphere
// element, b = the hull) and hull against each wall kind. Hull-hull and hull-wall candidates are
// kHullSlots rows each (sub-contact slots, slots.h: a manifold's corners keep their springs);
// sphere-hull has one contact and one row.
#include "contact/pair_table.h"
#include "contact/pairs/hull_contact.h"
#include "contact/pairs/slots.h"

#include <atomic>

namespace ss {

namespace {

constexpr int K = pairs::kHullSlots;

std::atomic<std::uint64_t> g_warm{0}, g_tests{0}, g_manifolds{0}, g_mpr{0}, g_dropped{0}, g_several{0}, g_rim{0}, g_rim_faces{0};

void add(const pairs::HullStats& s) {
  g_tests.fetch_add(s.tests, std::memory_order_relaxed);
  g_warm.fetch_add(s.warm_hits, std::memory_order_relaxed);
  g_manifolds.fetch_add(s.manifolds, std::memory_order_relaxed);
  g_mpr.fetch_add(s.mpr_fallbacks, std::memory_order_relaxed);
  g_dropped.fetch_add(s.dropped, std::memory_order_relaxed);
  g_several.fetch_add(s.several_features, std::memory_order_relaxed);
  g_rim.fetch_add(s.rim_edges, std::memory_order_relaxed);
  g_rim_faces.fetch_add(s.rim_faces, std::memory_order_relaxed);
}

const HullGeometry& geometry_of(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  return in.templates[in.body_tmpl[body]].geometry.as<HullGeometry>();
}

pairs::PosedHull posed(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  return pairs::posed_hull(geometry_of(in, elem), in.body_x[body],
                           in.body_R[body]);
}

/// The warm feature pair, kept in doubles [off, off + 4) of a row's kernel state: a flag and the
/// pair (kind, i, j).
pairs::FeaturePair load_warm(const double* st) {
  pairs::FeaturePair f;
  if (st[0] > 0) f = {static_cast<int>(st[1]), static_cast<int>(st[2]), static_cast<int>(st[3])};
  return f;
}
void store_warm(double* st, const pairs::FeaturePair& f) {
  st[0] = f.kind >= 0 ? 1.0 : 0.0;
  st[1] = f.kind;
  st[2] = f.i;
  st[3] = f.j;
}

/// Kernel state of a hull-hull row: the slot's (point, flag), then, in the pair's first row, the
/// warm feature pair.
constexpr int kPairState = pairs::kSlotState + 4;

/// How far a corner's contact point may move in a step and keep its slot.
double slot_radius(double ra, double rb) { return 0.5 * std::min(ra, rb); }

void batch_hull_hull(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  pairs::check_slot_batch<K>(s, begin, end, "hull");
  pairs::HullStats total;
  for (std::size_t i = begin; i < end; i += K) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    const double rs = in.elem_radius[a] + in.elem_radius[b];
    double* ws = &s.kernel_state[i * static_cast<std::size_t>(s.kernel_stride) + pairs::kSlotState];
    if ((in.elem_pos[a] - in.elem_pos[b]).squaredNorm() >= rs * rs) {
      pairs::clear_slot_rows<K>(s, i);
      ws[0] = 0;
      continue;
    }
    const pairs::PosedHull A = posed(in, a), B = posed(in, b);
    pairs::HullContacts hc;
    pairs::FeaturePair warm = load_warm(ws);
    pairs::hull_hull(A, B, hc, total, &warm);
    store_warm(ws, warm);
    pairs::assign_slots<K>(hc.c, hc.n, s, i, A.x, A.R, slot_radius(A.r, B.r));
  }
  add(total);
}

void batch_sphere_hull(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  pairs::HullStats total;
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    const double rs = in.elem_radius[a] + in.elem_radius[b];
    double* ws = &s.kernel_state[i * static_cast<std::size_t>(s.kernel_stride)];
    if ((in.elem_pos[a] - in.elem_pos[b]).squaredNorm() >= rs * rs) {
      s.touching[i] = 0;
      ws[0] = 0;
      continue;
    }
    const pairs::PosedHull A = pairs::posed_sphere(in.elem_pos[a], in.elem_radius[a]);
    const pairs::PosedHull B = posed(in, b);
    pairs::HullContacts hc;
    pairs::FeaturePair warm = load_warm(ws);
    s.touching[i] = pairs::hull_hull(A, B, hc, total, &warm);
    store_warm(ws, warm);
    if (s.touching[i]) s.geom[i] = hc.c[0];
  }
  add(total);
}

void batch_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  pairs::check_slot_batch<K>(s, begin, end, "hull-wall");
  pairs::HullStats total;
  for (std::size_t i = begin; i < end; i += K) {
    const std::uint32_t a = s.a[i];
    const Wall& w = in.walls[s.b[i]];
    if (!wall_within(w, in.elem_pos[a], in.elem_radius[a])) {
      pairs::clear_slot_rows<K>(s, i);
      continue;
    }
    const pairs::PosedHull A = posed(in, a);
    pairs::HullContacts hc;
    pairs::hull_wall(A, w, hc, total);
    pairs::assign_slots<K>(hc.c, hc.n, s, i, A.x, A.R, slot_radius(A.r, A.r));
  }
  add(total);
}

}  // namespace

}  // namespace ss

namespace ss {

pairs::HullStats hull_counters() {
  pairs::HullStats s;
  s.tests = g_tests.load();
  s.warm_hits = g_warm.load();
  s.manifolds = g_manifolds.load();
  s.mpr_fallbacks = g_mpr.load();
  s.dropped = g_dropped.load();
  s.several_features = g_several.load();
  s.rim_edges = g_rim.load();
  s.rim_faces = g_rim_faces.load();
  return s;
}

void reset_hull_counters() {
  g_tests = 0;
  g_warm = 0;
  g_manifolds = 0;
  g_mpr = 0;
  g_dropped = 0;
  g_several = 0;
  g_rim = 0;
  g_rim_faces = 0;
}

void register_hull_pairs(PairTable& t) {
  t.add_element_kind(kElemHull, "hull");
  t.pp[kElemHull][kElemHull] = &batch_hull_hull;
  t.pp_name[kElemHull][kElemHull] = "hull-hull";
  t.pp_slots[kElemHull][kElemHull] = K;
  t.pp_state[kElemHull][kElemHull] = kPairState;
  t.pp_chunk[kElemHull][kElemHull] = 16 * K;
  t.pp[kElemSphere][kElemHull] = &batch_sphere_hull;
  t.pp_name[kElemSphere][kElemHull] = "sphere-hull";
  t.pp_state[kElemSphere][kElemHull] = 4;  // the warm feature pair
  t.pp_chunk[kElemSphere][kElemHull] = 64;
  for (int wk = 0; wk < kNumWallKinds; ++wk) {
    t.pw[kElemHull][wk] = &batch_wall;
    t.pw_slots[kElemHull][wk] = K;
    t.pw_state[kElemHull][wk] = pairs::kSlotState;
    t.pw_chunk[kElemHull][wk] = 16 * K;
  }
  t.pw_name[kElemHull][kWallPanel] = "hull-panel";
  t.pw_name[kElemHull][kWallDisk] = "hull-disk";
  t.pw_name[kElemHull][kWallCylinder] = "hull-cylinder";
  t.pw_name[kElemHull][kWallMesh] = "hull-mesh";
  KernelCounters c;
  c.family = "hull";
  c.names = {"tests", "warm_hits", "manifolds", "several_features", "mpr_fallbacks", "dropped", "rim_edges", "rim_faces"};
  // mpr_fallbacks: cores intersecting (an overlap beyond the rounding) or a band of several
  // features; dropped: corners on a wall beyond the slots. Both worth a look when not 0.
  c.warn_if_nonzero = {false, false, false, false, true, true, false, false};
  c.read = [] {
    const pairs::HullStats s = hull_counters();
    return std::vector<std::uint64_t>{s.tests, s.warm_hits, s.manifolds, s.several_features, s.mpr_fallbacks, s.dropped, s.rim_edges, s.rim_faces};
  };
  c.reset = &reset_hull_counters;
  t.counters.push_back(c);
}

}  // namespace ss
