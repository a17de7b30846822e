#include "solver/broadphase.h"

#include "contact/pair_table.h"

#include <algorithm>
#include <cmath>
#include <omp.h>

namespace ss {

namespace {

// Candidates of one category (kind_a, kind_b) contiguous, each category sorted by (a, b).
// Input is sorted by a (then b) except for flipped mixed-kind pairs; a counting sort by category
// keeps that order, and mixed categories are sorted explicitly.
void order_by_category(std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb,
                       const std::vector<std::uint8_t>& ka, const std::vector<std::uint8_t>& kb,
                       int n_kb) {
  const std::size_t n = na.size();
  if (n == 0) return;
  const int n_cat = kMaxElemKinds * n_kb;
  std::vector<std::size_t> count(static_cast<std::size_t>(n_cat) + 1, 0);
  auto cat = [&](std::size_t i) { return ka[na[i]] * n_kb + kb[nb[i]]; };
  bool single = true;
  const int c0 = cat(0);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = cat(i);
    single = single && c == c0;
    ++count[static_cast<std::size_t>(c) + 1];
  }
  if (single) return;  // one category: the input order is kept
  for (int c = 0; c < n_cat; ++c) count[static_cast<std::size_t>(c) + 1] += count[static_cast<std::size_t>(c)];
  std::vector<std::uint32_t> oa(n), ob(n);
  std::vector<std::size_t> pos(count.begin(), count.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = pos[static_cast<std::size_t>(cat(i))]++;
    oa[p] = na[i];
    ob[p] = nb[i];
  }
  na.swap(oa);
  nb.swap(ob);
}

// Runs emit(i, la, lb) for every element index i in [0, n), each thread on a contiguous range,
// and concatenates the per-thread lists in thread order: the result is ordered by i whatever the
// thread count (determinism).
template <class Emit>
void collect_by_element(std::size_t n, Emit&& emit, std::vector<std::uint32_t>& na,
                        std::vector<std::uint32_t>& nb) {
  std::vector<std::vector<std::uint32_t>> bufa, bufb;
#pragma omp parallel if (n > static_cast<std::size_t>(kOmpMinItems))
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
#pragma omp single
    {
      bufa.resize(static_cast<std::size_t>(nt));
      bufb.resize(static_cast<std::size_t>(nt));
    }
    auto& la = bufa[static_cast<std::size_t>(tid)];
    auto& lb = bufb[static_cast<std::size_t>(tid)];
    const std::size_t i0 = n * static_cast<std::size_t>(tid) / static_cast<std::size_t>(nt);
    const std::size_t i1 = n * static_cast<std::size_t>(tid + 1) / static_cast<std::size_t>(nt);
    for (std::size_t i = i0; i < i1; ++i) emit(i, la, lb);
  }
  std::size_t total = 0;
  for (auto& v : bufa) total += v.size();
  na.reserve(total);
  nb.reserve(total);
  for (std::size_t t = 0; t < bufa.size(); ++t) {
    na.insert(na.end(), bufa[t].begin(), bufa[t].end());
    nb.insert(nb.end(), bufb[t].begin(), bufb[t].end());
  }
}

}  // namespace

void expand_slots(std::vector<std::uint32_t>& na, std::vector<std::uint32_t>& nb,
                  const std::vector<std::uint8_t>& kind_a, const std::vector<std::uint8_t>& kind_b,
                  bool wall_set) {
  const PairTable& tab = pair_table();
  auto slots = [&](std::size_t i) {
    return wall_set ? tab.pw_slot_count(kind_a[na[i]], kind_b[nb[i]])
                    : tab.pp_slot_count(kind_a[na[i]], kind_b[nb[i]]);
  };
  const std::size_t n = na.size();
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i) total += static_cast<std::size_t>(slots(i));
  if (total == n) return;  // one slot everywhere: nothing to do
  std::vector<std::uint32_t> oa, ob;
  oa.reserve(total);
  ob.reserve(total);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = slots(i); k > 0; --k) {
      oa.push_back(na[i]);
      ob.push_back(nb[i]);
    }
  na.swap(oa);
  nb.swap(ob);
}

