// Batch kernels of the level-set element: levelset-levelset, sphere-levelset (canonical order:
// a = the sphere element, b = the level set) and levelset against each wall kind.
//
// Sub-contact slots: every candidate pair of these cells is kLevelSetSlots consecutive rows of
// the candidate list (PairTable::pp_slots / pw_slots, expanded by the broad phase), and a kernel
// walks its batch one pair (kLevelSetSlots rows) at a time. The pair's patches
// (levelset_contact.h) are put into its rows so that a patch keeps its row, and with it its law
// history (tangential spring), from step to step: each row's kernel state holds the contact point
// of the previous step in the body frame of body a and a flag. Assignment, deterministic: the
// (patch, previous row) pairs whose points lie within the patch radius rho are taken nearest
// first; a patch left over takes the first row that held nothing, else the first row whose old
// patch has gone (its history is cleared: it is a new contact). Rows without a patch are not
// touching, so the law ends their history as for any contact that opens.
#include "contact/pair_table.h"
#include "contact/pairs/levelset_contact.h"
#include "core/error.h"

#include <algorithm>
#include <atomic>
#include <string>

namespace ss {

namespace {

constexpr int K = pairs::kLevelSetSlots;

std::atomic<std::uint64_t> g_contacts{0}, g_samples{0}, g_band{0}, g_fallbacks{0}, g_merges{0};

void add(const pairs::LevelSetStats& s) {
  g_contacts.fetch_add(s.contacts, std::memory_order_relaxed);
  g_samples.fetch_add(s.node_samples, std::memory_order_relaxed);
  g_band.fetch_add(s.band_limited, std::memory_order_relaxed);
  g_fallbacks.fetch_add(s.sphere_fallbacks, std::memory_order_relaxed);
  g_merges.fetch_add(s.patch_merges, std::memory_order_relaxed);
}

pairs::PosedLevelSet posed(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  const auto* g =
      static_cast<const LevelSetGeometry*>(in.templates[in.body_tmpl[body]].geometry.get());
  return pairs::posed_levelset(*g, in.body_x[body], in.body_q[body].toRotationMatrix());
}

/// Checks that [begin, end) is made of whole K-row pairs.
void check_batch(const ContactSet& s, std::size_t begin, std::size_t end) {
  if ((end - begin) % K != 0 || s.kernel_stride < pairs::kLevelSetSlotState)
    throw RuntimeError("level-set batch [" + std::to_string(begin) + ", " + std::to_string(end) +
                       ") is not made of " + std::to_string(K) +
                       "-row sub-contact pairs with slot state");
  for (std::size_t i = begin; i < end; i += K)
    if (s.a[i] != s.a[i + K - 1] || s.b[i] != s.b[i + K - 1])
      throw RuntimeError("level-set batch: a pair's sub-contact rows are not consecutive");
}

/// Marks the K rows from i0 as not touching (no contact this step).
void clear_rows(ContactSet& s, std::size_t i0) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  for (std::size_t r = i0; r < i0 + K; ++r) {
    s.touching[r] = 0;
    s.kernel_state[r * ks + 3] = 0.0;
  }
}

/// Puts the patches of the pair at rows [i0, i0 + K) into their slots (see the file comment).
/// (xa, Ra): pose of body a, whose frame holds the remembered points.
void assign_slots(const pairs::LevelSetContacts& pc, ContactSet& s, std::size_t i0, const Vec3& xa,
                  const Mat3& Ra, double rho) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  const auto hs = static_cast<std::size_t>(s.stride);
  Vec3 q[K];
  for (int p = 0; p < pc.n; ++p) q[p] = Ra.transpose() * (pc.c[p].point - xa);
  int slot_of[K], patch_in[K];
  std::fill(slot_of, slot_of + K, -1);
  std::fill(patch_in, patch_in + K, -1);
  // (distance^2, patch, slot) within rho, nearest first.
  struct Match {
    double d2;
    int p, k;
  };
  Match m[K * K];
  int nm = 0;
  for (int k = 0; k < K; ++k) {
    const double* st = &s.kernel_state[(i0 + k) * ks];
    if (st[3] == 0.0) continue;
    const Vec3 prev(st[0], st[1], st[2]);
    for (int p = 0; p < pc.n; ++p) {
      const double d2 = (q[p] - prev).squaredNorm();
      if (d2 < rho * rho) m[nm++] = {d2, p, k};
    }
  }
  std::sort(m, m + nm, [](const Match& x, const Match& y) {
    if (x.d2 != y.d2) return x.d2 < y.d2;
    if (x.p != y.p) return x.p < y.p;
    return x.k < y.k;
  });
  for (int t = 0; t < nm; ++t)
    if (slot_of[m[t].p] < 0 && patch_in[m[t].k] < 0) {
      slot_of[m[t].p] = m[t].k;
      patch_in[m[t].k] = m[t].p;
    }
  for (int p = 0; p < pc.n; ++p) {
    if (slot_of[p] >= 0) continue;
    int k = -1;
    for (int j = 0; j < K && k < 0; ++j)
      if (patch_in[j] < 0 && s.kernel_state[(i0 + j) * ks + 3] == 0.0) k = j;
    if (k < 0) {
      for (int j = 0; j < K && k < 0; ++j)
        if (patch_in[j] < 0) k = j;
      // The row's old patch has gone: this is a new contact, without the old spring.
      for (std::size_t h = 0; h < hs; ++h) s.hist[(i0 + k) * hs + h] = 0.0;
    }
    slot_of[p] = k;
    patch_in[k] = p;
  }
  for (int k = 0; k < K; ++k) {
    const std::size_t r = i0 + k;
    double* st = &s.kernel_state[r * ks];
    const int p = patch_in[k];
    if (p < 0) {
      s.touching[r] = 0;
      st[3] = 0.0;
      continue;
    }
    s.touching[r] = 1;
    s.geom[r] = pc.c[p];
    st[0] = q[p].x();
    st[1] = q[p].y();
    st[2] = q[p].z();
    st[3] = 1.0;
  }
}

