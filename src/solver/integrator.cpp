#include "solver/integrator.h"

#include "core/lanes.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace ss {

namespace {

// Rotation about body axis k by angle phi: q <- q * rot_k(phi); Lb <- rot_k(-phi) Lb.
inline void rotate_axis(Quat& q, Vec3& Lb, int k, double phi) {
  const double c = std::cos(0.5 * phi), s = std::sin(0.5 * phi);
  Quat r(c, 0, 0, 0);
  r.vec()[k] = s;
  q = q * r;
  const double cp = std::cos(phi), sp = std::sin(phi);
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double li = Lb[i], lj = Lb[j];
  Lb[i] = cp * li + sp * lj;
  Lb[j] = -sp * li + cp * lj;
}

// cos(a / 2) and sin(a / 2) / a from a^2 by their Taylor series to (a / 2)^6, for a below
// kSeriesAngle: there the first term left out is below 2^-63 of the first, so both are at least
// as close to the true values as libm's sin and cos (tests/solver/integrator_test.cpp, against
// long double: within 0.50 and 0.95 units in the last place, libm 0.52 and 1.48), with no call,
// no branch and the same bits on every libm. Written once for the one at a time and the lane
// forms. (This replaced libm's sin and cos and the normalised (1, phi / 2) below 1e-12, which the
// series gives to the bit there: 7 % of the settled sphere step went to sincos.)
constexpr double kSeriesAngle = 1.0 / 128;
[[gnu::always_inline]] inline void half_angle_series(double a2, double& c, double& s) {
  const double h2 = 0.25 * a2;
  c = 1.0 + h2 * (-0.5 + h2 * (1.0 / 24.0 + h2 * (-1.0 / 720.0)));
  s = 0.5 * (1.0 + h2 * (-1.0 / 6.0 + h2 * (1.0 / 120.0 + h2 * (-1.0 / 5040.0))));
}

inline Quat exp_map(const Vec3& phi) {
  const double a2 = (phi.x() * phi.x() + phi.y() * phi.y()) + phi.z() * phi.z();
  const double a = std::sqrt(a2);
  double c, s;
  if (a < kSeriesAngle) {
    half_angle_series(a2, c, s);
  } else {
    c = std::cos(0.5 * a);
    s = std::sin(0.5 * a) / a;
  }
  return Quat(c, s * phi.x(), s * phi.y(), s * phi.z());
}

}  // namespace

Quat rotation_exp(const Vec3& phi) { return exp_map(phi); }

void dlm_free_rotation(Quat& q, Vec3& Lb, const Vec3& inv_I, double h) {
  rotate_axis(q, Lb, 0, 0.5 * h * Lb[0] * inv_I[0]);
  rotate_axis(q, Lb, 1, 0.5 * h * Lb[1] * inv_I[1]);
  rotate_axis(q, Lb, 2, h * Lb[2] * inv_I[2]);
  rotate_axis(q, Lb, 1, 0.5 * h * Lb[1] * inv_I[1]);
  rotate_axis(q, Lb, 0, 0.5 * h * Lb[0] * inv_I[0]);
  q.normalize();
}