void merge_candidates(ContactSet& s, std::vector<std::uint32_t>&& na,
                      std::vector<std::uint32_t>&& nb, const std::vector<std::uint8_t>& kind_a,
                      const std::vector<std::uint8_t>& kind_b,
                      const std::vector<std::uint32_t>& elem_body, std::size_t n_bodies,
                      bool wall_set) {
  const int n_kb = wall_set ? static_cast<int>(kNumWallKinds) : static_cast<int>(kMaxElemKinds);
  order_by_category(na, nb, kind_a, kind_b, n_kb);
  // Mixed-kind categories may hold flipped pairs out of (a, b) order: sort each such run.
  {
    std::size_t i = 0;
    const std::size_t n = na.size();
    while (i < n) {
      std::size_t j = i;
      const auto ca = kind_a[na[i]], cb = kind_b[nb[i]];
      while (j < n && kind_a[na[j]] == ca && kind_b[nb[j]] == cb) ++j;
      if (!wall_set && ca != cb) {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> run;
        for (std::size_t k = i; k < j; ++k) run.emplace_back(na[k], nb[k]);
        std::sort(run.begin(), run.end());
        for (std::size_t k = i; k < j; ++k) std::tie(na[k], nb[k]) = run[k - i];
      }
      i = j;
    }
  }

  // History merge: both lists are ordered by (kind_a, kind_b, a, b). A pair of a K-slot category
  // is a run of K equal keys in both lists (expand_slots; the stable counting sort and the sort
  // of equal keys keep the run together), so the merge carries its slots row by row, in order.
  auto key_less = [&](std::uint32_t a1, std::uint32_t b1, std::uint32_t a2, std::uint32_t b2) {
    const int c1 = kind_a[a1] * n_kb + kind_b[b1], c2 = kind_a[a2] * n_kb + kind_b[b2];
    if (c1 != c2) return c1 < c2;
    if (a1 != a2) return a1 < a2;
    return b1 < b2;
  };
  // Frozen rows (solver/sleep.h: two sleepers, or a sleeper and a wall at rest) are not computed
  // again after the merge: they carry their touching flag, force and geometry as well.
  const bool frozen = !s.frozen.empty() && s.frozen.size() == s.a.size();
  std::vector<std::uint8_t> ofz, otc;
  std::vector<Vec3> of;
  std::vector<ContactGeom> og;
  if (frozen) {
    ofz = std::move(s.frozen);
    otc = std::move(s.touching);
    of = std::move(s.force);
    og = std::move(s.geom);
  }
  std::vector<std::uint32_t> oa = std::move(s.a), ob = std::move(s.b);
  // The old rows into the spares, the spares' buffers (capacity kept) into the set.
  std::vector<double>& oh = s.spare_hist;
  std::vector<double>& ok = s.spare_kernel_state;
  std::vector<Vec3>& oc = s.spare_couple;
  oh.swap(s.hist);
  ok.swap(s.kernel_state);
  oc.swap(s.couple);
  const std::size_t n = na.size();
  s.a = std::move(na);
  s.b = std::move(nb);
  s.resize(n);
  if (frozen) s.frozen.assign(n, 0);
  const auto st = static_cast<std::size_t>(s.stride);
  const auto kst = static_cast<std::size_t>(s.kernel_stride);
  if (st > 0 || kst > 0 || s.has_couple || frozen) {
    std::size_t i = 0, j = 0;
    while (i < oa.size() && j < n) {
      if (oa[i] == s.a[j] && ob[i] == s.b[j]) {
        for (std::size_t k = 0; k < st; ++k) s.hist[j * st + k] = oh[i * st + k];
        for (std::size_t k = 0; k < kst; ++k) s.kernel_state[j * kst + k] = ok[i * kst + k];
        if (s.has_couple && i < oc.size()) s.couple[j] = oc[i];
        if (frozen && ofz[i]) {
          s.frozen[j] = 1;
          s.touching[j] = otc[i];
          s.force[j] = of[i];
          s.geom[j] = og[i];
        }
        ++i;
        ++j;
      } else if (key_less(oa[i], ob[i], s.a[j], s.b[j])) {
        ++i;
      } else {
        ++j;
      }
    }
  }

  // Batches.
  s.batches.clear();
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    const auto ca = kind_a[s.a[i]], cb = kind_b[s.b[i]];
    while (j < n && kind_a[s.a[j]] == ca && kind_b[s.b[j]] == cb) ++j;
    s.batches.push_back({ca, cb, i, j});
    i = j;
  }

  // Gather lists per body.
  s.gather_offset.assign(n_bodies + 1, 0);
  for (std::size_t p = 0; p < n; ++p) {
    ++s.gather_offset[elem_body[s.a[p]] + 1];
    if (!wall_set) ++s.gather_offset[elem_body[s.b[p]] + 1];
  }
  for (std::size_t i = 0; i < n_bodies; ++i) s.gather_offset[i + 1] += s.gather_offset[i];
  s.gather_entry.assign(s.gather_offset[n_bodies], 0);
  std::vector<std::uint32_t> fill(s.gather_offset.begin(), s.gather_offset.end() - 1);
  for (std::size_t p = 0; p < n; ++p) {
    s.gather_entry[fill[elem_body[s.a[p]]]++] = static_cast<std::int32_t>(p);
    if (!wall_set) s.gather_entry[fill[elem_body[s.b[p]]]++] = -static_cast<std::int32_t>(p) - 1;
  }
}

