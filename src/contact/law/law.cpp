#include "contact/law/law.h"

#include "contact/law/submodels.h"
#include "core/error.h"
#include "core/lanes.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace ss {

double damping_ratio(double e) {
  if (!(e > 0 && e <= 1)) throw RuntimeError("restitution must be in (0, 1]");
  if (e == 1.0) return 0.0;
  const double l = std::log(e);
  return -l / std::sqrt(kPi * kPi + l * l);
}

double restitution_no_attraction(double zeta) {
  if (zeta <= 0) return 1.0;
  // Linear oscillator delta(t) = v0/wd exp(-b t) sin(wd t) with w0 = 1, b = zeta, wd =
  // sqrt(1 - zeta^2); the contact ends when F = delta + 2 b delta' = 0, i.e. at
  // wd t* = pi - atan2(2 b wd, 1 - 2 b^2), and e = -delta'(t*) / v0.
  const double b = zeta, wd = std::sqrt(1.0 - zeta * zeta);
  const double phase = kPi - std::atan2(2.0 * b * wd, 1.0 - 2.0 * b * b);
  const double t = phase / wd;
  return -std::exp(-b * t) * (std::cos(phase) - b / wd * std::sin(phase));
}

double damping_ratio_no_attraction(double e) {
  if (!(e > 0 && e <= 1)) throw RuntimeError("restitution must be in (0, 1]");
  if (e == 1.0) return 0.0;
  // restitution_no_attraction decreases monotonically in zeta on [0, 1): bisection.
  double lo = 0.0, hi = 0.999;
  if (restitution_no_attraction(hi) > e)
    throw RuntimeError("restitution " + std::to_string(e) + " is below what a linear dashpot gives");
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (restitution_no_attraction(mid) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {

// The pieces both paths share, inlined into each (the vector path's target included).

// A set's arrays as plain pointers, taken once per range: a store to a byte array may alias
// anything, so through the vectors the compiler would reload every data pointer per contact.
struct Rows {
  const std::uint8_t* touching;
  const ContactGeom* geom;
  const std::uint32_t *a, *b;
  Vec3 *force, *couple;
  double* hist;
  std::uint8_t* live;  ///< null when the set has no `live` flags
  std::size_t stride;
  explicit Rows(ContactSet& s)
      : touching(s.touching.data()), geom(s.geom.data()), a(s.a.data()), b(s.b.data()),
        force(s.force.data()), couple(s.couple.data()), hist(s.hist.data()),
        live(s.live.size() == s.size() ? s.live.data() : nullptr), stride(static_cast<std::size_t>(s.stride)) {}
  /// Row i's history (null without any).
  double* history(std::size_t i) const { return stride ? hist + i * stride : nullptr; }
};

// The touching candidates of rows [b0, b1) into `list` (m of them), and into `ended` (m_end) the
// rows apart that may still hold a force or history: the contacts that just ended, or every row
// apart when the set has no `live` flags. Branch-free.
SS_INLINE void list_block(const std::uint8_t* touching, const std::uint8_t* live, std::size_t b0,
                          std::size_t b1, std::uint32_t* list, std::uint32_t* ended, std::size_t& m,
                          std::size_t& m_end) {
  m = 0;
  m_end = 0;
  for (std::size_t i = b0; i < b1; ++i) {
    const bool t = touching[i] != 0;
    list[m] = ended[m_end] = static_cast<std::uint32_t>(i);
    m += t;
    m_end += !t & (live ? live[i] != 0 : true);
  }
}

// A candidate that does not touch has no force and no history (it ends with the contact).
template <bool kRoll>
SS_INLINE void clear_ended(const Rows& rows, const std::uint32_t* ended, std::size_t m_end) {
  for (std::size_t q = 0; q < m_end; ++q) {
    const std::size_t i = ended[q];
    if (rows.live) rows.live[i] = 0;
    rows.force[i].setZero();
    if constexpr (kRoll) rows.couple[i].setZero();
    double* h = rows.history(i);
    for (std::size_t k = 0; k < rows.stride; ++k) h[k] = 0.0;
  }
}

// A block's rows [b0, b1): the touching ones listed (their count returned), the others that
// just ended cleared.
template <bool kRoll>
SS_INLINE std::size_t open_block(const Rows& rows, std::size_t b0, std::size_t b1, std::uint32_t* list,
                                 std::uint32_t* ended) {
  std::size_t m = 0, m_end = 0;
  list_block(rows.touching, rows.live, b0, b1, list, ended, m, m_end);
  clear_ended<kRoll>(rows, ended, m_end);
  return m;
}

// The motion of A relative to B at the contact point g of elements (or wall) ea, eb: the
// relative velocity, the effective mass m* (m_a against a wall) and both bodies (bb: 0 for a wall).
SS_INLINE void relative_motion(const LawInput& in, const ContactGeom& g, std::uint32_t ea, std::uint32_t eb,
                               bool wall_set, Vec3& vrel, double& m_eff, std::uint32_t& ba,
                               std::uint32_t& bb) {
  ba = in.elem_body[ea];
  vrel = in.body_v[ba] + in.body_w[ba].cross(g.point - in.body_x[ba]);
  m_eff = in.body_mass[ba];
  bb = 0;
  if (wall_set) {
    vrel -= in.walls[eb].velocity;
  } else {
    bb = in.elem_body[eb];
    vrel -= in.body_v[bb] + in.body_w[bb].cross(g.point - in.body_x[bb]);
    const double mb = in.body_mass[bb];
    m_eff = m_eff * mb / (m_eff + mb);
  }
}

// The relative spin w_A - w_B and 1/I_A + 1/I_B (largest 1/I of each; I_A alone against a wall).
SS_INLINE void relative_spin(const LawInput& in, std::uint32_t ba, std::uint32_t bb, bool wall_set,
                             Vec3& wrel, double& inv_ir) {
  wrel = in.body_w[ba];
  inv_ir = in.body_inv_inertia[ba].maxCoeff();
  if (!wall_set) {
    wrel -= in.body_w[bb];
    inv_ir += in.body_inv_inertia[bb].maxCoeff();
  }
}

template <class N, class D, class T, class R>
void run_law(const LawInput& in, const PairParams& p, ContactSet& s, bool wall_set,
             std::size_t begin, std::size_t end) {
  constexpr bool kRoll = !std::is_same_v<R, law::RollingNone>;
  constexpr int kRollOffset = T::history;  // history layout: tangential, then rolling
  const Rows rows(s);
  // Blocks of candidates: the touching ones are listed first (branch-free), the others cleared,
  // then the law runs over the list with no unpredictable branch between contacts, so that the
  // work of successive contacts overlaps. Each contact's arithmetic is independent of the others.
  constexpr std::size_t kBlock = 256;
  std::uint32_t list[kBlock], ended[kBlock];
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t m = open_block<kRoll>(rows, b0, std::min(end, b0 + kBlock), list, ended);
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = list[q];
      if (rows.live) rows.live[i] = 1;
      double* h = rows.history(i);
      const ContactGeom& g = rows.geom[i];
      Vec3 vrel;
      double m_eff = 0;
      std::uint32_t ba = 0, bb = 0;
      relative_motion(in, g, rows.a[i], rows.b[i], wall_set, vrel, m_eff, ba, bb);
      const double vn = vrel.dot(g.normal);
      double fe = 0, k = 0;
      N::elastic(p, g.overlap, g.r_eff, fe, k);
      const double c = D::coefficient(p, k, m_eff, N::damping_scale);
      // No attractive force at the end of unloading.
      const double fn = std::max(0.0, fe - c * vn);
      const Vec3 vt = vrel - vn * g.normal;
      const double kt = N::tangential_stiffness(p, k, g.overlap, g.r_eff);
      const Vec3 ft = T::force(p, g.normal, vt, fn, kt, in.dt, h);
      rows.force[i] = fn * g.normal + ft;
      if constexpr (kRoll) {
        Vec3 wrel;
        double inv_ir = 0;
        relative_spin(in, ba, bb, wall_set, wrel, inv_ir);
        const Vec3 wr = wrel - g.normal * g.normal.dot(wrel);
        rows.couple[i] = R::couple(p, g.normal, wr, fn, g.r_eff, k, 1.0 / inv_ir, in.dt,
                              h ? h + kRollOffset : nullptr);
      }
    }
  }
}

#if SS_LANES
// Lane q of three lane arrays.
SS_INLINE void put(double* x, double* y, double* z, std::size_t q, const law::D3& v) {
  x[q] = v.x;
  y[q] = v.y;
  z[q] = v.z;
}

// The listed contacts' geometry and relative motion into lane arrays: relative_motion and
// relative_spin, operation by operation, on plain doubles. One loop over the list with the wall
// test hoisted out and no Eigen temporaries: 3 % off the settled sphere step, the clump step
// unchanged, against gathering through relative_motion (docs/results.md). Written with AVX-512
// gathers instead it was no faster.
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3: 3 packed doubles (law lanes)");
// The lanes of a block of contacts, one array per quantity, in one object: its arrays are reached
// from one base register, where 20 separate arrays had GCC 12 keep their addresses in registers and
// reload them from the stack for every contact of the gather.
constexpr std::size_t kLawBlock = 128;
struct LawLanes {
  // Normal, overlap, R*, relative velocity, the masses; relative spin and the sum of 1/I with
  // rolling; the tangential and rolling history.
  alignas(64) double nx[kLawBlock], ny[kLawBlock], nz[kLawBlock], dl[kLawBlock], re[kLawBlock];
  alignas(64) double vx[kLawBlock], vy[kLawBlock], vz[kLawBlock], me[kLawBlock], mo[kLawBlock];
  alignas(64) double wx[kLawBlock], wy[kLawBlock], wz[kLawBlock], ii[kLawBlock];
  alignas(64) double tx[kLawBlock], ty[kLawBlock], tz[kLawBlock], rx[kLawBlock], ry[kLawBlock], rz[kLawBlock];
};
template <bool kWall, bool kRoll, int kTh, int kRh>
SS_LANES_TARGET SS_INLINE void gather_lanes(const LawInput& in, const Rows& rows, const std::uint32_t* list,
                                            std::size_t m, LawLanes& L) {
  const double* const X = reinterpret_cast<const double*>(in.body_x);
  const double* const V = reinterpret_cast<const double*>(in.body_v);
  const double* const W = reinterpret_cast<const double*>(in.body_w);
  const double* const I = reinterpret_cast<const double*>(in.body_inv_inertia);
  const double* const M = in.body_mass;
  const std::uint32_t* const eb = in.elem_body;
  const std::uint32_t* const ra = rows.a;
  const std::uint32_t* const rb = rows.b;
  const ContactGeom* const G = rows.geom;
  const Wall* const walls = in.walls;
  for (std::size_t q = 0; q < m; ++q) {
    const std::uint32_t i = list[q];
    // The history: tangential, then rolling.
    if constexpr (kTh == 3 || kRh == 3) {
      const double* h = rows.history(i);
      if constexpr (kTh == 3) {
        L.tx[q] = h[0];
        L.ty[q] = h[1];
        L.tz[q] = h[2];
      }
      if constexpr (kRh == 3) {
        L.rx[q] = h[kTh];
        L.ry[q] = h[kTh + 1];
        L.rz[q] = h[kTh + 2];
      }
    }
    const ContactGeom& g = G[i];
    const double px = g.point.x(), py = g.point.y(), pz = g.point.z();
    L.nx[q] = g.normal.x();
    L.ny[q] = g.normal.y();
    L.nz[q] = g.normal.z();
    L.dl[q] = g.overlap;
    L.re[q] = g.r_eff;
    const std::size_t ba = eb[ra[i]], a3 = 3 * ba;
    // v_a + w_a x (p - x_a), as Eigen's cross product takes it.
    double dx = px - X[a3], dy = py - X[a3 + 1], dz = pz - X[a3 + 2];
    const double wax = W[a3], way = W[a3 + 1], waz = W[a3 + 2];
    double ux = V[a3] + (way * dz - waz * dy);
    double uy = V[a3 + 1] + (waz * dx - wax * dz);
    double uz = V[a3 + 2] + (wax * dy - way * dx);
    double ma = M[ba], mb = 0;  // m* = ma mb / (ma + mb) in the lanes (a wall: mb 0, m* = ma)
    // The spin and 1/I only with rolling: a law without it need not be given the inertia.
    double sx = wax, sy = way, sz = waz, inv_i = 0;
    if constexpr (kRoll) inv_i = std::max(std::max(I[a3], I[a3 + 1]), I[a3 + 2]);
    if constexpr (kWall) {
      const Vec3& wv = walls[rb[i]].velocity;
      ux -= wv.x();
      uy -= wv.y();
      uz -= wv.z();
    } else {
      const std::size_t bb = eb[rb[i]], b3 = 3 * bb;
      dx = px - X[b3];
      dy = py - X[b3 + 1];
      dz = pz - X[b3 + 2];
      const double wbx = W[b3], wby = W[b3 + 1], wbz = W[b3 + 2];
      ux -= V[b3] + (wby * dz - wbz * dy);
      uy -= V[b3 + 1] + (wbz * dx - wbx * dz);
      uz -= V[b3 + 2] + (wbx * dy - wby * dx);
      mb = M[bb];
      sx -= wbx;
      sy -= wby;
      sz -= wbz;
      if constexpr (kRoll) inv_i += std::max(std::max(I[b3], I[b3 + 1]), I[b3 + 2]);
    }
    L.vx[q] = ux;
    L.vy[q] = uy;
    L.vz[q] = uz;
    L.me[q] = ma;
    L.mo[q] = mb;
    if constexpr (kRoll) {
      L.wx[q] = sx;
      L.wy[q] = sy;
      L.wz[q] = sz;
      L.ii[q] = inv_i;
    }
  }
}

// The vector path: the same law over blocks of candidates in three loops. The touching ones are
// listed and the others cleared, as above; the list's contacts are gathered from the bodies into
// lanes (one array per quantity); the arithmetic runs over the lanes with no branch, 8 contacts
// at once in AVX-512 registers (the sub-models' lane forms); the results go back to the rows. Each
// lane computes what the per-contact form computes, operation by operation (no fused multiply-add:
// the project builds with -ffp-contract=off), so both paths give the same bits. Compiled for
// AVX-512 here only; select_law takes it where the CPU has it.
template <class N, class D, class T, class R>
SS_LANES_TARGET void run_law_lanes(const LawInput& in, const PairParams& p, ContactSet& s,
                                   bool wall_set, std::size_t begin, std::size_t end) {
  constexpr bool kRoll = !std::is_same_v<R, law::RollingNone>;
  // The lanes hold a 3-vector of history per model that has one.
  static_assert(T::history == 0 || T::history == 3, "a tangential model's history is 0 or 3 doubles (law lanes)");
  static_assert(R::history == 0 || R::history == 3, "a rolling model's history is 0 or 3 doubles (law lanes)");
  constexpr int kRollOffset = T::history;  // history layout: tangential, then rolling
  const Rows rows(s);
  const double dt = in.dt;
  constexpr std::size_t kBlock = kLawBlock;
  std::uint32_t list[kBlock], ended[kBlock];
  // The lanes (LawLanes). The force goes back into the velocity lanes, the couple into the spin
  // lanes.
  LawLanes L;
  double* const nx = L.nx; double* const ny = L.ny; double* const nz = L.nz;
  double* const dl = L.dl; double* const re = L.re;
  double* const vx = L.vx; double* const vy = L.vy; double* const vz = L.vz;
  double* const me = L.me; double* const mo = L.mo;
  double* const wx = L.wx; double* const wy = L.wy; double* const wz = L.wz; double* const ii = L.ii;
  double* const tx = L.tx; double* const ty = L.ty; double* const tz = L.tz;
  double* const rx = L.rx; double* const ry = L.ry; double* const rz = L.rz;
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t m = open_block<kRoll>(rows, b0, std::min(end, b0 + kBlock), list, ended);
    // Gather: the geometry, the bodies' state at each contact and the history, read by index.
    if (wall_set)
      gather_lanes<true, kRoll, T::history, R::history>(in, rows, list, m, L);
    else
      gather_lanes<false, kRoll, T::history, R::history>(in, rows, list, m, L);
    // The arithmetic, lane by lane, in whole groups of 8 (pad_lanes): no contact takes a scalar
    // remainder loop (7 % of the law's time in the settled sphere pile went to it).
    const std::size_t m8 = pad_lanes(m, nx, ny, nz, dl, re, vx, vy, vz, me, mo);
    if constexpr (kRoll) pad_lanes(m, wx, wy, wz, ii);
    if constexpr (T::history == 3) pad_lanes(m, tx, ty, tz);
    if constexpr (R::history == 3) pad_lanes(m, rx, ry, rz);
    for (std::size_t q0 = 0; q0 < m8; q0 += 8)
#pragma omp simd
    for (int j = 0; j < 8; ++j) {
      const std::size_t q = q0 + static_cast<std::size_t>(j);
      const law::D3 n{nx[q], ny[q], nz[q]};
      const law::D3 vrel{vx[q], vy[q], vz[q]};
      const double delta = dl[q], r_eff = re[q];
      const double vn = law::dot(vrel, n);
      double fe = 0, k = 0;
      N::elastic(p, delta, r_eff, fe, k);
      const double ma = me[q], mb = mo[q];
      const double c = D::coefficient(p, k, mb > 0 ? ma * mb / (ma + mb) : ma, N::damping_scale);
      // No attractive force at the end of unloading.
      const double fn = std::max(0.0, fe - c * vn);
      const law::D3 vt = vrel - vn * n;
      const double kt = N::tangential_stiffness(p, k, delta, r_eff);
      law::D3 xi{0.0, 0.0, 0.0};
      if constexpr (T::history == 3) xi = law::D3{tx[q], ty[q], tz[q]};
      const law::D3 f = fn * n + T::force_lanes(p, n, vt, fn, kt, dt, xi);
      put(vx, vy, vz, q, f);
      if constexpr (T::history == 3) put(tx, ty, tz, q, xi);
      if constexpr (kRoll) {
        const law::D3 wrel{wx[q], wy[q], wz[q]};
        const law::D3 wr = wrel - law::dot(n, wrel) * n;
        law::D3 mk{0.0, 0.0, 0.0};
        if constexpr (R::history == 3) mk = law::D3{rx[q], ry[q], rz[q]};
        const law::D3 mc = R::couple_lanes(p, n, wr, fn, r_eff, k, 1.0 / ii[q], dt, mk);
        put(wx, wy, wz, q, mc);
        if constexpr (R::history == 3) put(rx, ry, rz, q, mk);
      }
    }
    // Back to the rows.
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = list[q];
      if (rows.live) rows.live[i] = 1;
      rows.force[i] = Vec3(vx[q], vy[q], vz[q]);
      double* h = rows.history(i);
      if constexpr (T::history == 3) {
        h[0] = tx[q];
        h[1] = ty[q];
        h[2] = tz[q];
      }
      if constexpr (kRoll) {
        rows.couple[i] = Vec3(wx[q], wy[q], wz[q]);
        if constexpr (R::history == 3) {
          h[kRollOffset] = rx[q];
          h[kRollOffset + 1] = ry[q];
          h[kRollOffset + 2] = rz[q];
        }
      }
    }
  }
}
#endif  // SS_LANES