namespace {

// One body's leapfrog step in three parts (step_bodies runs each part over a chunk of bodies
// before the next): the translation and angular momentum; the rotation increment of an isotropic
// body, exp(w dt) (its sin and cos); the orientation and the element positions.
inline void translate_body(BodyArrays& B, std::size_t i, double dt) {
  B.v[i] += B.f[i] * (B.inv_mass[i] * dt);
  B.x[i] += B.v[i] * dt;
  B.L[i] += B.t[i] * dt;
  if (B.isotropic[i]) B.w[i] = B.L[i] * B.inv_inertia[i][0];
}

inline Quat rotation_increment(const BodyArrays& B, std::size_t i, double dt) {
  return exp_map(B.w[i] * dt);
}

// An isotropic body's rotation matrix and elements from its new orientation.
inline void place_isotropic(BodyArrays& B, ElementArrays& E, std::size_t i) {
  const std::uint32_t e0 = B.elem_begin[i], ne = B.elem_count[i];
  // A single element at the centre of mass needs no rotation matrix for its position; only the
  // kernels of a non-sphere element (a potential, level set or hull body) read it.
  if (ne == 1 && E.local[e0].isZero(0.0)) {
    E.pos[e0] = B.x[i];
    if (E.kind[e0] != kElemSphere) B.R[i] = B.q[i].toRotationMatrix();
    return;
  }
  const Mat3 R = B.q[i].toRotationMatrix();
  B.R[i] = R;
  for (std::uint32_t k = 0; k < ne; ++k) E.pos[e0 + k] = B.x[i] + R * E.local[e0 + k];
}

// `rot`: the rotation increment of an isotropic body (ignored for the others).
inline void orient_body(BodyArrays& B, ElementArrays& E, std::size_t i, double dt, const Quat& rot) {
  const std::uint32_t e0 = B.elem_begin[i], ne = B.elem_count[i];
  if (B.isotropic[i]) {
    B.q[i] = rot * B.q[i];
    B.q[i].normalize();
    place_isotropic(B, E, i);
  } else {
    const Mat3 R0 = B.q[i].toRotationMatrix();
    Vec3 Lb = R0.transpose() * B.L[i];
    dlm_free_rotation(B.q[i], Lb, B.inv_inertia[i], dt);
    const Mat3 R = B.q[i].toRotationMatrix();
    B.R[i] = R;
    B.w[i] = R * B.inv_inertia[i].cwiseProduct(Lb);
    for (std::uint32_t k = 0; k < ne; ++k) E.pos[e0 + k] = B.x[i] + R * E.local[e0 + k];
  }
}

inline void integrate_body(BodyArrays& B, ElementArrays& E, std::size_t i, double dt) {
  translate_body(B, i, dt);
  orient_body(B, E, i, dt, B.isotropic[i] ? rotation_increment(B, i, dt) : Quat::Identity());
}

// Adds the contacts of body i in one set to f and t, in the fixed order of its gather list: an
// entry e >= 0 is row e seen from A, e < 0 row -e-1 seen from B (wall sets have only the first
// kind). The array pointers are hoisted out of the loop; f and t are the caller's locals.
inline void gather_set(const ContactSet& S, std::size_t i, const Vec3& xi, Vec3& f, Vec3& t) {
  const std::int32_t* const entry = S.gather_entry.data();
  const std::uint8_t* const touching = S.touching.data();
  const Vec3* const force = S.force.data();
  const ContactGeom* const geom = S.geom.data();
  const Vec3* const couple = S.has_couple ? S.couple.data() : nullptr;
  const std::uint32_t k0 = S.gather_offset[i], k1 = S.gather_offset[i + 1];
  for (std::uint32_t k = k0; k < k1; ++k) {
    const std::int32_t e = entry[k];
    if (e >= 0) {
      if (!touching[e]) continue;
      const Vec3& F = force[e];
      f += F;
      t += (geom[e].point - xi).cross(F);
      if (couple) t += couple[e];
    } else {
      const auto p = static_cast<std::size_t>(-e - 1);
      if (!touching[p]) continue;
      const Vec3& F = force[p];
      f -= F;
      t -= (geom[p].point - xi).cross(F);
      if (couple) t -= couple[p];
    }
  }
}

// Sum of the contact forces and torques on body i: particle contacts, then wall contacts. The
// sums are kept in locals (not in the caller's f, t, which the compiler must assume alias the
// arrays read here).
inline void gather_body(const World& w, std::size_t i, bool pp_ok, bool pw_ok, Vec3& f_out,
                        Vec3& t_out) {
  Vec3 f = Vec3::Zero(), t = Vec3::Zero();
  const Vec3 xi = w.bodies.x[i];
  if (pp_ok) gather_set(w.pp, i, xi, f, t);
  if (pw_ok) gather_set(w.pw, i, xi, f, t);
  f_out = f;
  t_out = t;
}

// Cundall's local non-viscous damping on one body's force and torque.
inline void local_damping(Vec3& f, Vec3& t, const Vec3& v, const Vec3& w, double a) {
  for (int k = 0; k < 3; ++k) {
    const double vk = v[k], wk = w[k];
    if (vk != 0) f[k] -= a * std::abs(f[k]) * (vk > 0 ? 1 : -1);
    if (wk != 0) t[k] -= a * std::abs(t[k]) * (wk > 0 ? 1 : -1);
  }
}

}  // namespace

void integrate_bodies(World& w) {
  BodyArrays& B = w.bodies;
  ElementArrays& E = w.elems;
  const double dt = w.dt;
  const auto n = static_cast<std::ptrdiff_t>(B.size());
#pragma omp parallel for schedule(static) if (n > kOmpMinItems)
  for (std::ptrdiff_t i = 0; i < n; ++i)
    if (B.alive[i]) integrate_body(B, E, static_cast<std::size_t>(i), dt);
}

void gather_contact_forces(World& w) {
  BodyArrays& B = w.bodies;
  const bool pp_ok = w.pp.gather_offset.size() == B.size() + 1;
  const bool pw_ok = w.pw.gather_offset.size() == B.size() + 1;
  const auto n = static_cast<std::ptrdiff_t>(B.size());
#pragma omp parallel for schedule(static) if (n > kOmpMinItems)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    if (B.alive[i]) gather_body(w, static_cast<std::size_t>(i), pp_ok, pw_ok, f, t);
    B.f[i] = f;
    B.t[i] = t;
  }
}