bool BroadPhase::needs_rebuild(const World& w) const {
  // (elem_inv_allow2_ is set with elem_ref_, by rebuild and restore: the same size.)
  if (!valid_ || elem_ref_.size() != w.elems.size() || wall_ref_.size() != w.walls.size())
    return true;
  double ratio2 = 0;
  if (disp_valid_ && disp_epoch_ == w.pose_epoch) {
    ratio2 = ratio2_;
  } else {
    const auto n = static_cast<std::ptrdiff_t>(w.elems.size());
#pragma omp parallel for reduction(max : ratio2) schedule(static) if (n > kOmpMinItems)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      if (!w.elems.alive[i]) continue;
      ratio2 = std::max(ratio2, (w.elems.pos[i] - elem_ref_[i]).squaredNorm() * elem_inv_allow2_[i]);
    }
  }
  double wmax = 0;
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    wmax = std::max(wmax, (w.walls[k].origin - wall_ref_[k]).norm());
  // Every element moved at most rho times its allowance a_e = (s + m_e) / 2 (m_e = 0 unless
  // loose). Against a wall it is not a candidate of (gap >= m_e): rho a_e + wmax <= s + m_e
  // holds for every m_e >= 0 when wmax <= s (1 - rho / 2). With no loose element, rho = 2 emax / s
  // and this is the plain rule: 2 emax > s or emax + wmax > s.
  const double rho = std::sqrt(ratio2);
  return rho > 1.0 || wmax > skin_ * (1.0 - 0.5 * rho);
}