double patch_radius(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  return static_cast<const LevelSetGeometry*>(in.templates[in.body_tmpl[body]].geometry.get())
      ->curvature_radius;
}

template <bool kSphereA>
void batch_pair(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  check_batch(s, begin, end);
  pairs::LevelSetStats total;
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
      pairs::levelset_levelset(posed(in, a), B, pc, st);
      rho = pairs::levelset_patch_radius(patch_radius(in, a), B.g->curvature_radius);
    }
    const std::uint32_t ba = in.elem_body[a];
    assign_slots(pc, s, i, in.body_x[ba], in.body_q[ba].toRotationMatrix(), rho);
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
    if (wall_distance(w, in.elem_pos[a]) >= in.elem_radius[a]) {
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
  return {g_contacts.load(), g_samples.load(), g_band.load(), g_fallbacks.load(), g_merges.load()};
}

void reset_levelset_counters() {
  g_contacts = 0;
  g_samples = 0;
  g_band = 0;
  g_fallbacks = 0;
  g_merges = 0;
}

void register_levelset_pairs(PairTable& t) {
  t.elem_name[kElemLevelSet] = "levelset";
  t.pp[kElemLevelSet][kElemLevelSet] = &batch_pair<false>;
  t.pp_name[kElemLevelSet][kElemLevelSet] = "levelset-levelset";
  t.pp[kElemSphere][kElemLevelSet] = &batch_pair<true>;
  t.pp_name[kElemSphere][kElemLevelSet] = "sphere-levelset";
  t.pp_slots[kElemLevelSet][kElemLevelSet] = t.pp_slots[kElemSphere][kElemLevelSet] = K;
  t.pp_state[kElemLevelSet][kElemLevelSet] = t.pp_state[kElemSphere][kElemLevelSet] =
      pairs::kLevelSetSlotState;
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
  KernelCounters c;
  c.family = "levelset";
  c.names = {"contacts", "node_samples", "band_limited", "sphere_fallbacks", "patch_merges"};
  // band_limited: an overlap deeper than the stored band (depth clamped): increase
  // shape.levelset.band_width. patch_merges: more separate contacts than slots (information).
  c.warn_if_nonzero = {false, false, true, false, false};
  c.read = [] {
    const pairs::LevelSetStats s = levelset_counters();
    return std::vector<std::uint64_t>{s.contacts, s.node_samples, s.band_limited,
                                      s.sphere_fallbacks, s.patch_merges};
  };
  c.reset = &reset_levelset_counters;
  t.counters.push_back(c);
}

}  // namespace ss