// The sub-models of each slot: the one list that names them. Selection, allowed values, history
// sizes and the couple flag all come from it, so they cannot drift apart.
template <class... Ms>
struct Models {};
using NormalModels = Models<law::NormalLinear, law::NormalHertz>;
using DampingModels = Models<law::DampingNone, law::DampingViscous>;
using TangentialModels = Models<law::TangentialNone, law::TangentialSpring>;
#ifndef SS_NO_ROLLING
using RollingModels = Models<law::RollingNone, law::RollingConstantTorque, law::RollingEpsd>;
#else
using RollingModels = Models<law::RollingNone>;
#endif

template <class M>
constexpr int history_of() {
  if constexpr (requires { M::history; }) return M::history;
  return 0;
}
template <class M>
constexpr bool couple_of() {
  if constexpr (requires { M::has_couple; }) return M::has_couple;
  return false;
}

template <class... Ms>
const std::vector<SubModelInfo>& infos(Models<Ms...>) {
  static const std::vector<SubModelInfo> v = {{Ms::name, history_of<Ms>(), couple_of<Ms>()}...};
  return v;
}

const SubModelInfo& find_info(const std::vector<SubModelInfo>& v, const std::string& name,
                              const char* slot) {
  for (const auto& m : v)
    if (name == m.name) return m;
  std::string allowed;
  for (const auto& m : v) allowed += std::string(allowed.empty() ? "" : ", ") + m.name;
  throw RuntimeError("unknown " + std::string(slot) + " model '" + name + "' (allowed: " + allowed +
                     (std::string(slot) == "rolling" ? "; rolling models may be compiled out" : "") + ")");
}