void BroadPhase::set_allowances(const World& w) {
  const ElementArrays& E = w.elems;
  const BodyArrays& B = w.bodies;
  const std::size_t n = E.size();
  const double s = skin_;
  const double base = 4.0 / (s * s);
  elem_inv_allow2_.assign(n, 0.0);
  n_loose_ = 0;  // counted below
  for (std::size_t i = 0; i < n; ++i)
    if (E.alive[i]) elem_inv_allow2_[i] = base;
  if (!clearance_ || grid_n_[0] == 0 || loose_.size() != n) return;
  // Which loose elements get their clearance: only those that could set the pace of rebuilds,
  // moving at least as fast as every element with a pair (a slower one reaches half the skin
  // later than the fastest of those), and of them the kMaxClearance fastest: while a hopper
  // fills, nearly every element is loose and the search below would cost more than it saves.
  // (Any choice is safe: an element left out keeps half the skin.)
  std::vector<double> body_speed(B.size(), 0.0);  // |v| + |w| L
  for (std::size_t b = 0; b < B.size(); ++b)
    if (B.alive[b]) body_speed[b] = B.v[b].norm() + B.w[b].norm() * w.templates[B.tmpl[b]].lever_arm;
  double v_bound = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (E.alive[i] && !loose_[i]) v_bound = std::max(v_bound, body_speed[E.body[i]]);
  std::vector<std::pair<double, std::uint32_t>> pick;
  for (std::size_t i = 0; i < n; ++i) {
    if (!E.alive[i] || !loose_[i]) continue;
    const double v = body_speed[E.body[i]];
    if (v >= v_bound) pick.emplace_back(v, static_cast<std::uint32_t>(i));
  }
  constexpr std::size_t kMaxClearance = 512;
  if (pick.size() > kMaxClearance) {
    std::nth_element(pick.begin(), pick.begin() + kMaxClearance, pick.end(),
                     [](const auto& p, const auto& q) { return p.first > q.first || (p.first == q.first && p.second < q.second); });
    pick.resize(kMaxClearance);
  }
  const long nx = grid_n_[0], ny = grid_n_[1], nz = grid_n_[2];
  const double h = grid_h_;
  const double* const px = packed_x_.data();
  const double* const py = packed_y_.data();
  const double* const pz = packed_z_.data();
  const std::uint32_t* const pb = packed_body_.data();
  const std::uint32_t* const cs = cell_start_.data();
  std::size_t loose = 0;
  for (const auto& [v, ie] : pick) {
    const std::size_t i = ie;
    // Clearance: elements of other bodies in the 5^3 cells about i's cell (their distance less
    // both radii, the other's taken as the largest), and any farther one at least 2 h away (i
    // lies in the middle cell).
    const Vec3& x = E.pos[i];
    const double ri = E.radius[i];
    const std::uint32_t bi = E.body[i];
    double d2 = 4.0 * h * h;
    const std::uint32_t c = elem_cell_[i];
    const long ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
    const long x0 = std::max(0L, ix - 2), x1 = std::min(nx - 1, ix + 2);
    for (long z = std::max(0L, iz - 2); z <= std::min(nz - 1, iz + 2); ++z)
      for (long y = std::max(0L, iy - 2); y <= std::min(ny - 1, iy + 2); ++y) {
        const auto row = static_cast<std::size_t>(nx * (y + ny * z));
        const std::uint32_t k0 = cs[row + static_cast<std::size_t>(x0)];
        const std::uint32_t k1 = cs[row + static_cast<std::size_t>(x1) + 1];
        for (std::uint32_t q = k0; q < k1; ++q) {
          const double dx = px[q] - x.x(), dy = py[q] - x.y(), dz = pz[q] - x.z();
          const double e2 = dx * dx + dy * dy + dz * dz;
          d2 = pb[q] != bi && e2 < d2 ? e2 : d2;
        }
      }
    double m = std::sqrt(d2) - ri - grid_rmax_ - s;
    // Walls it is not a candidate of (within ri + s it is one, and covered by the lists).
    for (const Wall& wl : w.walls) {
      if (wall_within(wl, x, ri + s)) continue;
      m = std::min(m, wall_distance(wl, x) - ri - s);
    }
    if (!(m > 0)) continue;
    const double a = 0.5 * (s + m);
    elem_inv_allow2_[i] = 1.0 / (a * a);
    ++loose;
  }
  n_loose_ = loose;
}

void BroadPhase::restore(std::vector<Vec3> elem_ref, std::vector<Vec3> wall_ref,
                         std::int64_t rebuilds) {
  elem_ref_ = std::move(elem_ref);
  wall_ref_ = std::move(wall_ref);
  rebuilds_ = rebuilds;
  elem_inv_allow2_.assign(elem_ref_.size(), 4.0 / (skin_ * skin_));
  n_loose_ = 0;
  valid_ = true;
  disp_valid_ = false;
}

