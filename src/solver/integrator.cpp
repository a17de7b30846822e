#include "solver/integrator.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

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

inline Quat exp_map(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-12) {
    Quat r(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    return r.normalized();
  }
  const double s = std::sin(0.5 * a) / a;
  return Quat(std::cos(0.5 * a), s * phi.x(), s * phi.y(), s * phi.z());
}

}  // namespace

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

// `rot`: the rotation increment of an isotropic body (ignored for the others).
inline void orient_body(BodyArrays& B, ElementArrays& E, std::size_t i, double dt, const Quat& rot) {
  const std::uint32_t e0 = B.elem_begin[i], ne = B.elem_count[i];
  if (B.isotropic[i]) {
    B.q[i] = rot * B.q[i];
    B.q[i].normalize();
    // A single element at the centre of mass needs no rotation matrix for its position; only
    // the kernels of a non-sphere element (a potential, level set or hull body) read it.
    if (ne == 1 && E.local[e0].isZero(0.0)) {
      E.pos[e0] = B.x[i];
      if (E.kind[e0] != kElemSphere) B.R[i] = B.q[i].toRotationMatrix();
      return;
    }
    const Mat3 R = B.q[i].toRotationMatrix();
    B.R[i] = R;
    for (std::uint32_t k = 0; k < ne; ++k) E.pos[e0 + k] = B.x[i] + R * E.local[e0 + k];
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

// One set's rows added to the sums of both bodies of each touching row, in row order.
void scatter_set(const ContactSet& S, const std::vector<std::uint32_t>& elem_body, BodyArrays& B,
                 bool wall_set) {
  const std::uint8_t* const touching = S.touching.data();
  const Vec3* const force = S.force.data();
  const ContactGeom* const geom = S.geom.data();
  const Vec3* const couple = S.has_couple ? S.couple.data() : nullptr;
  const std::uint32_t* const ea = S.a.data();
  const std::uint32_t* const eb = S.b.data();
  const std::uint32_t* const body = elem_body.data();
  const Vec3* const x = B.x.data();
  Vec3* const f = B.f.data();
  Vec3* const t = B.t.data();
  const std::size_t n = S.size();
  for (std::size_t p = 0; p < n; ++p) {
    if (!touching[p]) continue;
    const Vec3& F = force[p];
    const Vec3& P = geom[p].point;
    const std::uint32_t ia = body[ea[p]];
    f[ia] += F;
    t[ia] += (P - x[ia]).cross(F);
    if (couple) t[ia] += couple[p];
    if (wall_set) continue;
    const std::uint32_t ib = body[eb[p]];
    f[ib] -= F;
    t[ib] -= (P - x[ib]).cross(F);
    if (couple) t[ib] -= couple[p];
  }
}

}  // namespace

void scatter_contact_forces(World& w) {
  BodyArrays& B = w.bodies;
  std::fill(B.f.begin(), B.f.end(), Vec3::Zero());
  std::fill(B.t.begin(), B.t.end(), Vec3::Zero());
  if (w.pp.gather_offset.size() == B.size() + 1) scatter_set(w.pp, w.elems.body, B, false);
  if (w.pw.gather_offset.size() == B.size() + 1) scatter_set(w.pw, w.elems.body, B, true);
}

BodyStepResult step_bodies(World& w, const BodyStepOptions& o, const std::vector<Vec3>* elem_ref,
                           const std::vector<double>* inv_allow2) {
  BodyArrays& B = w.bodies;
  ElementArrays& E = w.elems;
  const double dt = w.dt;
  const bool pp_ok = w.pp.gather_offset.size() == B.size() + 1;
  const bool pw_ok = w.pw.gather_offset.size() == B.size() + 1;
  const bool gravity = o.gravity.squaredNorm() > 0;
  const bool damping = o.global_damping > 0;
  const bool with_ref = elem_ref && elem_ref->size() == E.size() && inv_allow2 &&
                        inv_allow2->size() == E.size();
  const Vec3* ref = with_ref ? elem_ref->data() : nullptr;
  const double* ia2 = with_ref ? inv_allow2->data() : nullptr;
  const auto n = static_cast<std::ptrdiff_t>(B.size());
  const std::ptrdiff_t n_chunks = (n + kBodyChunk - 1) / kBodyChunk;
  // A serial pass takes the contact sums from one pass over the rows (the same bits as the
  // per-body gather a parallel pass needs, read in order); the same test decides both.
  const bool parallel = n > kOmpMinBodies && omp_get_max_threads() > 1;
  if (!parallel) scatter_contact_forces(w);
  double disp2 = 0, speed = 0;
  int bad = 0;
  const ShapeTemplate* tmpl = w.templates.data();
  const std::uint8_t* const asleep = o.asleep;
  double* const speed_out = o.speed;
  // A chunk of bodies goes through three passes: forces and the translation; the rotation
  // increments of isotropic bodies (their sin and cos); the orientation and the elements. The
  // arithmetic per body is that of integrate_body, in the same order (bit-identical); split so
  // the long dependent chain of one body (norm, sin, cos, normalisation) overlaps the next one's
  // instead of waiting for it.
#pragma omp parallel for schedule(dynamic, 1) reduction(max : disp2, speed) reduction(| : bad) \
    if (parallel)
  for (std::ptrdiff_t c = 0; c < n_chunks; ++c) {
    const std::size_t i0 = static_cast<std::size_t>(c) * kBodyChunk;
    const std::size_t i1 = std::min(static_cast<std::size_t>(n), i0 + kBodyChunk);
    Quat rot[kBodyChunk];
    for (std::size_t i = i0; i < i1; ++i) {
      if (!B.alive[i] || (asleep && asleep[i])) {
        B.f[i].setZero();
        B.t[i].setZero();
        if (speed_out) speed_out[i] = 0;
        continue;
      }
      Vec3 f, t;
      if (!parallel) {
        f = B.f[i];
        t = B.t[i];
      } else {
        gather_body(w, i, pp_ok, pw_ok, f, t);
      }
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
  BodyStepResult r;
  r.max_ratio2 = ref ? disp2 : -1.0;
  r.max_speed = speed;
  r.finite = bad == 0;
  return r;
}

}  // namespace ss