/// Calls f.template operator()<M>() for the model M of the list named `name`.
template <class... Ms, class F>
LawFn pick(Models<Ms...> list, const std::string& name, const char* slot, F&& f) {
  (void)find_info(infos(list), name, slot);  // the message for an unknown name
  LawFn out = nullptr;
  ((out == nullptr && name == Ms::name ? (out = f.template operator()<Ms>(), 0) : 0), ...);
  return out;
}

}  // namespace

LawPath resolve_law_path(LawPath path) {
  if (path == LawPath::automatic) return cpu_has_lanes() ? LawPath::lanes : LawPath::scalar;
  if (path == LawPath::lanes && !cpu_has_lanes())
    throw RuntimeError("the contact law's vector path needs a CPU with AVX-512 (F, DQ, VL), which this one lacks");
  return path;
}

const char* law_path_name(LawPath path) {
  switch (resolve_law_path(path)) {
    case LawPath::lanes: return "8 contacts at once (AVX-512)";
    default: return "one contact at a time";
  }
}

LawFn select_law(const LawChoice& c, LawPath path) {
  const bool lanes = resolve_law_path(path) == LawPath::lanes;
  (void)lanes;
  return pick(NormalModels{}, c.normal, "normal", [&]<class N>() {
    return pick(DampingModels{}, c.damping, "damping", [&]<class D>() {
      return pick(TangentialModels{}, c.tangential, "tangential", [&]<class T>() {
        return pick(RollingModels{}, c.rolling, "rolling", [&]<class R>() -> LawFn {
#if SS_LANES
          if (lanes) return &run_law_lanes<N, D, T, R>;
#endif
          return &run_law<N, D, T, R>;
        });
      });
    });
  });
}