void BroadPhase::build_pairs(World& w, std::vector<std::uint32_t>& na,
                             std::vector<std::uint32_t>& nb) {
  const ElementArrays& E = w.elems;
  const std::size_t n = E.size();
  na.clear();
  nb.clear();
  grid_n_[0] = grid_n_[1] = grid_n_[2] = 0;
  loose_.clear();
  // Grid over live elements.
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  double rmax = 0;
  std::size_t n_alive = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!E.alive[i]) continue;
    lo = lo.cwiseMin(E.pos[i]);
    hi = hi.cwiseMax(E.pos[i]);
    rmax = std::max(rmax, E.radius[i]);
    ++n_alive;
  }
  if (n_alive < 2) return;
  double h = 2.0 * rmax + skin_;
  const Vec3 ext = hi - lo;
  auto dims = [&](double hh, long& nx, long& ny, long& nz) {
    nx = static_cast<long>(ext.x() / hh) + 1;
    ny = static_cast<long>(ext.y() / hh) + 1;
    nz = static_cast<long>(ext.z() / hh) + 1;
  };
  long nx, ny, nz;
  dims(h, nx, ny, nz);
  const double max_cells = 4.0 * static_cast<double>(n_alive) + 64.0;
  while (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) > max_cells) {
    h *= 1.25;
    dims(h, nx, ny, nz);
  }
  const std::size_t n_cells = static_cast<std::size_t>(nx * ny * nz);
  grid_h_ = h;
  grid_rmax_ = rmax;
  grid_n_[0] = nx;
  grid_n_[1] = ny;
  grid_n_[2] = nz;
  cell_start_.assign(n_cells + 1, 0);
  elem_cell_.assign(n, 0);
  const double inv_h = 1.0 / h;
  for (std::size_t i = 0; i < n; ++i) {
    if (!E.alive[i]) continue;
    const Vec3 r = (E.pos[i] - lo) * inv_h;
    const long ix = std::min(nx - 1, static_cast<long>(r.x()));
    const long iy = std::min(ny - 1, static_cast<long>(r.y()));
    const long iz = std::min(nz - 1, static_cast<long>(r.z()));
    const auto c = static_cast<std::uint32_t>(ix + nx * (iy + ny * iz));
    elem_cell_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_elems_.assign(cell_start_[n_cells], 0);
  {
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      if (E.alive[i]) cell_elems_[fill[elem_cell_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // The elements in cell order, packed: the three cells of a row (dx = -1..1) are one contiguous
  // range, read front to back instead of through an index per candidate.
  const std::size_t n_packed = cell_elems_.size();
  packed_x_.resize(n_packed);
  packed_y_.resize(n_packed);
  packed_z_.resize(n_packed);
  packed_r_.resize(n_packed);
  packed_body_.resize(n_packed);
  for (std::size_t k = 0; k < n_packed; ++k) {
    const std::uint32_t j = cell_elems_[k];
    packed_x_[k] = E.pos[j].x();
    packed_y_[k] = E.pos[j].y();
    packed_z_[k] = E.pos[j].z();
    packed_r_[k] = E.radius[j];
    packed_body_[k] = E.body[j];
  }

  // Every pair once, from the cell that comes first: a packed element k looks at the rest of its
  // own cell and the next cell of its row, the three cells of the next row (y + 1), and the nine
  // of the next layer (z + 1): five contiguous ranges, 13.5 cells instead of 27. A pair is kept
  // when the two belong to different bodies and lie within their radii plus the skin.
  const double skin = skin_;
  const double* const px = packed_x_.data();
  const double* const py = packed_y_.data();
  const double* const pz = packed_z_.data();
  const double* const pr = packed_r_.data();
  const std::uint32_t* const pb = packed_body_.data();
  const std::uint32_t* const pe = cell_elems_.data();
  const std::uint32_t* const cs = cell_start_.data();
  std::vector<std::vector<std::uint32_t>> found;  // per thread: (lower, higher element) pairs
#pragma omp parallel if (n_packed > static_cast<std::size_t>(kOmpMinItems))
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
#pragma omp single
    found.resize(static_cast<std::size_t>(nt));
    std::vector<std::uint32_t>& out = found[static_cast<std::size_t>(tid)];
    out.clear();
    std::size_t used = 0;  // pairs written (x2); out grows geometrically, not per range
    const std::size_t k_begin = n_packed * static_cast<std::size_t>(tid) / static_cast<std::size_t>(nt);
    const std::size_t k_end = n_packed * static_cast<std::size_t>(tid + 1) / static_cast<std::size_t>(nt);
    std::uint32_t c = 0;
    for (std::size_t k = k_begin; k < k_end; ++k) {
      while (cs[c + 1] <= k) ++c;  // the cell of packed element k
      const long ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
      const long x0 = std::max(0L, ix - 1), x1 = std::min(nx - 1, ix + 1);
      std::pair<std::uint32_t, std::uint32_t> range[5];
      int n_range = 0;
      range[n_range++] = {static_cast<std::uint32_t>(k + 1), cs[c + (ix + 1 < nx ? 2 : 1)]};
      auto add_row = [&](long y, long z) {
        if (y < 0 || y >= ny || z >= nz) return;
        const auto row = static_cast<std::size_t>(nx * (y + ny * z));
        range[n_range++] = {cs[row + static_cast<std::size_t>(x0)], cs[row + static_cast<std::size_t>(x1) + 1]};
      };
      add_row(iy + 1, iz);
      for (long dy = -1; dy <= 1; ++dy) add_row(iy + dy, iz + 1);
      const double xi = px[k], yi = py[k], zi = pz[k];
      const double ri = pr[k] + skin;
      const std::uint32_t bi = pb[k], ei = pe[k];
      for (int r = 0; r < n_range; ++r) {
        const std::uint32_t k0 = range[r].first, k1 = range[r].second;
        if (k0 >= k1) continue;
        const std::size_t m0 = used;
        if (out.size() < m0 + 2 * (k1 - k0)) out.resize(2 * (m0 + 2 * (k1 - k0)) + 4096);
        std::uint32_t* const o = out.data() + m0;
        std::size_t m = 0;
        for (std::uint32_t q = k0; q < k1; ++q) {
          const double dx = px[q] - xi, dy = py[q] - yi, dz = pz[q] - zi;
          const double rs = ri + pr[q];
          const std::uint32_t ej = pe[q];
          // Branch-free: the pair is written always, kept when it is a candidate.
          o[m] = std::min(ei, ej);
          o[m + 1] = std::max(ei, ej);
          m += 2 * static_cast<std::size_t>((dx * dx + dy * dy + dz * dz < rs * rs) & (pb[q] != bi));
        }
        used = m0 + m;
      }
    }
    out.resize(used);
  }
  // Ordered by the lower element, then the higher (counting sort, then each short list sorted):
  // the order the merge and the gather lists rely on, whatever the thread count.
  std::vector<std::uint32_t> start(n + 1, 0);
  std::size_t total = 0;
  loose_.assign(n, 1);
  for (const auto& f : found) {
    total += f.size() / 2;
    for (std::size_t q = 0; q < f.size(); q += 2) {
      ++start[f[q] + 1];
      loose_[f[q]] = 0;
      loose_[f[q + 1]] = 0;
    }
  }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> partner(total);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& f : found)
      for (std::size_t q = 0; q < f.size(); q += 2) partner[fill[f[q]]++] = f[q + 1];
  }
  na.resize(total);
  nb.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t p0 = start[i], p1 = start[i + 1];
    if (p0 == p1) continue;
    std::sort(partner.begin() + p0, partner.begin() + p1);
    const auto ii = static_cast<std::uint32_t>(i);
    for (std::uint32_t p = p0; p < p1; ++p) {
      const std::uint32_t j = partner[p];
      if (E.kind[ii] <= E.kind[j]) {  // canonical order: lower kind first
        na[p] = ii;
        nb[p] = j;
      } else {
        na[p] = j;
        nb[p] = ii;
      }
    }
  }
}