namespace {

// f(std::bool_constant<b>...) for the run-time flags b...: a loop that tests a flag inside it
// takes it as a template argument instead (docs/architecture.md, the lane-loop rules).
template <class F>
void with_flags(F&& f) {
  f();
}
template <class F, class... Bs>
void with_flags(F&& f, bool b, Bs... bs) {
  if (b)
    with_flags([&](auto... c) { f(std::true_type{}, c...); }, bs...);
  else
    with_flags([&](auto... c) { f(std::false_type{}, c...); }, bs...);
}

// The touching rows among `rows` (every row of the set, in order, when rows is null) added in that
// order to the sums of those of their bodies that lie in [lo, lo + span): force on A, its torque
// about A's centre and the couple; the opposite on B. A set whose lists were not built for these
// bodies (no rebuild since bodies were added) adds nothing.
// (The row list, the couple and the wall set as template arguments: tested at run time, they and
// the eleven arrays left too few registers, and the arrays' addresses were read from the stack
// for every row.)
template <bool kRows, bool kCouple, bool kWall>
void scatter_rows_as(const ContactSet& S, const std::uint32_t* rows, std::size_t count,
                     const std::vector<std::uint32_t>& elem_body, BodyArrays& B, std::uint32_t lo,
                     std::uint32_t span) {
  const std::uint8_t* const touching = S.touching.data();
  const Vec3* const force = S.force.data();
  const ContactGeom* const geom = S.geom.data();
  [[maybe_unused]] const Vec3* const couple = kCouple ? S.couple.data() : nullptr;
  const std::uint32_t* const ea = S.a.data();
  const std::uint32_t* const eb = S.b.data();
  const std::uint32_t* const body = elem_body.data();
  const Vec3* const x = B.x.data();
  Vec3* const f = B.f.data();
  Vec3* const t = B.t.data();
  // The sums of the body of the current run of rows with the same A (the rows come sorted by A)
  // are kept in registers and stored when the run ends: summed in memory, each row's adds waited
  // for the last row's stores. The same terms in the same order, so the same bits.
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  std::uint32_t cur = kNone;
  Vec3 fc = Vec3::Zero(), tc = Vec3::Zero();
  for (std::size_t r = 0; r < count; ++r) {
    const std::size_t p = kRows ? rows[r] : r;
    if (!touching[p]) continue;
    const Vec3& F = force[p];
    const Vec3& P = geom[p].point;
    const std::uint32_t ia = body[ea[p]];
    if (ia - lo < span) {
      if (ia != cur) {
        if (cur != kNone) {
          f[cur] = fc;
          t[cur] = tc;
        }
        cur = ia;
        fc = f[ia];
        tc = t[ia];
      }
      fc += F;
      tc += (P - x[ia]).cross(F);
      if constexpr (kCouple) tc += couple[p];
    }
    if constexpr (kWall) continue;
    const std::uint32_t ib = body[eb[p]];
    if (ib - lo < span) {
      if (ib == cur) {  // B is the body of the run (its A outside [lo, lo + span))
        fc -= F;
        tc -= (P - x[ib]).cross(F);
        if constexpr (kCouple) tc -= couple[p];
      } else {
        f[ib] -= F;
        t[ib] -= (P - x[ib]).cross(F);
        if constexpr (kCouple) t[ib] -= couple[p];
      }
    }
  }
  if (cur != kNone) {
    f[cur] = fc;
    t[cur] = tc;
  }
}

void scatter_rows(const ContactSet& S, const std::uint32_t* rows, std::size_t count,
                  const std::vector<std::uint32_t>& elem_body, BodyArrays& B, bool wall_set,
                  std::uint32_t lo, std::uint32_t span) {
  if (S.gather_offset.size() != B.size() + 1) return;
  with_flags(
      [&](auto with_rows, auto with_couple, auto wall) {
        scatter_rows_as<decltype(with_rows)::value, decltype(with_couple)::value, decltype(wall)::value>(
            S, rows, count, elem_body, B, lo, span);
      },
      rows != nullptr, S.has_couple, wall_set);
}

// One set's rows added to the sums of both bodies of each touching row, in row order.
void scatter_set(const ContactSet& S, const std::vector<std::uint32_t>& elem_body, BodyArrays& B,
                 bool wall_set) {
  scatter_rows(S, nullptr, S.size(), elem_body, B, wall_set, 0, static_cast<std::uint32_t>(B.size()));
}

#if SS_LANES
// The body pass of a chunk whose live bodies are all awake and isotropic, 8 bodies at a time in
// AVX-512 registers: the arithmetic of translate_body (with gravity and local_damping before it)
// and the quaternion part of orient_body, on plain doubles, operation by operation as Eigen does
// them, so with the same bits (tests/solver/body_lanes_test.cpp compares both).
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3: 3 packed doubles (body lanes)");
static_assert(sizeof(Quat) == 4 * sizeof(double), "Quat: 4 packed doubles, x y z w (body lanes)");

// Forces (gravity g when `gravity`, Cundall's damping a when `damping`) and the translation. With
// kDead, a dead body (alive[i] 0) only has its force and torque cleared, as the one-at-a-time
// form does (its lanes' values are computed and not stored).
// Gravity and damping are template arguments: tested in the loop, even as selects, they keep
// GCC 12 from vectorising it at all. (With kDead it stays one body at a time all the same: the
// stores made only where alive are groups of 3, which GCC 12 does not mask.)
template <bool kDead, bool kGravity, bool kDamping>
SS_LANES_TARGET void translate_lanes(BodyArrays& B, std::size_t i0, std::size_t i1, double dt,
                                     const Vec3& g, double a) {
  double* const F = B.f[0].data();
  double* const T = B.t[0].data();
  double* const V = B.v[0].data();
  double* const X = B.x[0].data();
  double* const Lm = B.L[0].data();
  double* const W = B.w[0].data();
  const double* const I = B.inv_inertia[0].data();
  const double* const mass = B.mass.data();
  const double* const inv_mass = B.inv_mass.data();
  [[maybe_unused]] const std::uint8_t* const alive = B.alive.data();
  const double gx = g.x(), gy = g.y(), gz = g.z();
  // Damping: f_k - (a |f_k|) sign(v_k) where v_k != 0 (the same for t with w).
  auto damp = [a](double f, double v) SS_LANES_TARGET {
    const double d = f - a * std::abs(f) * (v > 0 ? 1.0 : -1.0);
    return v != 0 ? d : f;
  };
#pragma omp simd
  for (std::size_t i = i0; i < i1; ++i) {
    const std::size_t k = 3 * i;
    double fx = F[k], fy = F[k + 1], fz = F[k + 2];
    double tx = T[k], ty = T[k + 1], tz = T[k + 2];
    if constexpr (kGravity) {
      const double m = mass[i];
      fx = fx + m * gx;
      fy = fy + m * gy;
      fz = fz + m * gz;
    }
    if constexpr (kDamping) {
      fx = damp(fx, V[k]);
      fy = damp(fy, V[k + 1]);
      fz = damp(fz, V[k + 2]);
      tx = damp(tx, W[k]);
      ty = damp(ty, W[k + 1]);
      tz = damp(tz, W[k + 2]);
    }
    const double sc = inv_mass[i] * dt;
    const double vx = V[k] + fx * sc, vy = V[k + 1] + fy * sc, vz = V[k + 2] + fz * sc;
    const double lx = Lm[k] + tx * dt, ly = Lm[k + 1] + ty * dt, lz = Lm[k + 2] + tz * dt;
    if (kDead && !alive[i]) {
      F[k] = F[k + 1] = F[k + 2] = 0.0;
      T[k] = T[k + 1] = T[k + 2] = 0.0;
      continue;
    }
    F[k] = fx;
    F[k + 1] = fy;
    F[k + 2] = fz;
    T[k] = tx;
    T[k + 1] = ty;
    T[k + 2] = tz;
    V[k] = vx;
    V[k + 1] = vy;
    V[k + 2] = vz;
    X[k] = X[k] + vx * dt;
    X[k + 1] = X[k + 1] + vy * dt;
    X[k + 2] = X[k + 2] + vz * dt;
    Lm[k] = lx;
    Lm[k + 1] = ly;
    Lm[k + 2] = lz;
    const double ii = I[k];
    W[k] = lx * ii;
    W[k + 1] = ly * ii;
    W[k + 2] = lz * ii;
  }
}

// The quaternion (x, y, z, w) normalised as Eigen's normalize() does it (the squared norm as
// (x^2 + z^2) + (y^2 + w^2), each coefficient divided by its square root) into q[0..3].
SS_LANES_TARGET inline __attribute__((always_inline)) void put_normalised(double* q, double x,
                                                                         double y, double z,
                                                                         double w) {
  const double n2 = (x * x + z * z) + (y * y + w * w);
  const double n = std::sqrt(n2);
  const bool on = n2 > 0;
  q[0] = on ? x / n : x;
  q[1] = on ? y / n : y;
  q[2] = on ? z / n : z;
  q[3] = on ? w / n : w;
}

// The rotation increments exp(w dt) of the bodies [i0, i1) into rot (as exp_map): |w dt| and the
// series form in lanes, the sin and cos of the few larger increments one body at a time through
// exp_map itself.
SS_LANES_TARGET void rotation_lanes(const BodyArrays& B, std::size_t i0, std::size_t i1, double dt,
                                    Quat* rot) {
  const double* const W = B.w[0].data();
  double* const Rt = rot[0].coeffs().data();
  alignas(64) double angle[kBodyChunk];
#pragma omp simd
  for (std::size_t i = i0; i < i1; ++i) {
    const std::size_t k = 3 * i, r = 4 * (i - i0);
    const double px = W[k] * dt, py = W[k + 1] * dt, pz = W[k + 2] * dt;
    const double a2 = (px * px + py * py) + pz * pz;
    angle[i - i0] = std::sqrt(a2);
    double c, s;
    half_angle_series(a2, c, s);
    Rt[r] = s * px;
    Rt[r + 1] = s * py;
    Rt[r + 2] = s * pz;
    Rt[r + 3] = c;
  }
  for (std::size_t i = i0; i < i1; ++i)
    if (!(angle[i - i0] < kSeriesAngle) && B.alive[i]) rot[i - i0] = exp_map(B.w[i] * dt);
}

// q <- normalise(rot q) (Eigen's SSE2 quaternion product: two packets and an add-subtract), and
// each body's fastest point |v| + |w| lever into sp; with kDead, a dead body's q is left.
template <bool kDead>
SS_LANES_TARGET void orient_lanes(BodyArrays& B, std::size_t i0, std::size_t i1, const Quat* rot,
                                  const double* lever, double* sp) {
  double* const Q = B.q[0].coeffs().data();
  const double* const Rt = rot[0].coeffs().data();
  const double* const V = B.v[0].data();
  const double* const W = B.w[0].data();
  [[maybe_unused]] const std::uint8_t* const alive = B.alive.data();
#pragma omp simd
  for (std::size_t i = i0; i < i1; ++i) {
    const std::size_t k = 4 * i, r = 4 * (i - i0);
    const double ax = Rt[r], ay = Rt[r + 1], az = Rt[r + 2], aw = Rt[r + 3];
    const double bx = Q[k], by = Q[k + 1], bz = Q[k + 2], bw = Q[k + 3];
    if (!kDead || alive[i])
      put_normalised(Q + k, (aw * bx + ay * bz) - (az * by - ax * bw),
                     (aw * by + ay * bw) + (az * bx - ax * bz),
                     (aw * bz - ay * bx) + (az * bw + ax * by),
                     (aw * bw - ay * by) - (az * bz + ax * bx));
    const std::size_t j = 3 * i;
    const double vn = std::sqrt((V[j] * V[j] + V[j + 1] * V[j + 1]) + V[j + 2] * V[j + 2]);
    const double wn = std::sqrt((W[j] * W[j] + W[j + 1] * W[j + 1]) + W[j + 2] * W[j + 2]);
    sp[i - i0] = vn + wn * lever[i - i0];
  }
}

// The elements of a chunk of point spheres (each body one sphere at its centre, with no rotation
// matrix) placed at their centres, 8 bodies at a time, with the largest displacement ratio
// |x_e - ref_e|^2 / allowance_e^2 into disp2 (kRef false: none; a test in the loop keeps GCC 12
// from vectorising it), the squared norm summed as Eigen's, (x^2 + y^2) + z^2: the same bits as
// place_isotropic and the one-at-a-time displacement (tests/solver/body_lanes_test.cpp). Every
// body of the chunk alive, their elements in a row from the first body's (elements read by an
// index array keep GCC 12 from vectorising). (TC105 clumps one body at a time: GCC 12 fuses the
// rotation matrix's products into multiply-adds in their lane form, against -ffp-contract=off.)
template <bool kRef>
SS_LANES_TARGET void place_point_lanes(BodyArrays& B, ElementArrays& E, std::size_t i0,
                                       std::size_t i1, const Vec3* ref, const double* ia2,
                                       double& disp2) {
  const double* const X = B.x[0].data();
  double* const P = E.pos[0].data();
  const double* const Rf = ref ? ref[0].data() : nullptr;
  const std::size_t eb0 = B.elem_begin[i0];
  double m = disp2;
#pragma omp simd reduction(max : m)
  for (std::size_t i = i0; i < i1; ++i) {
    const std::size_t j = 3 * i, e = eb0 + (i - i0), c = 3 * e;
    const double px = X[j], py = X[j + 1], pz = X[j + 2];
    P[c] = px;
    P[c + 1] = py;
    P[c + 2] = pz;
    if constexpr (kRef) {
      const double dx = px - Rf[c], dy = py - Rf[c + 1], dz = pz - Rf[c + 2];
      const double d = ((dx * dx + dy * dy) + dz * dz) * ia2[e];
      m = m < d ? d : m;
    }
  }
  disp2 = m;
}

// The checks of a chunk's live bodies after they moved, 8 at a time, as the one-at-a-time form
// makes them: a speed not below 1e300 or a position not finite sets bad, the largest speed goes
// into speed (as std::max, body by body), and the speeds into speed_out where asked (0 for a dead
// body, which is not checked).
template <bool kDead>
SS_LANES_TARGET void check_chunk_lanes(const BodyArrays& B, std::size_t i0, std::size_t i1,
                                       const double* spd, double& speed, int& bad,
                                       double* speed_out) {
  const double* const X = B.x[0].data();
  const std::uint8_t* const alive = B.alive.data();
  // Alive as doubles first, and the flag of a wrong body a double too: bytes or ints among the
  // doubles keep GCC 12 from vectorising the checks. A dead body counts as speed 0 (below every
  // speed) and as right.
  alignas(64) double lv[kBodyChunk];
  if constexpr (kDead)
    for (std::size_t i = i0; i < i1; ++i) lv[i - i0] = alive[i] ? 1.0 : 0.0;
  double s = speed, wrong = 0;
#pragma omp simd reduction(max : s, wrong)
  for (std::size_t i = i0; i < i1; ++i) {
    const bool live = !kDead || lv[i - i0] > 0;
    const double sp = spd[i - i0];
    const std::size_t k = 3 * i;
    const double x0 = X[k], x1 = X[k + 1], x2 = X[k + 2];
    // Finite as Eigen's allFinite: x - x is 0 for a finite x, NaN for an infinite or NaN one.
    const bool right = (sp < 1e300) & (x0 - x0 == 0.0) & (x1 - x1 == 0.0) & (x2 - x2 == 0.0);
    const double w = live && !right ? 1.0 : 0.0;
    wrong = wrong < w ? w : wrong;
    const double sl = live ? sp : 0.0;
    s = s < sl ? sl : s;
  }
  speed = s;
  if (wrong > 0) bad = 1;
  if (speed_out)
    for (std::size_t i = i0; i < i1; ++i) speed_out[i] = !kDead || alive[i] ? spd[i - i0] : 0.0;
}
#endif

}  // namespace