const std::vector<SubModelInfo>& sub_models(const std::string& slot) {
  if (slot == "normal") return infos(NormalModels{});
  if (slot == "damping") return infos(DampingModels{});
  if (slot == "tangential") return infos(TangentialModels{});
  if (slot == "rolling") return infos(RollingModels{});
  throw RuntimeError("no contact-law slot '" + slot + "' (normal, damping, tangential, rolling)");
}

namespace {

/// Calls f.template operator()<M>() for the model M of the list named `name`.
template <class... Ms, class F>
void visit(Models<Ms...> list, const std::string& name, const char* slot, F&& f) {
  (void)find_info(infos(list), name, slot);
  bool done = false;
  ((!done && name == Ms::name ? (f.template operator()<Ms>(), done = true) : false), ...);
}

template <class M>
constexpr bool reads_params = requires(ModelReader& r, PairParams& p) { M::read(r, p); };

/// The chosen model's keys, then every key only other models of the slot read: refused if given.
template <class... Ms>
void read_slot(Models<Ms...> list, const char* slot, const std::string& chosen, Config& cfg,
               const std::string& table, PairParams& p) {
  ModelReader r(cfg, table);
  visit(list, chosen, slot, [&]<class M>() {
    if constexpr (reads_params<M>) M::read(r, p);
  });
  std::vector<std::pair<std::string, std::string>> foreign;  // key, the models that read it
  auto probe = [&]<class M>() {
    if constexpr (reads_params<M>) {
      if (chosen == M::name) return;
      ModelReader q(table);
      PairParams scratch;
      M::read(q, scratch);
      for (const auto& k : q.keys()) {
        if (std::find(r.keys().begin(), r.keys().end(), k) != r.keys().end()) continue;
        auto it = std::find_if(foreign.begin(), foreign.end(), [&](const auto& f) { return f.first == k; });
        const std::string m = std::string("\"") + M::name + "\"";
        if (it == foreign.end()) foreign.emplace_back(k, m);
        else it->second += " or " + m;
      }
    }
  };
  (probe.template operator()<Ms>(), ...);
  for (const auto& [k, models] : foreign)
    if (cfg.has(k))
      cfg.fail(k, "", std::string("contact.") + slot + " is \"" + chosen + "\": only contact." + slot +
                          " = " + models + " reads it");
}

}  // namespace