void BroadPhase::build_walls(World& w, std::vector<std::uint32_t>& na,
                             std::vector<std::uint32_t>& nb) {
  const ElementArrays& E = w.elems;
  const std::size_t n = E.size();
  na.clear();
  nb.clear();
  if (w.walls.empty()) return;
  const double skin = skin_;
  collect_by_element(n, [&](std::size_t i, std::vector<std::uint32_t>& la,
                            std::vector<std::uint32_t>& lb) {
    if (!E.alive[i]) return;
    for (std::size_t k = 0; k < w.walls.size(); ++k) {
      if (wall_within(w.walls[k], E.pos[i], E.radius[i] + skin)) {
        la.push_back(static_cast<std::uint32_t>(i));
        lb.push_back(static_cast<std::uint32_t>(k));
      }
    }
  }, na, nb);
}

void BroadPhase::rebuild(World& w) {
  std::vector<std::uint32_t> na, nb;
  build_pairs(w, na, nb);
  expand_slots(na, nb, w.elems.kind, w.elems.kind, false);
  merge_candidates(w.pp, std::move(na), std::move(nb), w.elems.kind, w.elems.kind, w.elems.body,
                   w.bodies.size(), false);
  std::vector<std::uint8_t> wall_kinds(w.walls.size());
  for (std::size_t k = 0; k < w.walls.size(); ++k) wall_kinds[k] = w.walls[k].kind;
  std::vector<std::uint32_t> wa, wb;
  build_walls(w, wa, wb);
  expand_slots(wa, wb, w.elems.kind, wall_kinds, true);
  merge_candidates(w.pw, std::move(wa), std::move(wb), w.elems.kind, wall_kinds, w.elems.body,
                   w.bodies.size(), true);
  set_allowances(w);
  elem_ref_ = w.elems.pos;
  wall_ref_.resize(w.walls.size());
  for (std::size_t k = 0; k < w.walls.size(); ++k) wall_ref_[k] = w.walls[k].origin;
  valid_ = true;
  disp_valid_ = false;
  ++rebuilds_;
}

}  // namespace ss