int body_parts(const World& w) {
  const int threads = omp_get_max_threads();
  return threads > 1 && w.bodies.size() > static_cast<std::size_t>(kOmpMinBodies) ? threads : 1;
}

bool BodyPartition::fits(const World& w, int n_parts) const {
  return parts == n_parts && bodies == w.bodies.size() && pp_version == w.pp.version &&
         pw_version == w.pw.version && pp_size == w.pp.size() && pw_size == w.pw.size() &&
         lo.size() == static_cast<std::size_t>(parts) + 1;
}

void plan_body_partition(const World& w, int n_parts, BodyPartition& P) {
  const std::size_t n = w.bodies.size();
  const auto parts = static_cast<std::size_t>(std::clamp(n_parts, 1, 65535));
  const std::vector<std::uint32_t>& body = w.elems.body;
  // Work per body: its integration (about as much as kBodyRows rows; a dead body next to
  // nothing) and the rows it is element a of (kernel, law and its side of the sums).
  constexpr double kBodyRows = 8;
  std::vector<double> cost(n);
  for (std::size_t i = 0; i < n; ++i) cost[i] = w.bodies.alive[i] ? kBodyRows : 0.1;
  for (std::size_t p = 0; p < w.pp.size(); ++p) cost[body[w.pp.a[p]]] += 1;
  for (std::size_t p = 0; p < w.pw.size(); ++p) cost[body[w.pw.a[p]]] += 1;
  double total = 0;
  for (double c : cost) total += c;
  P.parts = static_cast<int>(parts);
  P.lo.assign(parts + 1, static_cast<std::uint32_t>(n));
  P.lo[0] = 0;
  P.owner.assign(n, 0);
  double acc = 0;
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // Body i opens part k + 1 once the parts before hold their share of the work.
    while (k + 1 < parts && acc >= total * static_cast<double>(k + 1) / static_cast<double>(parts))
      P.lo[++k] = static_cast<std::uint32_t>(i);
    P.owner[i] = static_cast<std::uint16_t>(k);
    acc += cost[i];
  }
  // Rows per part, in row order: a row goes to the part of each of its bodies (once if both are
  // in one part).
  auto lists = [&](const ContactSet& S, bool wall_set, std::vector<std::uint32_t>& off,
                   std::vector<std::uint32_t>& rows) {
    off.assign(parts + 1, 0);
    auto each = [&](auto&& put) {
      for (std::size_t p = 0; p < S.size(); ++p) {
        const std::uint16_t oa = P.owner[body[S.a[p]]];
        put(oa, p);
        if (!wall_set) {
          const std::uint16_t ob = P.owner[body[S.b[p]]];
          if (ob != oa) put(ob, p);
        }
      }
    };
    each([&](std::uint16_t o, std::size_t) { ++off[o + 1]; });
    for (std::size_t q = 0; q < parts; ++q) off[q + 1] += off[q];
    rows.assign(off[parts], 0);
    std::vector<std::uint32_t> fill(off.begin(), off.end() - 1);
    each([&](std::uint16_t o, std::size_t p) { rows[fill[o]++] = static_cast<std::uint32_t>(p); });
  };
  lists(w.pp, false, P.pp_off, P.pp_rows);
  lists(w.pw, true, P.pw_off, P.pw_rows);
  P.cross_rows.clear();
  for (std::size_t p = 0; p < w.pp.size(); ++p)
    if (P.owner[body[w.pp.a[p]]] != P.owner[body[w.pp.b[p]]])
      P.cross_rows.push_back(static_cast<std::uint32_t>(p));
  P.pp_version = w.pp.version;
  P.pw_version = w.pw.version;
  P.bodies = n;
  P.pp_size = w.pp.size();
  P.pw_size = w.pw.size();
}