double elastic_energy(const LawChoice& c, const PairParams& p, double delta, double r_eff) {
  if (!(delta > 0)) return 0.0;
  double e = 0;
  visit(NormalModels{}, c.normal, "normal", [&]<class N>() { e = N::energy(p, delta, r_eff); });
  return e;
}

double damping_ratio_for(const LawChoice& c, double restitution) {
  double z = 0;
  visit(NormalModels{}, c.normal, "normal", [&]<class N>() { z = N::damping_ratio(restitution); });
  return z;
}

double step_stiffness(const LawChoice& c, const PairParams& p, double r_eff, double force) {
  double k = 0;
  visit(NormalModels{}, c.normal, "normal", [&]<class N>() { k = N::step_stiffness(p, r_eff, force); });
  return k;
}

double critical_stiffness(const LawChoice& c, double k_particle, double k_max) {
  double k = 0;
  visit(NormalModels{}, c.normal, "normal", [&]<class N>() { k = N::critical_stiffness(k_particle, k_max); });
  return k;
}

bool has_rolling_spring(const LawChoice& c) {
  bool has = false;
  visit(RollingModels{}, c.rolling, "rolling", [&]<class R>() {
    has = requires(const PairParams& p) { R::rotational_stiffness(p, 1.0, 1.0); };
  });
  return has;
}

