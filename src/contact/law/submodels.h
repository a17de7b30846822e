// Contact-law sub-models. A law is one choice per slot (normal, damping, tangential); each
// sub-model states how much per-contact history it needs, and only the chosen ones exist in a
// run. Equations: docs/models.md.
//
// Inputs common to all: overlap delta > 0, normal n (B to A), relative velocity of A with
// respect to B at the contact point, effective mass m*, effective radius R*.
//
// Besides the force, a sub-model answers what the rest of the program asks of it, so that no
// other file compares model names: a normal model its damping ratio for a restitution, its
// elastic energy and the stiffness the time step is sized by; a rolling model the parameters it
// reads (`read`, through a ModelReader) and its rotational stiffness. Hooks a model does not
// declare default to "nothing" (law.cpp).
#pragma once

#include "contact/law/params.h"
#include "contact/law/reader.h"
#include "core/types.h"

#include <cmath>

/// Sub-model functions are small and called once per contact: always inline them into the law.
#if defined(__GNUC__)
#define SS_INLINE inline __attribute__((always_inline))
#else
#define SS_INLINE inline
#endif

namespace ss::law {

// ---------------------------------------------------------------- normal
/// Linear spring (Voigt with the damping slot): F = k_n delta.
struct NormalLinear {
  static constexpr const char* name = "linear";
  static constexpr int history = 0;
  static constexpr double damping_scale = 1.0;
  /// Elastic force and tangent stiffness.
  SS_INLINE static void elastic(const PairParams& p, double delta, double /*r_eff*/, double& fe,
                      double& k) {
    k = p.kn;
    fe = p.kn * delta;
  }
  SS_INLINE static double tangential_stiffness(const PairParams& p, double k, double /*delta*/,
                                     double /*r_eff*/) {
    return p.kt_over_kn * k;
  }
  /// The damping ratio that gives exactly the restitution e with the force-free end of contact.
  static double damping_ratio(double e) { return damping_ratio_no_attraction(e); }
  static double energy(const PairParams& p, double delta, double /*r_eff*/) {
    return 0.5 * p.kn * delta * delta;
  }
  /// Stiffness of a contact carrying the reference force (the time step's k).
  static double step_stiffness(const PairParams& p, double /*r_eff*/, double /*force*/) { return p.kn; }
  /// The stiffness of dt_cr = sqrt(M / K): the particle pair's spring (the DESIGN definition).
  static double critical_stiffness(double k_particle, double /*k_max*/) { return k_particle; }
};

/// Hertz: F = 4/3 E* sqrt(R*) delta^(3/2), tangent stiffness S_n = 2 E* sqrt(R* delta);
/// Mindlin tangential stiffness k_t = 8 G* sqrt(R* delta).
struct NormalHertz {
  static constexpr const char* name = "hertz";
  static constexpr int history = 0;
  static constexpr double damping_scale = 0.9128709291752769;  // sqrt(5/6), Tsuji et al. 1992
  SS_INLINE static void elastic(const PairParams& p, double delta, double r_eff, double& fe, double& k) {
    const double a = std::sqrt(r_eff * delta);
    k = 2.0 * p.e_star * a;
    fe = (2.0 / 3.0) * k * delta;
  }
  SS_INLINE static double tangential_stiffness(const PairParams& p, double /*k*/, double delta,
                                     double r_eff) {
    return 8.0 * p.g_star * std::sqrt(r_eff * delta);
  }
  /// The classic relation (Tsuji's dashpot; the restitution is then approximate, docs/models.md).
  static double damping_ratio(double e) { return ss::damping_ratio(e); }
  static double energy(const PairParams& p, double delta, double r_eff) {
    return 8.0 / 15.0 * p.e_star * std::sqrt(r_eff) * std::pow(delta, 2.5);
  }
  /// Tangent stiffness at force F: delta = (3F / (4 E* sqrt R))^(2/3), S = 2 E* sqrt(R delta).
  static double step_stiffness(const PairParams& p, double r_eff, double force) {
    const double delta = std::pow(3.0 * force / (4.0 * p.e_star * std::sqrt(r_eff)), 2.0 / 3.0);
    return 2.0 * p.e_star * std::sqrt(r_eff * delta);
  }
  /// dt_cr from the stiffest contact at the reference force (there is no single spring).
  static double critical_stiffness(double /*k_particle*/, double k_max) { return k_max; }
};

// ---------------------------------------------------------------- damping
/// No damping: elastic contacts (energy-conservation tests).
struct DampingNone {
  static constexpr const char* name = "none";
  SS_INLINE static double coefficient(const PairParams&, double, double, double) { return 0.0; }
};
/// Viscous dashpot from restitution: c = 2 scale zeta sqrt(m* S_n).
struct DampingViscous {
  static constexpr const char* name = "viscous";
  SS_INLINE static double coefficient(const PairParams& p, double k, double m_eff, double scale) {
    return 2.0 * scale * p.zeta * std::sqrt(m_eff * k);
  }
};

// ---------------------------------------------------------------- lanes
// Each tangential and rolling model also has a lane form (`force_lanes`, `couple_lanes`) for the
// law's vector path (law.cpp, run_law_lanes): the same formula on plain doubles with no branch,
// both sides of a choice computed and one picked, so the compiler runs 8 contacts at once in
// AVX-512 registers. A 3-vector's sums keep Eigen's order, (x + y) + z, and no multiply-add is
// fused, so a lane gives the per-contact form's bits exactly (tests/contact/law_lanes_test.cpp
// checks every combination on random contacts in every regime).

/// One lane's 3-vector.
struct D3 {
  double x, y, z;
};
SS_INLINE D3 operator+(const D3& a, const D3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
SS_INLINE D3 operator-(const D3& a, const D3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
SS_INLINE D3 operator*(double s, const D3& a) { return {s * a.x, s * a.y, s * a.z}; }
SS_INLINE double dot(const D3& a, const D3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
SS_INLINE D3 pick(bool c, const D3& a, const D3& b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}
/// The history re-projection of the per-contact forms (v onto the plane normal to n, its length
/// kept; left as it is when it is zero, and only projected when nothing of it is in the plane).
SS_INLINE D3 onto_plane_keeping_length(const D3& n, const D3& v) {
  const double len2 = dot(v, v);
  const D3 y = v - dot(n, v) * n;
  const double l2 = dot(y, y);
  const double s = std::sqrt(len2 / l2);
  return pick(len2 > 0, pick(l2 > 0, s * y, y), v);
}

// ---------------------------------------------------------------- tangential
/// Frictionless.
struct TangentialNone {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  SS_INLINE static Vec3 force(const PairParams&, const Vec3&, const Vec3&, double, double, double,
                    double*) {
    return Vec3::Zero();
  }
  SS_INLINE static D3 force_lanes(const PairParams&, const D3&, const D3&, double, double, double, D3&) {
    return {0.0, 0.0, 0.0};
  }
};

/// Elastic spring with history xi (the accumulated tangential displacement), re-projected onto
/// the current tangent plane each step with its length kept, and a Coulomb cap mu |F_n| at which
/// the spring is reset to the cap (sliding).
struct TangentialSpring {
  static constexpr const char* name = "spring";
  static constexpr int history = 3;
  SS_INLINE static Vec3 force(const PairParams& p, const Vec3& n, const Vec3& vt, double fn, double kt,
                    double dt, double* h) {
    Vec3 xi(h[0], h[1], h[2]);
    const double len2 = xi.squaredNorm();
    if (len2 > 0) {
      xi -= n * n.dot(xi);  // rotate into the current tangent plane
      const double l2 = xi.squaredNorm();
      if (l2 > 0) xi *= std::sqrt(len2 / l2);
    }
    xi += vt * dt;
    Vec3 ft = -kt * xi;
    const double cap = p.mu * fn;
    const double ft2 = ft.squaredNorm();
    if (ft2 > cap * cap) {
      ft *= cap / std::sqrt(ft2);
      xi = (kt > 0) ? Vec3(-ft / kt) : Vec3(Vec3::Zero());
    }
    h[0] = xi.x();
    h[1] = xi.y();
    h[2] = xi.z();
    return ft;
  }
  /// `force` for one lane; xi is the history, updated in place.
  SS_INLINE static D3 force_lanes(const PairParams& p, const D3& n, const D3& vt, double fn, double kt,
                                  double dt, D3& xi) {
    xi = onto_plane_keeping_length(n, xi) + dt * vt;
    const D3 ft = (-kt) * xi;
    const double cap = p.mu * fn;
    const double ft2 = dot(ft, ft);
    const bool slide = ft2 > cap * cap;
    const D3 capped = (cap / std::sqrt(ft2)) * ft;
    const D3 reset = pick(kt > 0, D3{-capped.x / kt, -capped.y / kt, -capped.z / kt}, D3{0.0, 0.0, 0.0});
    xi = pick(slide, reset, xi);
    return pick(slide, capped, ft);
  }
};

// ---------------------------------------------------------------- rolling
// Rolling sub-models act on the relative rolling velocity w_r = w_rel - (w_rel . n) n with
// w_rel = w_A - w_B, and return the couple on A (B receives its opposite). i_r is the rolling
// inertia of the pair, 1 / (1/I_A + 1/I_B) (I_A against a wall). Ai et al. (2011).

/// No rolling resistance.
struct RollingNone {
  static constexpr const char* name = "none";
  static constexpr int history = 0;
  static constexpr bool has_couple = false;  ///< no per-contact couple array
  SS_INLINE static Vec3 couple(const PairParams&, const Vec3&, const Vec3&, double, double, double, double,
                     double, double*) {
    return Vec3::Zero();
  }
  SS_INLINE static D3 couple_lanes(const PairParams&, const D3&, const D3&, double, double, double,
                                   double, double, D3&) {
    return {0.0, 0.0, 0.0};
  }
};

/// Type A, constant torque: M = -mu_r R* F_n w_r / |w_r|, limited so that it cannot reverse the
/// rolling velocity within one step (|M| <= i_r |w_r| / dt): the rotation stops, it does not
/// oscillate.
struct RollingConstantTorque {
  static constexpr const char* name = "constant_torque";
  static constexpr int history = 0;
  static constexpr bool has_couple = true;
  static void read(ModelReader& r, PairParams& p) {
    p.mu_r = r.pair_number("rolling_friction", Bounds::closed(0, 10));
  }
  SS_INLINE static Vec3 couple(const PairParams& p, const Vec3& /*n*/, const Vec3& wr, double fn,
                     double r_eff, double /*kn*/, double i_r, double dt, double*) {
    const double w = wr.norm();
    if (w <= 0) return Vec3::Zero();
    const double m = std::min(p.mu_r * r_eff * fn, i_r * w / dt);
    return -m / w * wr;
  }
  SS_INLINE static D3 couple_lanes(const PairParams& p, const D3& /*n*/, const D3& wr, double fn,
                                   double r_eff, double /*kn*/, double i_r, double dt, D3&) {
    const double w = std::sqrt(dot(wr, wr));
    const double m = std::min(p.mu_r * r_eff * fn, i_r * w / dt);
    return pick(w <= 0, D3{0.0, 0.0, 0.0}, (-m / w) * wr);
  }
};

/// Type C, elastic-plastic spring-dashpot (EPSD): spring torque M_k += -k_r w_r dt with
/// k_r = 2.25 k_n mu_r^2 R*^2, capped at M_m = mu_r R* |F_n| (full mobilisation); viscous part
/// -C_r w_r with C_r = eta_r 2 sqrt(i_r k_r), only below the cap. The stored torque (history, 3
/// doubles) is re-projected onto the tangent plane, length kept, when the normal turns.
struct RollingEpsd {
  static constexpr const char* name = "epsd";
  static constexpr int history = 3;
  static constexpr bool has_couple = true;
  /// Ai et al. (2011) use eta_r = 0.3.
  static void read(ModelReader& r, PairParams& p) {
    p.mu_r = r.pair_number("rolling_friction", Bounds::closed(0, 10));
    p.eta_r = r.law_number("rolling_damping", 0.3, Bounds::closed(0, 1));
  }
  /// k_r, the spring that limits the time step with the pair's rolling inertia.
  static double rotational_stiffness(const PairParams& p, double kn, double r_eff) {
    return 2.25 * kn * p.mu_r * p.mu_r * r_eff * r_eff;
  }
  SS_INLINE static Vec3 couple(const PairParams& p, const Vec3& n, const Vec3& wr, double fn, double r_eff,
                     double kn, double i_r, double dt, double* h) {
    Vec3 mk(h[0], h[1], h[2]);
    const double len2 = mk.squaredNorm();
    if (len2 > 0) {
      mk -= n * n.dot(mk);
      const double l2 = mk.squaredNorm();
      if (l2 > 0) mk *= std::sqrt(len2 / l2);
    }
    const double kr = rotational_stiffness(p, kn, r_eff);
    mk -= kr * dt * wr;
    const double mm = p.mu_r * r_eff * fn;
    Vec3 m;
    const double mk2 = mk.squaredNorm();
    if (mk2 >= mm * mm) {
      if (mk2 > 0) mk *= mm / std::sqrt(mk2);
      m = mk;  // full mobilisation: no damping
    } else {
      m = mk - p.eta_r * 2.0 * std::sqrt(i_r * kr) * wr;
    }
    h[0] = mk.x();
    h[1] = mk.y();
    h[2] = mk.z();
    return m;
  }
  /// `couple` for one lane; mk is the history, updated in place.
  SS_INLINE static D3 couple_lanes(const PairParams& p, const D3& n, const D3& wr, double fn,
                                   double r_eff, double kn, double i_r, double dt, D3& mk) {
    const double kr = rotational_stiffness(p, kn, r_eff);
    mk = onto_plane_keeping_length(n, mk) - (kr * dt) * wr;
    const double mm = p.mu_r * r_eff * fn;
    const double mk2 = dot(mk, mk);
    const bool full = mk2 >= mm * mm;  // full mobilisation: the cap, no damping
    const D3 capped = pick(mk2 > 0, (mm / std::sqrt(mk2)) * mk, mk);
    const D3 damped = mk - (p.eta_r * 2.0 * std::sqrt(i_r * kr)) * wr;
    mk = pick(full, capped, mk);
    return pick(full, capped, damped);
  }
};

}  // namespace ss::law