std::size_t part_chunk_end(const World& w, const BodyPartition& P, const ContactSet& S,
                           std::size_t begin, std::size_t end) {
  if (end <= begin + 1) return end;
  const std::uint32_t* const body = w.elems.body.data();
  auto owner = [&](std::size_t row) { return P.owner[body[S.a[row]]]; };
  const std::uint16_t part = owner(begin);
  if (owner(end - 1) == part) return end;
  std::size_t lo = begin + 1, hi = end - 1;  // owner(hi) != part
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (owner(mid) == part) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

namespace {

// Part k's side of the crossing rows, asked for ahead. The contact pass (kSums false) runs the
// rows whose element a is its own: it reads b's element and body, which b's part moved, and
// writes the row, which b's part summed. The sums (kSums true) take the rows whose element b is
// their own: they read the row, which a's part wrote, and then move b's body, which a's part read.
template <bool kSums>
void prefetch_crossing(const World& w, const BodyPartition& P, std::size_t k) {
  const ContactSet& S = w.pp;
  const std::uint32_t* const body = w.elems.body.data();
  constexpr int kRow = kSums ? 0 : 1, kBody = kSums ? 1 : 0;  // 0: to read, 1: to write
  for (const std::uint32_t p : P.cross_rows) {
    const std::uint32_t e = S.b[p], bb = body[e];
    if ((kSums ? P.owner[bb] : P.owner[body[S.a[p]]]) != k) continue;
    __builtin_prefetch(&w.elems.pos[e], kBody);
    __builtin_prefetch(&w.bodies.x[bb], kBody);
    __builtin_prefetch(&w.bodies.v[bb], kBody);
    __builtin_prefetch(&w.bodies.w[bb], kBody);
    __builtin_prefetch(&S.touching[p], kRow);
    __builtin_prefetch(&S.force[p], kRow);
    __builtin_prefetch(&S.geom[p].point, kRow);
    if (S.has_couple) __builtin_prefetch(&S.couple[p], kRow);
  }
}

}  // namespace

void prefetch_part_contacts(const World& w, const BodyPartition& P, std::size_t k) {
  prefetch_crossing<false>(w, P, k);
}

namespace {

// Part k's contact sums: its bodies' f and t cleared, then every touching row of its lists added
// to those of its bodies it involves, in row order (the terms and order of scatter_set).
void scatter_part(World& w, const BodyPartition& P, std::size_t k) {
  BodyArrays& B = w.bodies;
  const std::uint32_t lo = P.lo[k], span = P.lo[k + 1] - P.lo[k];
  prefetch_crossing<true>(w, P, k);
  std::fill(B.f.begin() + lo, B.f.begin() + lo + span, Vec3::Zero());
  std::fill(B.t.begin() + lo, B.t.begin() + lo + span, Vec3::Zero());
  auto run = [&](const ContactSet& S, const std::vector<std::uint32_t>& off,
                 const std::vector<std::uint32_t>& rows, bool wall_set) {
    scatter_rows(S, rows.data() + off[k], off[k + 1] - off[k], w.elems.body, B, wall_set, lo, span);
  };
  run(w.pp, P.pp_off, P.pp_rows, false);
  run(w.pw, P.pw_off, P.pw_rows, true);
}

}  // namespace

void scatter_contact_forces(World& w) {
  BodyArrays& B = w.bodies;
  std::fill(B.f.begin(), B.f.end(), Vec3::Zero());
  std::fill(B.t.begin(), B.t.end(), Vec3::Zero());
  scatter_set(w.pp, w.elems.body, B, false);
  scatter_set(w.pw, w.elems.body, B, true);
}

void scatter_contact_forces_by_parts(World& w, const BodyPartition& P) {
  for (std::size_t k = 0; k < static_cast<std::size_t>(P.parts); ++k) scatter_part(w, P, k);
}

BodyStepResult step_bodies(World& w, const BodyStepOptions& o, const std::vector<Vec3>* elem_ref,
                           const std::vector<double>* inv_allow2) {
  BodyArrays& B = w.bodies;
  ElementArrays& E = w.elems;
  const double dt = w.dt;
  const bool gravity = o.gravity.squaredNorm() > 0;
  const bool damping = o.global_damping > 0;
  const bool with_ref = elem_ref && elem_ref->size() == E.size() && inv_allow2 &&
                        inv_allow2->size() == E.size();
  const Vec3* ref = with_ref ? elem_ref->data() : nullptr;
  const double* ia2 = with_ref ? inv_allow2->data() : nullptr;
  const auto n = static_cast<std::size_t>(B.size());
  // A serial pass takes the contact sums from one pass over the rows; a parallel one from each
  // part's own rows (the same terms in the same order per body: the same bits).
  const int parts = body_parts(w);
  const bool parallel = parts > 1;
  BodyPartition own;
  const BodyPartition* part = o.partition;
  if (parallel && !(part && part->fits(w, parts))) {
    plan_body_partition(w, parts, own);
    part = &own;
  }
  if (!parallel) scatter_contact_forces(w);
  const std::size_t n_parts = parallel ? static_cast<std::size_t>(part->parts) : 1;
  double disp2 = 0, speed = 0;
  int bad = 0;
  const ShapeTemplate* tmpl = w.templates.data();
  const std::uint8_t* const asleep = o.asleep;
  double* const speed_out = o.speed;
  [[maybe_unused]] const bool lanes = o.lanes && cpu_has_lanes();
  // A chunk of bodies goes through three passes: forces and the translation; the rotation
  // increments of isotropic bodies (their sin and cos); the orientation and the elements. The
  // arithmetic per body is that of integrate_body, in the same order (bit-identical); split so
  // the long dependent chain of one body (norm, sin, cos, normalisation) overlaps the next one's
  // instead of waiting for it.
#pragma omp parallel reduction(max : disp2, speed) reduction(| : bad) if (parallel)
  {
  const auto tid = static_cast<std::size_t>(omp_get_thread_num());
  const auto nth = static_cast<std::size_t>(omp_get_num_threads());
  const double busy0 = o.thread_busy_s ? omp_get_wtime() : 0.0;
  for (std::size_t pk = tid; pk < n_parts; pk += nth) {
  if (parallel) scatter_part(w, *part, pk);
  const std::size_t lo = parallel ? part->lo[pk] : 0, hi = parallel ? part->lo[pk + 1] : n;
  for (std::size_t i0 = lo; i0 < hi; i0 += kBodyChunk) {
    const std::size_t i1 = std::min(hi, i0 + kBodyChunk);
    Quat rot[kBodyChunk];
#if SS_LANES
    // A chunk whose live bodies are all awake and isotropic (a pile of spheres or clumps, and
    // the bodies that sank from it) runs its translation and orientation 8 bodies at a time.
    // In the same pass: whether they are all point spheres whose elements lie in a row, as in a
    // pile of single spheres (their elements are then placed in lanes too).
    bool plain = lanes, points = true;
    std::size_t dead = 0;
    const std::uint32_t eb0 = B.elem_begin[i0];
    for (std::size_t i = i0; plain && i < i1; ++i) {
      dead += !B.alive[i];
      plain = !B.alive[i] || (B.isotropic[i] && !(asleep && asleep[i]));
      points = points && B.elem_begin[i] == eb0 + (i - i0) && B.elem_count[i] == 1 &&
               !keeps_rotation(B, E.local, E.kind, i);
    }
    // Dead lanes cost as much as live ones: a chunk mostly dead is cheaper one body at a time.
    if (plain && 2 * dead > i1 - i0) plain = false;
    if (plain) {
      alignas(64) double lever[kBodyChunk], spd[kBodyChunk];
      for (std::size_t i = i0; i < i1; ++i) lever[i - i0] = tmpl[B.tmpl[i]].lever_arm;
      // The dead-body test only where there are dead bodies: in every lane it costs 1 to 3 %.
      with_flags(
          [&](auto dead_bodies, auto with_gravity, auto with_damping) {
            constexpr bool kDead = decltype(dead_bodies)::value;
            translate_lanes<kDead, decltype(with_gravity)::value, decltype(with_damping)::value>(
                B, i0, i1, dt, o.gravity, o.global_damping);
            rotation_lanes(B, i0, i1, dt, rot);
            orient_lanes<kDead>(B, i0, i1, rot, lever, spd);
            check_chunk_lanes<kDead>(B, i0, i1, spd, speed, bad, speed_out);
          },
          dead > 0, gravity, damping);
      // The elements: in lanes in a chunk of live point spheres, else one body at a time.
      if (dead == 0 && points) {
        ref ? place_point_lanes<true>(B, E, i0, i1, ref, ia2, disp2)
            : place_point_lanes<false>(B, E, i0, i1, ref, ia2, disp2);
        continue;
      }
      for (std::size_t i = i0; i < i1; ++i) {
        if (!B.alive[i]) continue;  // as the one-at-a-time form: nothing placed or measured
        place_isotropic(B, E, i);
        if (ref) {
          const std::uint32_t e0 = B.elem_begin[i], ne = B.elem_count[i];
          for (std::uint32_t k = 0; k < ne; ++k)
            disp2 = std::max(disp2, (E.pos[e0 + k] - ref[e0 + k]).squaredNorm() * ia2[e0 + k]);
        }
      }
      continue;
    }
#endif
    for (std::size_t i = i0; i < i1; ++i) {
      if (!B.alive[i] || (asleep && asleep[i])) {
        B.f[i].setZero();
        B.t[i].setZero();
        if (speed_out) speed_out[i] = 0;
        continue;
      }
      Vec3 f = B.f[i], t = B.t[i];
      if (gravity) f += B.mass[i] * o.gravity;
      if (damping) local_damping(f, t, B.v[i], B.w[i], o.global_damping);
      B.f[i] = f;
      B.t[i] = t;
      translate_body(B, i, dt);
    }
    for (std::size_t i = i0; i < i1; ++i)
      if (B.alive[i] && B.isotropic[i] && !(asleep && asleep[i])) rot[i - i0] = rotation_increment(B, i, dt);
    for (std::size_t i = i0; i < i1; ++i) {
      if (!B.alive[i]) continue;
      const std::uint32_t e0 = B.elem_begin[i], ne = B.elem_count[i];
      if (asleep && asleep[i]) {
        // A sleeper does not move, but it may have moved since the lists were built: its
        // displacement still decides the next rebuild (with that of the walls).
        if (ref)
          for (std::uint32_t k = 0; k < ne; ++k)
            disp2 = std::max(disp2, (E.pos[e0 + k] - ref[e0 + k]).squaredNorm() * ia2[e0 + k]);
        continue;
      }
      orient_body(B, E, i, dt, rot[i - i0]);
      // Fastest point of the body: |v| + |w| L (L its largest lever arm); NaN or inf is flagged.
      const double sp = B.v[i].norm() + B.w[i].norm() * tmpl[B.tmpl[i]].lever_arm;
      if (!(sp < 1e300) || !B.x[i].allFinite()) bad = 1;
      speed = std::max(speed, sp);
      if (speed_out) speed_out[i] = sp;
      if (ref) {
        for (std::uint32_t k = 0; k < ne; ++k)
          disp2 = std::max(disp2, (E.pos[e0 + k] - ref[e0 + k]).squaredNorm() * ia2[e0 + k]);
      }
    }
  }
  }
  if (o.thread_busy_s) o.thread_busy_s[tid * o.thread_busy_stride] += omp_get_wtime() - busy0;
  }
  BodyStepResult r;
  r.max_ratio2 = ref ? disp2 : -1.0;
  r.max_speed = speed;
  r.finite = bad == 0;
  return r;
}

}  // namespace ss
