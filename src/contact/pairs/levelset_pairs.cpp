// Batch kernels of the level-set element: levelset-levelset, sphere-levelset (canonical order:
// a = the sphere element, b = the level set) and levelset against each wall kind. No kernel
// state: the contact is recomputed from the nodes each step (levelset_contact.h).
#include "contact/pair_table.h"
#include "contact/pairs/levelset_contact.h"

#include <atomic>

namespace ss {

namespace {

std::atomic<std::uint64_t> g_contacts{0}, g_samples{0}, g_band{0}, g_fallbacks{0};

void add(const pairs::LevelSetStats& s) {
  g_contacts.fetch_add(s.contacts, std::memory_order_relaxed);
  g_samples.fetch_add(s.node_samples, std::memory_order_relaxed);
  g_band.fetch_add(s.band_limited, std::memory_order_relaxed);
  g_fallbacks.fetch_add(s.sphere_fallbacks, std::memory_order_relaxed);
}

pairs::PosedLevelSet posed(const NarrowInput& in, std::uint32_t elem) {
  const std::uint32_t body = in.elem_body[elem];
  const auto* g =
      static_cast<const LevelSetGeometry*>(in.templates[in.body_tmpl[body]].geometry.get());
  return pairs::posed_levelset(*g, in.body_x[body], in.body_q[body].toRotationMatrix());
}

template <bool kSphereA>
void batch_pair(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const auto b0 = static_cast<std::ptrdiff_t>(begin), b1 = static_cast<std::ptrdiff_t>(end);
  std::uint64_t nc = 0, ns = 0, nb = 0, nf = 0;
#pragma omp parallel for schedule(dynamic, 32) if (b1 - b0 > 128) reduction(+ : nc, ns, nb, nf)
  for (std::ptrdiff_t i = b0; i < b1; ++i) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    // Bounding-sphere rejection before any pose is built.
    const double rs = in.elem_radius[a] + in.elem_radius[b];
    if ((in.elem_pos[a] - in.elem_pos[b]).squaredNorm() >= rs * rs) {
      s.touching[i] = 0;
      continue;
    }
    pairs::LevelSetStats st;
    const pairs::PosedLevelSet B = posed(in, b);
    if constexpr (kSphereA)
      s.touching[i] = pairs::sphere_levelset(in.elem_pos[a], in.elem_radius[a], B, s.geom[i], st);
    else
      s.touching[i] = pairs::levelset_levelset(posed(in, a), B, s.geom[i], st);
    nc += st.contacts;
    ns += st.node_samples;
    nb += st.band_limited;
    nf += st.sphere_fallbacks;
  }
  add({nc, ns, nb, nf});
}

void batch_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const auto b0 = static_cast<std::ptrdiff_t>(begin), b1 = static_cast<std::ptrdiff_t>(end);
  std::uint64_t nc = 0, ns = 0, nb = 0, nf = 0;
#pragma omp parallel for schedule(dynamic, 32) if (b1 - b0 > 128) reduction(+ : nc, ns, nb, nf)
  for (std::ptrdiff_t i = b0; i < b1; ++i) {
    const std::uint32_t a = s.a[i];
    const Wall& w = in.walls[s.b[i]];
    if (wall_distance(w, in.elem_pos[a]) >= in.elem_radius[a]) {
      s.touching[i] = 0;
      continue;
    }
    pairs::LevelSetStats st;
    s.touching[i] = pairs::levelset_wall(posed(in, a), w, s.geom[i], st);
    nc += st.contacts;
    ns += st.node_samples;
    nb += st.band_limited;
    nf += st.sphere_fallbacks;
  }
  add({nc, ns, nb, nf});
}

}  // namespace

pairs::LevelSetStats levelset_counters() {
  return {g_contacts.load(), g_samples.load(), g_band.load(), g_fallbacks.load()};
}

void reset_levelset_counters() {
  g_contacts = 0;
  g_samples = 0;
  g_band = 0;
  g_fallbacks = 0;
}

void register_levelset_pairs(PairTable& t) {
  t.elem_name[kElemLevelSet] = "levelset";
  t.pp[kElemLevelSet][kElemLevelSet] = &batch_pair<false>;
  t.pp_name[kElemLevelSet][kElemLevelSet] = "levelset-levelset";
  t.pp[kElemSphere][kElemLevelSet] = &batch_pair<true>;
  t.pp_name[kElemSphere][kElemLevelSet] = "sphere-levelset";
  for (int wk = 0; wk < kNumWallKinds; ++wk) t.pw[kElemLevelSet][wk] = &batch_wall;
  t.pw_name[kElemLevelSet][kWallPanel] = "levelset-panel";
  t.pw_name[kElemLevelSet][kWallDisk] = "levelset-disk";
  t.pw_name[kElemLevelSet][kWallCylinder] = "levelset-cylinder";
  KernelCounters c;
  c.family = "levelset";
  c.names = {"contacts", "node_samples", "band_limited", "sphere_fallbacks"};
  // band_limited: an overlap deeper than the stored band (depth clamped): increase
  // shape.levelset.band_width.
  c.warn_if_nonzero = {false, false, true, false};
  c.read = [] {
    const pairs::LevelSetStats s = levelset_counters();
    return std::vector<std::uint64_t>{s.contacts, s.node_samples, s.band_limited, s.sphere_fallbacks};
  };
  c.reset = &reset_levelset_counters;
  t.counters.push_back(c);
}

}  // namespace ss