double rotational_stiffness(const LawChoice& c, const PairParams& p, double kn, double r_eff) {
  double k = 0;
  visit(RollingModels{}, c.rolling, "rolling", [&]<class R>() {
    if constexpr (requires { R::rotational_stiffness(p, kn, r_eff); }) k = R::rotational_stiffness(p, kn, r_eff);
  });
  return k;
}

void read_submodel_params(const LawChoice& c, Config& cfg, const std::string& table, PairParams& p) {
  read_slot(NormalModels{}, "normal", c.normal, cfg, table, p);
  read_slot(DampingModels{}, "damping", c.damping, cfg, table, p);
  read_slot(TangentialModels{}, "tangential", c.tangential, cfg, table, p);
  read_slot(RollingModels{}, "rolling", c.rolling, cfg, table, p);
}

int LawChoice::history_size() const {
  return find_info(sub_models("normal"), normal, "normal").history +
         find_info(sub_models("damping"), damping, "damping").history +
         find_info(sub_models("tangential"), tangential, "tangential").history +
         find_info(sub_models("rolling"), rolling, "rolling").history;
}

bool LawChoice::has_couple() const { return find_info(sub_models("rolling"), rolling, "rolling").couple; }

std::string LawChoice::describe() const {
  return "normal=" + normal + " damping=" + damping + " tangential=" + tangential +
         " rolling=" + rolling;
}

namespace {
std::vector<std::string> names_of(const std::string& slot) {
  std::vector<std::string> v;
  for (const auto& m : sub_models(slot)) v.emplace_back(m.name);
  return v;
}
}  // namespace

const std::vector<std::string>& normal_models() {
  static const std::vector<std::string> v = names_of("normal");
  return v;
}
const std::vector<std::string>& damping_models() {
  static const std::vector<std::string> v = names_of("damping");
  return v;
}
const std::vector<std::string>& tangential_models() {
  static const std::vector<std::string> v = names_of("tangential");
  return v;
}
const std::vector<std::string>& rolling_models() {
  static const std::vector<std::string> v = names_of("rolling");
  return v;
}

}  // namespace ss
