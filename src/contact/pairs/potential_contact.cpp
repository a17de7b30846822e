#include "contact/pairs/potential_contact.h"

#include "contact/mesh_query.h"
#include "core/chol3.h"
#include "core/lanes.h"

#if SS_LANES
#include <immintrin.h>
#endif

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

namespace ss::pairs {

void pose_potential(const PotentialGeometry& g, const Vec3& x, const Mat3& Rm, WorldPotential& P) {
  P.n = static_cast<int>(g.normals.size());
  for (int i = 0; i < P.n; ++i) {
    P.nrm[i] = Rm * g.normals[static_cast<std::size_t>(i)];
    P.d[i] = g.offsets[static_cast<std::size_t>(i)] + P.nrm[i].dot(x);
  }
  P.r = g.r;
  P.k = g.k;
  P.R = g.R;
  P.o = x + Rm * g.o;
  P.centre = x;
  P.bound = g.bound_radius;
  P.curv = g.curvature_radius;
  P.tol = g.solve_tolerance;
  P.nv = P.ne = 0;
  if (g.k == 0.0 && P.n > 0) {
    P.nv = static_cast<int>(std::min<std::size_t>(g.vertices.size(), kMaxPotentialVertices));
    for (int i = 0; i < P.nv; ++i) P.vert[i] = x + Rm * g.vertices[static_cast<std::size_t>(i)];
    P.ne = static_cast<int>(std::min<std::size_t>(g.edges.size(), kMaxPotentialEdges));
    for (int e = 0; e < P.ne; ++e)
      for (int k = 0; k < 2; ++k)
        P.edge[e][k] = static_cast<std::uint8_t>(g.edges[static_cast<std::size_t>(e)][k]);
  }
}

WorldPotential posed_potential(const PotentialGeometry& g, const Vec3& x, const Mat3& Rm) {
  WorldPotential P;
  pose_potential(g, x, Rm, P);
  return P;
}

void pose_sphere_potential(const Vec3& c, double r, WorldPotential& P) {
  P.n = 0;
  P.r = 0;
  P.k = 1;
  P.R = r;
  P.o = c;
  P.centre = c;
  P.bound = r;
  P.curv = r;
  P.tol = 0;  // no tolerance of its own: a pair with a potential takes the potential's
  P.nv = P.ne = 0;
}

WorldPotential sphere_potential(const Vec3& c, double r) {
  WorldPotential P;
  pose_sphere_potential(c, r, P);
  return P;
}

double potential_line_root(const WorldPotential& P, const Vec3& x0, const Vec3& u) {
  // Along the line f is convex and piecewise quadratic in s:
  //   phi(s) = (1 - k) [sum_i <a_i + s b_i>^2 - r^2] + k [|u|^2 s^2 + 2 (dy . u) s + |dy|^2 - R^2],
  //   a_i = n_i . x0 - d_i,  b_i = n_i . u,  dy = x0 - o.
  // Plane i's term switches on or off where a_i + s b_i changes sign, at t_i = -a_i / b_i. With
  // phi(0) < 0 the root s > 0 is unique: the switch points are walked in increasing order until
  // phi is >= 0 at one, and the root is that of the quadratic of the piece before it. One pass
  // over the planes instead of a Newton iteration's evaluation per step.
  const double k = P.k, w = 1.0 - k;
  const Vec3 dy = x0 - P.o;
  const double q2 = k * u.squaredNorm(), q1 = 2.0 * k * dy.dot(u),
               q0 = k * (dy.squaredNorm() - P.R * P.R) - w * P.r * P.r;
  double a[kMaxPotentialPlanes], b[kMaxPotentialPlanes], t[kMaxPotentialPlanes];
  int at[kMaxPotentialPlanes];
  double A = q2, B = q1, C = q0;  // the piece just after s = 0
  // Plane i's term (1 - k) <a_i + s b_i>^2 added to the piece's coefficients with weight c
  // (w on, -w off).
  auto add_term = [&](int i, double c) {
    A += c * b[i] * b[i];
    B += 2.0 * c * a[i] * b[i];
    C += c * a[i] * a[i];
  };
  int nt = 0;
  for (int i = 0; i < P.n; ++i) {
    a[i] = P.nrm[i].dot(x0) - P.d[i];
    b[i] = P.nrm[i].dot(u);
    if (a[i] > 0 || (a[i] == 0 && b[i] > 0)) add_term(i, w);
    if ((a[i] > 0 && b[i] < 0) || (a[i] < 0 && b[i] > 0)) {  // switches at some s > 0
      const double ti = -a[i] / b[i];
      int j = nt++;
      for (; j > 0 && t[j - 1] > ti; --j) {
        t[j] = t[j - 1];
        at[j] = at[j - 1];
      }
      t[j] = ti;
      at[j] = i;
    }
  }
  if (!(C < 0)) return 0.0;  // x0 is not inside
  double lo = 0, hi = -1;    // hi < 0: the last piece, unbounded
  for (int j = 0; j < nt; ++j) {
    const double s = t[j];
    if ((A * s + B) * s + C >= 0) {
      hi = s;
      break;
    }
    const int i = at[j];
    add_term(i, b[i] > 0 ? w : -w);  // b_i > 0: the term switches on; b_i < 0: off
    lo = s;
  }
  // Past a switch point (lo > 0) the piece's coefficients are summed again from its own active
  // planes, so that no switched-off term is left as a rounding residue; any s inside the piece
  // has its active planes (beyond the last switch point, any s > lo). In the first piece (most
  // contacts) the sums above already are exactly those.
  if (lo > 0) {
    const double mid = hi >= 0 ? 0.5 * (lo + hi) : 2.0 * lo;
    A = q2;
    B = q1;
    C = q0;
    for (int i = 0; i < P.n; ++i)
      if (a[i] + mid * b[i] > 0) add_term(i, w);
  }
  // The larger root of A s^2 + B s + C, in the form without cancellation for the sign of B, kept
  // within the piece against rounding.
  double s;
  if (A > 0) {
    const double sq = std::sqrt(std::max(B * B - 4.0 * A * C, 0.0));
    s = B < 0 ? (sq - B) / (2.0 * A) : (B + sq > 0 ? -2.0 * C / (B + sq) : 0.0);
  } else {
    s = B > 0 ? -C / B : lo;
  }
  s = std::max(s, lo);
  if (hi >= 0) s = std::min(s, hi);
  return s;
}

namespace {

/// Solves H p = -g with H symmetric positive semi-definite (regularised when singular).
Vec3 newton_step(const Mat3& H, const Vec3& g) {
  double mu = 0;
  const double scale = std::max(H.trace(), 1e-300);
  for (int t = 0; t < 8; ++t) {
    Eigen::LDLT<Mat3> ldlt(H + mu * Mat3::Identity());
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
      const Vec3 p = ldlt.solve(-g);
      if (p.allFinite() && p.dot(g) < 0) return p;
    }
    mu = mu == 0 ? 1e-10 * scale : mu * 100.0;
  }
  return -g / scale;
}

struct Inner {
  Vec3 x;
  double fA = 0, fB = 0;
  Vec3 gA, gB;
  Mat3 H;  // (1 - w) H_A + w H_B
};

/// Minimises (1 - w) f_A + w f_B from in.x; returns false when it ran out of iterations.
bool inner_min(const WorldPotential& A, const WorldPotential& B, double w, double L, Inner& in,
               std::uint64_t& iters) {
  Mat3 HA, HB;
  auto eval = [&](const Vec3& x) {
    in.fA = A.eval(x, &in.gA, &HA);
    in.fB = B.eval(x, &in.gB, &HB);
    in.H = (1 - w) * HA + w * HB;
    return (1 - w) * in.fA + w * in.fB;
  };
  double h = eval(in.x);
  for (int it = 0; it < 60; ++it) {
    ++iters;
    const Vec3 g = (1 - w) * in.gA + w * in.gB;
    if (g.norm() <= 1e-13 * L) return true;
    const Vec3 p = newton_step(in.H, g);
    const double slope = g.dot(p);
    double t = 1;
    Vec3 xn = in.x + p;
    Inner save = in;
    double hn = eval(xn);
    while (!(hn <= h + 1e-4 * t * slope) && t > 1e-12) {
      t *= 0.5;
      xn = in.x + t * p;
      hn = eval(xn);
    }
    if (!(hn <= h + 1e-4 * t * slope)) {  // no decrease possible: at the minimum to round-off
      in = save;
      return true;
    }
    in.x = xn;
    const double step = t * p.norm();
    h = hn;
    if (step <= 1e-14 * L) return true;
  }
  return false;
}

enum class Solve { kOverlap, kApart, kFailed };

/// The outer loop; pure = bisection only (fallback).
Solve common_point(const WorldPotential& A, const WorldPotential& B, double L, double w0,
                   const Vec3& x0, bool pure, Inner& in, double& w, PotentialStats& st) {
  double lo = 0, hi = 1;
  w = std::clamp(w0, 0.0, 1.0);
  in.x = x0;
  const double ftol = 1e-12 * L * L;
  bool tried0 = false, tried1 = false;
  for (int it = 0; it < (pure ? 80 : 40); ++it) {
    if (!inner_min(A, B, w, L, in, st.iterations) && !pure) return Solve::kFailed;
    const double D = in.fB - in.fA;
    const double dual = (1 - w) * in.fA + w * in.fB;
    if (dual > ftol) return Solve::kApart;  // weak duality: min max >= dual > 0
    if (std::max(in.fA, in.fB) >= 0 && std::abs(D) <= ftol) return Solve::kApart;
    if (std::abs(D) <= ftol) return Solve::kOverlap;
    if (w == 0.0 && D <= 0) return Solve::kOverlap;  // A's minimiser lies in B's interior
    if (w == 1.0 && D >= 0) return Solve::kOverlap;
    if (D > 0)
      lo = w;
    else
      hi = w;
    if (hi - lo <= 1e-15) return Solve::kOverlap;
    double wn = 0.5 * (lo + hi);
    if (!pure) {
      const Vec3 u = in.gB - in.gA;
      Eigen::LDLT<Mat3> ldlt(in.H);
      const Vec3 z = ldlt.solve(u);
      const double dD = -u.dot(z);
      if (dD < 0 && std::isfinite(dD)) {
        const double wt = w - D / dD;
        if (wt > lo && wt < hi)
          wn = wt;
        else if (wt <= lo && lo == 0.0 && !tried0) {
          wn = 0.0;
          tried0 = true;
        } else if (wt >= hi && hi == 1.0 && !tried1) {
          wn = 1.0;
          tried1 = true;
        }
      }
    }
    w = wn;
  }
  return pure && std::max(in.fA, in.fB) < 0 ? Solve::kOverlap : Solve::kFailed;
}


/// The stopping tests of the warm-started Newton solves, from the tolerances of the bodies
/// involved (the larger; a sphere posed as a potential has none, 0): a step below `step` L, and a
/// weight or multiplier step below `weight` (relative to the multiplier for walls).
struct SolveTol {
  double step, weight;
};
SolveTol solve_tol(double ta, double tb = 0) {
  const double t = std::max(ta, tb) > 0 ? std::max(ta, tb) : kPotentialSolveTolerance;
  return {t, std::max(1e-9, 10.0 * t)};
}

/// Warm-started Newton on the optimality system of min_x max(f_A, f_B) in (x, w) jointly:
///   F1 = (1 - w) g_A + w g_B = 0,  F2 = f_B - f_A = 0,
///   J = [[H_w, u], [u^T, 0]], u = g_B - g_A (one Cholesky of the 3x3 H_w per iteration).
/// Each iterate also gives a separation certificate: (1 - w) f_A + w f_B is strongly convex with
/// modulus m = 2 ((1 - w) k_A + w k_B) (H >= 2 k I), so its minimum is at least
/// h(x) - |grad h(x)|^2 / (2 m); when that is positive the bodies are apart (weak duality).
/// Returns kFailed (the caller runs the nested solve) when w leaves (0, 1), H_w is not positive
/// definite (k = 0 with fewer than three active planes), or 12 iterations do not converge.
Solve kkt_newton(const WorldPotential& A, const WorldPotential& B, double L, Inner& in, double& w,
                 std::uint64_t& iters, bool* certified = nullptr) {
  const SolveTol tol = solve_tol(A.tol, B.tol);
  Mat3 HA, HB;
  for (int it = 0; it < 12; ++it) {
    ++iters;
    in.fA = A.eval(in.x, &in.gA, &HA);
    in.fB = B.eval(in.x, &in.gB, &HB);
    in.H = (1 - w) * HA + w * HB;
    const Vec3 F1 = (1 - w) * in.gA + w * in.gB;
    const double F2 = in.fB - in.fA;
    const double m = 2.0 * ((1.0 - w) * A.k + w * B.k);
    if (m > 0) {
      const double lower = (1 - w) * in.fA + w * in.fB - F1.squaredNorm() / (2.0 * m);
      if (lower > 1e-12 * L * L) {
        if (certified) *certified = true;
        return Solve::kApart;
      }
    }
    const Vec3 u = in.gB - in.gA;
    const Chol3 llt(in.H);  // Eigen's LLT, inline (core/chol3.h)
    if (!llt.ok) return Solve::kFailed;
    const Vec3 hF = llt.solve(F1), hu = llt.solve(u);
    const double s = u.dot(hu);
    if (!(s > 0) || !std::isfinite(s)) return Solve::kFailed;
    const double dw = (F2 - u.dot(hF)) / s;
    const Vec3 p = -(hF + hu * dw);
    const double wn = w + dw;
    if (!(wn > 0 && wn < 1) || !p.allFinite()) return Solve::kFailed;
    in.x += p;
    w = wn;
    // Accepted once the step is below tol L: the iteration converges quadratically near the
    // solution (f is piecewise quadratic, its Hessian piecewise constant), so the error left
    // after a step p is of order |p|^2 / L.
    if (p.norm() <= tol.step * L && std::abs(dw) <= tol.weight) {
      // Values and gradients at the final point (the caller needs no Hessian).
      in.fA = A.eval(in.x, &in.gA);
      in.fB = B.eval(in.x, &in.gB);
      return std::max(in.fA, in.fB) < 0 ? Solve::kOverlap : Solve::kApart;
    }
  }
  return Solve::kFailed;
}

}  // namespace

namespace {

/// The soft maximum of overlaps used by the k = 0 models: U = k_n Delta^2 / 2 with
/// Delta^2 = S_4 / S_2, S_p = sum_i psi_i delta_i^p over the features i (vertex spheres, edge
/// crossings) with overlap delta_i > 0 and weight psi_i in (0, 1]. The contact is U's gradient:
/// force k_n Delta sum_i w_i n_i with w_i = psi_i d Delta / d delta_i, at sum w_i m_i / sum w_i.
struct SoftMax {
  static constexpr int kMax = 256;
  int n = 0;
  double d[kMax], psi[kMax];
  Vec3 nrm[kMax], mid[kMax];
  double dmax = 0;
  void add(double delta, double weight, const Vec3& normal, const Vec3& middle) {
    if (!(delta > 0) || !(weight > 0) || n == kMax) return;
    d[n] = delta;
    psi[n] = weight;
    nrm[n] = normal;
    mid[n] = middle;
    dmax = std::max(dmax, delta);
    ++n;
  }
  /// rel_cut: features shallower than rel_cut[0] dmax are left out, and their weight ramps up to
  /// full at rel_cut[1] dmax (both 0: all features at full weight).
  bool finish(ContactGeom& g, double r_eff, double cut0 = 0, double cut1 = 0) {
    double S2 = 0, S4 = 0;
    for (int i = 0; i < n; ++i) {
      if (cut1 > 0) psi[i] *= ramp01((d[i] / dmax - cut0) / (cut1 - cut0));
      const double d2 = d[i] * d[i];
      S2 += psi[i] * d2;
      S4 += psi[i] * d2 * d2;
    }
    if (!(S2 > 0)) return false;
    const double D = std::sqrt(S4 / S2);
    // d Delta / d delta_i = (4 delta^3 S2 - 2 delta S4) / (2 Delta S2^2).
    const double c3 = 2.0 / (D * S2), c1 = -S4 / (D * S2 * S2);
    Vec3 F = Vec3::Zero(), P = Vec3::Zero();
    double W = 0;
    for (int i = 0; i < n; ++i) {
      const double wi = psi[i] * d[i] * (c3 * d[i] * d[i] + c1);
      F += wi * nrm[i];
      W += wi;
      P += wi * mid[i];
    }
    const double fn = F.norm();
    if (!(W > 0) || !(fn > 0)) return false;
    g.normal = F / fn;
    g.overlap = D * fn;
    g.point = P / W;
    g.r_eff = r_eff;
    return true;
  }
  static double ramp01(double u) {
    u = std::clamp(u, 0.0, 1.0);
    return u * u * (3.0 - 2.0 * u);
  }
};

/// Feature pairs of two k = 0 bodies shallower than kFeatureCut0 times the deepest are left
/// out, and ramp up to full weight at kFeatureCut1 times the deepest: a shallow feature next to
/// a deep one (an edge's far end just reaching the other body's rounded edge) would otherwise
/// pull the soft maximum down and tilt its normal.
constexpr double kFeatureCut0 = 0.15, kFeatureCut1 = 0.3;

/// C1 ramp: 0 for u <= 0, 1 for u >= 1.
double ramp(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

/// Distance of x to the inner polytope of a k = 0 potential in the metric of f (the Euclidean
/// distance for orthogonal planes): D = sqrt(f + r^2), and its unit gradient.
double polytope_distance(const WorldPotential& P, const Vec3& x, Vec3& dir) {
  Vec3 gr;
  const double f = P.eval(x, &gr);
  const double D = std::sqrt(std::max(f + P.r * P.r, 0.0));
  const double gn = gr.norm();
  dir = gn > 0 ? Vec3(gr / gn) : Vec3::Zero();
  return D;
}

/// Two k = 0 potentials (rounded polytopes): the features are each body's vertex spheres
/// against the other body (delta = r_A + r_B - D_other(v)) and crossing edge pairs
/// (delta = r_A + r_B - |p_A - p_B|, closest points p of the two edges), the latter weighted
/// down to 0 as the closest point reaches an edge's end (where the vertex term takes over) or the
/// edges turn parallel (where the vertex terms of the overlap's corners carry the contact).
bool feature_pair_contact(const WorldPotential& A, const WorldPotential& B, ContactGeom& g) {
  SoftMax sm;
  const double rr = A.r + B.r;
  for (int i = 0; i < A.nv; ++i) {
    Vec3 dir;
    const double D = polytope_distance(B, A.vert[i], dir);
    const double delta = rr - D;
    if (delta > 0 && dir.squaredNorm() > 0)
      sm.add(delta, 1.0, dir, A.vert[i] - dir * (A.r - 0.5 * delta));
  }
  for (int j = 0; j < B.nv; ++j) {
    Vec3 dir;
    const double D = polytope_distance(A, B.vert[j], dir);
    const double delta = rr - D;
    if (delta > 0 && dir.squaredNorm() > 0)  // normal from B to A: -dir
      sm.add(delta, 1.0, -dir, B.vert[j] - dir * (B.r - 0.5 * delta));
  }
  constexpr double kEnd = 0.1;  // fraction of an edge over which its term fades at each end
  for (int a = 0; a < A.ne; ++a) {
    const Vec3 p1 = A.vert[A.edge[a][0]], d1 = A.vert[A.edge[a][1]] - p1;
    const double aa = d1.squaredNorm();
    for (int b = 0; b < B.ne; ++b) {
      const Vec3 p2 = B.vert[B.edge[b][0]], d2 = B.vert[B.edge[b][1]] - p2;
      const double ee = d2.squaredNorm();
      const Vec3 r = p1 - p2;
      const double bb = d1.dot(d2), cc = d1.dot(r), ff = d2.dot(r);
      const double den = aa * ee - bb * bb;  // |d1 x d2|^2
      const double sin2 = den / (aa * ee);
      if (!(sin2 > 0.01)) continue;          // nearly parallel: no crossing term
      double s = std::clamp((bb * ff - cc * ee) / den, 0.0, 1.0);
      double t = (bb * s + ff) / ee;
      if (t < 0) {
        t = 0;
        s = std::clamp(-cc / aa, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((bb - cc) / aa, 0.0, 1.0);
      }
      const Vec3 pa = p1 + s * d1, pb = p2 + t * d2, e = pa - pb;
      const double dist = e.norm();
      const double delta = rr - dist;
      if (!(delta > 0) || !(dist > 0)) continue;
      const double psi = ramp(std::min(s, 1 - s) / kEnd) * ramp(std::min(t, 1 - t) / kEnd) *
                         ramp((std::sqrt(sin2) - 0.1) / 0.2);
      const Vec3 n = e / dist;
      sm.add(delta, psi, n, pb + n * (B.r - 0.5 * delta));
    }
  }
  return sm.finish(g, A.curv * B.curv / (A.curv + B.curv), kFeatureCut0, kFeatureCut1);
}

}  // namespace

namespace {

// What a pair's solve reads of a side: a posed WorldPotential, or a PotentialPose (posed in the
// lanes, or whole on demand).
inline const Vec3& centre_of(const WorldPotential* P) { return P->centre; }
inline double bound_of(const WorldPotential* P) { return P->bound; }
inline double tol_of(const WorldPotential* P) { return P->tol; }
inline int planes_of(const WorldPotential* P) { return P->n; }
inline double curv_of(const WorldPotential* P) { return P->curv; }
inline bool features_of(const WorldPotential* P) { return P->nv > 0; }
inline const Vec3& centre_of(const PotentialPose& P) { return P.x; }  // pose_potential: centre = x
inline double bound_of(const PotentialPose& P) { return P.g->bound_radius; }
inline double tol_of(const PotentialPose& P) { return P.g->solve_tolerance; }
inline int planes_of(const PotentialPose& P) { return static_cast<int>(P.g->normals.size()); }
inline double curv_of(const PotentialPose& P) { return P.g->curvature_radius; }
// pose_potential gives a k = 0 body its polytope's vertices (nv > 0).
inline bool features_of(const PotentialPose& P) {
  return P.g->k == 0.0 && !P.g->normals.empty() && !P.g->vertices.empty();
}

/// potential_pair up to its iterative solve: true (and `done` the pair's result) when the
/// bounding spheres or the features of two k = 0 bodies settle it (`features()`, which needs both
/// bodies posed whole); false when the KKT Newton is to run from `in.x` and `w` (set here, with L
/// and the cold start).
template <class ASide, class BSide, class Features>
bool pair_prologue(const ASide& A, const BSide& B, Features&& features, PairWarm& warm,
                   PotentialStats& st, bool& done, double& L, Vec3& cold_x, Inner& in, double& w) {
  const Vec3 dc = centre_of(A) - centre_of(B);
  const double ba = bound_of(A), bb = bound_of(B), rs = ba + bb;
  warm.certified = false;
  if (dc.squaredNorm() >= rs * rs) {  // bounding spheres apart
    warm.w = 0;
    done = false;
    return true;
  }
  if (features_of(A) && features_of(B)) {  // two rounded polytopes (k = 0): features, no iteration
    ++st.solves;
    warm.w = 0;
    done = features();
    return true;
  }
  ++st.solves;
  L = std::max(ba, bb);
  cold_x = centre_of(B) + dc * (bb / rs);
  w = warm.w > 0 ? warm.w : 0.5;
  in.x = warm.w > 0 ? warm.x : cold_x;
  return false;
}

/// The certificate of a pair the KKT Newton proved apart (`in`: its values and gradients at the
/// point it proved it at), or none.
inline void keep_certificate(PairWarm& warm, bool certified, const Inner& in) {
  warm.certified = certified;
  if (!certified) return;
  warm.fA = in.fA;
  warm.fB = in.fB;
  warm.gA = in.gA;
  warm.gB = in.gB;
}

/// potential_pair after the KKT Newton gave `s` (with `in` and `w`): the nested solves where it
/// failed, the warm start kept, and the contact's normal, overlap and point.
bool pair_finish(const WorldPotential& A, const WorldPotential& B, ContactGeom& g, PairWarm& warm,
                 PotentialStats& st, double L, const Vec3& cold_x, Solve s, Inner& in, double w,
                 bool certified = false) {
  keep_certificate(warm, certified && s == Solve::kApart, in);
  if (s != Solve::kFailed) {
    ++st.fast;
  } else if (warm.w > 0) {
    s = common_point(A, B, L, warm.w, warm.x, false, in, w, st);
  } else {
    s = common_point(A, B, L, 0.5, cold_x, false, in, w, st);
  }
  if (s == Solve::kFailed) {
    ++st.fallbacks;
    s = common_point(A, B, L, 0.5, cold_x, true, in, w, st);
    if (s == Solve::kFailed) {
      ++st.nonconverged;
      s = std::max(in.fA, in.fB) < 0 ? Solve::kOverlap : Solve::kApart;
    }
  }
  warm.x = in.x;
  warm.w = kept_weight(w);
  if (s == Solve::kApart || std::max(in.fA, in.fB) >= 0) return false;
  const Vec3 x = in.x;
  const double na = in.gA.norm(), nb = in.gB.norm();
  const double gtiny = 1e-12 * L;
  Vec3 n;
  if (na > gtiny && nb > gtiny)
    n = in.gB / nb - in.gA / na;
  else if (nb > gtiny)
    n = in.gB;
  else if (na > gtiny)
    n = -in.gA;
  else
    n = A.centre - B.centre;
  if (!(n.norm() > 0)) n = Vec3::UnitZ();
  n.normalize();
  const double sB = potential_line_root(B, x, n);
  const double sA = potential_line_root(A, x, -n);
  g.normal = n;
  g.overlap = sA + sB;
  g.point = x + n * (0.5 * (sB - sA));
  g.r_eff = A.curv * B.curv / (A.curv + B.curv);
  return g.overlap > 0;
}

}  // namespace

bool potential_pair(const WorldPotential& A, const WorldPotential& B, ContactGeom& g,
                    PairWarm& warm, PotentialStats& st) {
  bool done = false;
  double L = 0, w = 0;
  Vec3 cold_x;
  Inner in;
  if (pair_prologue(&A, &B, [&] { return feature_pair_contact(A, B, g); }, warm, st, done, L, cold_x,
                    in, w))
    return done;
  bool certified = false;
  const Solve s = kkt_newton(A, B, L, in, w, st.iterations, &certified);
  return pair_finish(A, B, g, warm, st, L, cold_x, s, in, w, certified);
}

#if SS_LANES
namespace {

// The potential's solves for up to 8 pairs (or particles against a wall) at once, one per lane of
// AVX-512 registers: every operation of the one-pair form on plain doubles, in the same order,
// with no branch (both sides of a test computed and one kept), so each lane ends on the one-pair
// form's bits (no fused multiply-add: the project builds with -ffp-contract=off, and an
// SS_NATIVE build, where Eigen's own products may fuse, is not bit for bit;
// tests/contact/potential_lanes_test.cpp compares both). A plane that does not hold the point
// adds an exact +0 to the evaluation's sums instead of nothing, which leaves them as they are
// (they start at +0 and never become -0), and -0 to the line root's (x + -0 is x for every x).

// One side of the lanes: its planes (padded with planes no point is outside of: n = 0, d = 1) and
// blend; for a side given unposed (PotentialPose) they come in the body frame with the rotation
// matrix, position and plane count, and pose_lanes poses them.
template <int NP>
struct SideLanes {
  alignas(64) double nx[NP][8], ny[NP][8], nz[NP][8], d[NP][8];
  alignas(64) double k[8], r[8], R[8], ox[8], oy[8], oz[8];
  alignas(64) double r00[8], r01[8], r02[8], r10[8], r11[8], r12[8], r20[8], r21[8], r22[8];
  alignas(64) double px[8], py[8], pz[8], count[8];
};

template <int NP>
struct KktLanes {
  SideLanes<NP> a, b;
  alignas(64) double L[8], tstep[8], tweight[8];
  // The iterate (in), and the values and gradients kkt_newton's `in` holds after the lane's last
  // iteration (out).
  alignas(64) double x[8], y[8], z[8], w[8];
  alignas(64) double fa[8], fb[8], gax[8], gay[8], gaz[8], gbx[8], gby[8], gbz[8];
  // 1 for a lane that runs (in); what its last iteration found (out): 1 apart, 2 failed (the
  // nested solve takes over), 3 converged.
  alignas(64) double run[8], code[8];
  // A's centre less B's (in: the normal where both gradients vanish); a converged overlap's
  // normal, overlap and point (out), and 1 where the lanes made them (fin), 0 where pair_finish
  // must (a line root past a switch point of its piecewise quadratic).
  alignas(64) double dcx[8], dcy[8], dcz[8];
  alignas(64) double nx[8], ny[8], nz[8], ovl[8], ptx[8], pty[8], ptz[8], fin[8];
};

// 8 doubles in one AVX-512 register, and a mask of 8 (-1 where true), as GCC's vector extensions:
// each operation is the lanes' IEEE operation, so no auto-vectoriser decides whether the lanes run
// (GCC 12 left this loop scalar, its tests being too many branches to convert).
typedef double V8 __attribute__((vector_size(64)));
typedef long long M8 __attribute__((vector_size(64)));
static_assert(kPairLanes == 8, "the lane code below fills and reads 8 lanes of V8 and M8");

SS_LANES_TARGET [[gnu::always_inline]] inline V8 ld(const double* p) {
  V8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
SS_LANES_TARGET [[gnu::always_inline]] inline void st8(double* p, V8 v) { std::memcpy(p, &v, sizeof v); }
SS_LANES_TARGET [[gnu::always_inline]] inline V8 splat(double x) { return V8{x, x, x, x, x, x, x, x}; }
SS_LANES_TARGET [[gnu::always_inline]] inline V8 sel(M8 m, V8 a, V8 b) { return m ? a : b; }
SS_LANES_TARGET [[gnu::always_inline]] inline V8 vsqrt(V8 x) {
#if defined(__clang__)
  return reinterpret_cast<V8>(_mm512_sqrt_pd(reinterpret_cast<__m512d>(x)));
#else
  // _mm512_sqrt_pd through its builtin: GCC 12's header warns of its undefined pass-through.
  return __builtin_ia32_sqrtpd512_mask(x, x, static_cast<unsigned char>(0xff), _MM_FROUND_CUR_DIRECTION);
#endif
}
// |x| <= the largest double: x is finite.
SS_LANES_TARGET [[gnu::always_inline]] inline M8 finite8(V8 x) {
  constexpr double kBig = std::numeric_limits<double>::max();
  return (x <= kBig) & (x >= -kBig);
}
SS_LANES_TARGET [[gnu::always_inline]] inline bool any8(M8 m) {
  bool r = false;
  for (int j = 0; j < 8; ++j) r |= m[j] != 0;
  return r;
}
// How many lanes of m are set.
SS_LANES_TARGET [[gnu::always_inline]] inline int count8(M8 m) {
  int n = 0;
  for (int j = 0; j < 8; ++j) n += m[j] != 0;
  return n;
}

// A side's blend in registers: k, r, R and the blend centre, one value per lane.
struct Blend8 {
  V8 k, r, R, ox, oy, oz;
};
template <int NP>
SS_LANES_TARGET [[gnu::always_inline]] inline Blend8 blend8(const SideLanes<NP>& S) {
  return {ld(S.k), ld(S.r), ld(S.R), ld(S.ox), ld(S.oy), ld(S.oz)};
}

// Chol3 in 8 lanes (the lower triangle 00, 10, 20, 11, 21, 22): every pivot computed; ok where
// all three are > 0 (a NaN pivot passes, as in Chol3), and a lane that fails keeps none of it.
struct Chol8 {
  V8 l00, l10, l20, l11, l21, l22;
  M8 ok;
};
SS_LANES_TARGET [[gnu::always_inline]] inline Chol8 chol8(V8 h00, V8 h10, V8 h20, V8 h11, V8 h21, V8 h22) {
  Chol8 c;
  const V8 x0 = h00;
  c.l00 = vsqrt(x0);
  c.l10 = h10 / c.l00;
  c.l20 = h20 / c.l00;
  const V8 x1 = h11 - c.l10 * c.l10;
  c.l11 = vsqrt(x1);
  c.l21 = (h21 - c.l20 * c.l10) / c.l11;
  const V8 x2 = h22 - (c.l20 * c.l20 + c.l21 * c.l21);
  c.l22 = vsqrt(x2);
  c.ok = ~(x0 <= 0.0) & ~(x1 <= 0.0) & ~(x2 <= 0.0);
  return c;
}
// Chol3::solve in 8 lanes.
SS_LANES_TARGET [[gnu::always_inline]] inline void solve8(const Chol8& c, V8 bx, V8 by, V8 bz, V8& ox,
                                                          V8& oy, V8& oz) {
  const V8 y0 = bx / c.l00;
  const V8 y1 = (by - c.l10 * y0) / c.l11;
  const V8 y2 = (bz - (c.l20 * y0 + c.l21 * y1)) / c.l22;
  oz = y2 / c.l22;
  oy = (y1 - c.l21 * oz) / c.l11;
  ox = (y0 - (c.l10 * oy + c.l20 * oz)) / c.l00;
}

// potential_eval in 8 lanes (the side's planes): the value, the gradient and, with kH, the
// Hessian's lower triangle (00, 10, 20, 11, 21, 22).
template <int NP, bool kH>
SS_LANES_TARGET [[gnu::always_inline]] inline V8 eval8(const SideLanes<NP>& S, const Blend8& bl, V8 x,
                                                       V8 y, V8 z, V8& gx, V8& gy, V8& gz, V8* H) {
  const auto &nx = S.nx, &ny = S.ny, &nz = S.nz, &d = S.d;
  const V8 k = bl.k, r = bl.r, R = bl.R, ox = bl.ox, oy = bl.oy, oz = bl.oz;
  const V8 zero{};
  V8 s{}, px{}, py{}, pz{};
  V8 h00{}, h10{}, h20{}, h11{}, h21{}, h22{};
  for (int i = 0; i < NP; ++i) {
    const V8 cx = ld(nx[i]), cy = ld(ny[i]), cz = ld(nz[i]);
    const V8 a = ((cx * x + cy * y) + cz * z) - ld(d[i]);
    const M8 on = a > 0.0;
    s += sel(on, a * a, zero);
    px += sel(on, a * cx, zero);
    py += sel(on, a * cy, zero);
    pz += sel(on, a * cz, zero);
    if constexpr (kH) {
      h00 += sel(on, cx * cx, zero);
      h10 += sel(on, cy * cx, zero);
      h20 += sel(on, cz * cx, zero);
      h11 += sel(on, cy * cy, zero);
      h21 += sel(on, cz * cy, zero);
      h22 += sel(on, cz * cz, zero);
    }
  }
  const V8 dx = x - ox, dy = y - oy, dz = z - oz;
  const V8 k1 = 1.0 - k;
  gx = 2.0 * (k1 * px + k * dx);
  gy = 2.0 * (k1 * py + k * dy);
  gz = 2.0 * (k1 * pz + k * dz);
  if constexpr (kH) {
    H[0] = 2.0 * (k1 * h00 + k * 1.0);
    H[1] = 2.0 * (k1 * h10 + k * 0.0);
    H[2] = 2.0 * (k1 * h20 + k * 0.0);
    H[3] = 2.0 * (k1 * h11 + k * 1.0);
    H[4] = 2.0 * (k1 * h21 + k * 0.0);
    H[5] = 2.0 * (k1 * h22 + k * 1.0);
  }
  return k1 * (s - r * r) + k * (((dx * dx + dy * dy) + dz * dz) - R * R);
}

// potential_line_root in 8 lanes where the root lies in the first piece of the line's piecewise
// quadratic (before its first switch point, or with none: most contacts); `ok` is clear where
// it lies further on and the one-lane form must walk the switch points. The sums take their
// terms in the planes' order, as the one-lane form's first pass; a plane off the line adds -0,
// which leaves any sum as it is.
template <int NP>
SS_LANES_TARGET [[gnu::always_inline]] inline V8 root8(const SideLanes<NP>& S, const Blend8& bl, V8 x,
                                                       V8 y, V8 z, V8 ux, V8 uy, V8 uz, M8& ok) {
  const auto &nx = S.nx, &ny = S.ny, &nz = S.nz, &d = S.d;
  const V8 k = bl.k, r = bl.r, R = bl.R, ox = bl.ox, oy = bl.oy, oz = bl.oz;
  const V8 neg0 = splat(-0.0), inf = splat(std::numeric_limits<double>::infinity());
  const V8 w = 1.0 - k;
  const V8 dx = x - ox, dy = y - oy, dz = z - oz;
  const V8 q2 = k * ((ux * ux + uy * uy) + uz * uz);
  const V8 q1 = 2.0 * k * ((dx * ux + dy * uy) + dz * uz);
  const V8 q0 = k * (((dx * dx + dy * dy) + dz * dz) - R * R) - w * r * r;
  V8 A = q2, B = q1, C = q0, tmin = inf;
  M8 any = V8{} != V8{};
  for (int i = 0; i < NP; ++i) {
    const V8 cx = ld(nx[i]), cy = ld(ny[i]), cz = ld(nz[i]);
    const V8 a = ((cx * x + cy * y) + cz * z) - ld(d[i]);
    const V8 b = (cx * ux + cy * uy) + cz * uz;
    const M8 on = (a > 0.0) | ((a == 0.0) & (b > 0.0));
    A += sel(on, w * b * b, neg0);
    B += sel(on, 2.0 * w * a * b, neg0);
    C += sel(on, w * a * a, neg0);
    const M8 sw = ((a > 0.0) & (b < 0.0)) | ((a < 0.0) & (b > 0.0));
    const V8 ti = -a / b;
    tmin = sel(sw & (ti < tmin), ti, tmin);
    any |= sw;
  }
  const M8 inside = C < 0.0;
  const M8 first = ~any | ((A * tmin + B) * tmin + C >= 0.0);
  ok = ~inside | first;
  const V8 lo{}, hi = sel(any, tmin, splat(-1.0));
  const V8 disc = B * B - 4.0 * A * C;
  const V8 sq = vsqrt(sel(disc < 0.0, V8{}, disc));
  const V8 s_pos = sel(B < 0.0, (sq - B) / (2.0 * A), sel(B + sq > 0.0, -2.0 * C / (B + sq), V8{}));
  const V8 s_neg = sel(B > 0.0, -C / B, lo);
  V8 s = sel(A > 0.0, s_pos, s_neg);
  s = sel(s < lo, lo, s);
  s = sel((hi >= 0.0) & (hi < s), hi, s);
  return sel(inside, s, V8{});
}

// pair_finish of the lanes that converged to an overlap, where both line roots lie in their
// first piece: the normal from the gradients, the two line roots, the overlap and the point.
template <int NP>
SS_LANES_TARGET void finish_lanes(KktLanes<NP>& K) {
  const V8 X = ld(K.x), Y = ld(K.y), Z = ld(K.z), L = ld(K.L);
  const V8 gax = ld(K.gax), gay = ld(K.gay), gaz = ld(K.gaz);
  const V8 gbx = ld(K.gbx), gby = ld(K.gby), gbz = ld(K.gbz);
  const V8 fa = ld(K.fa), fb = ld(K.fb);
  const M8 overlap = (ld(K.code) == 3.0) & (sel(fa < fb, fb, fa) < 0.0);
  if (!any8(overlap)) {  // no lane to finish (a group of pairs apart)
    st8(K.fin, V8{});
    return;
  }
  const V8 na = vsqrt((gax * gax + gay * gay) + gaz * gaz), nb = vsqrt((gbx * gbx + gby * gby) + gbz * gbz);
  const V8 gtiny = 1e-12 * L;
  const M8 ha = na > gtiny, hb = nb > gtiny;
  V8 nx = sel(ha & hb, gbx / nb - gax / na, sel(hb, gbx, sel(ha, -gax, ld(K.dcx))));
  V8 ny = sel(ha & hb, gby / nb - gay / na, sel(hb, gby, sel(ha, -gay, ld(K.dcy))));
  V8 nz = sel(ha & hb, gbz / nb - gaz / na, sel(hb, gbz, sel(ha, -gaz, ld(K.dcz))));
  const M8 none = ~(vsqrt((nx * nx + ny * ny) + nz * nz) > 0.0);
  nx = sel(none, V8{}, nx);
  ny = sel(none, V8{}, ny);
  nz = sel(none, splat(1.0), nz);
  const V8 z2 = (nx * nx + ny * ny) + nz * nz;
  const M8 pos = z2 > 0.0;
  const V8 zn = vsqrt(z2);
  nx = sel(pos, nx / zn, nx);
  ny = sel(pos, ny / zn, ny);
  nz = sel(pos, nz / zn, nz);
  M8 ok_b, ok_a;
  const V8 sB = root8<NP>(K.b, blend8(K.b), X, Y, Z, nx, ny, nz, ok_b);
  const V8 sA = root8<NP>(K.a, blend8(K.a), X, Y, Z, -nx, -ny, -nz, ok_a);
  const V8 half = 0.5 * (sB - sA);
  st8(K.nx, nx);
  st8(K.ny, ny);
  st8(K.nz, nz);
  st8(K.ovl, sA + sB);
  st8(K.ptx, X + nx * half);
  st8(K.pty, Y + ny * half);
  st8(K.ptz, Z + nz * half);
  st8(K.fin, sel(overlap & ok_a & ok_b, splat(1.0), V8{}));
}

template <int NP>
SS_LANES_TARGET void kkt_lanes(KktLanes<NP>& K, std::uint64_t& iters) {
  const Blend8 ba = blend8(K.a), bb = blend8(K.b);
  const V8 L = ld(K.L), tstep = ld(K.tstep), tweight = ld(K.tweight);
  V8 X = ld(K.x), Y = ld(K.y), Z = ld(K.z), W = ld(K.w);
  // Every running lane sets these in its first iteration; the others are not read back.
  V8 FA{}, FB{}, GAX{}, GAY{}, GAZ{}, GBX{}, GBY{}, GBZ{}, code{};
  M8 run = ld(K.run) > 0.0;
  for (int it = 0; it < 12; ++it) {
    const int running = count8(run);
    if (running == 0) break;
    iters += static_cast<std::uint64_t>(running);
    V8 gax, gay, gaz, gbx, gby, gbz, HA[6], HB[6];
    const V8 fa = eval8<NP, true>(K.a, ba, X, Y, Z, gax, gay, gaz, HA);
    const V8 fb = eval8<NP, true>(K.b, bb, X, Y, Z, gbx, gby, gbz, HB);
    const V8 w1 = 1.0 - W;
    V8 H[6];
    for (int e = 0; e < 6; ++e) H[e] = w1 * HA[e] + W * HB[e];
    const V8 F1x = w1 * gax + W * gbx, F1y = w1 * gay + W * gby, F1z = w1 * gaz + W * gbz;
    const V8 F2 = fb - fa;
    const V8 m = 2.0 * ((1.0 - W) * ba.k + W * bb.k);
    const V8 lower = w1 * fa + W * fb - ((F1x * F1x + F1y * F1y) + F1z * F1z) / (2.0 * m);
    const M8 apart = (m > 0.0) & (lower > 1e-12 * L * L);
    // What kkt_newton's `in` holds after this iteration, for the lanes that run it.
    FA = sel(run, fa, FA);
    FB = sel(run, fb, FB);
    GAX = sel(run, gax, GAX);
    GAY = sel(run, gay, GAY);
    GAZ = sel(run, gaz, GAZ);
    GBX = sel(run, gbx, GBX);
    GBY = sel(run, gby, GBY);
    GBZ = sel(run, gbz, GBZ);
    if (!any8(run & ~apart)) {
      // Every running lane is proven apart (as most of a group of pairs apart at the last step
      // are, by their warm start): no step.
      code = sel(run, splat(1.0), code);
      run = V8{} != V8{};
      break;
    }
    const V8 ux = gbx - gax, uy = gby - gay, uz = gbz - gaz;
    const Chol8 llt = chol8(H[0], H[1], H[2], H[3], H[4], H[5]);
    const M8 ok = llt.ok;
    V8 hFx, hFy, hFz, hux, huy, huz;
    solve8(llt, F1x, F1y, F1z, hFx, hFy, hFz);
    solve8(llt, ux, uy, uz, hux, huy, huz);
    const V8 s = (ux * hux + uy * huy) + uz * huz;
    const M8 s_ok = (s > 0.0) & finite8(s);
    const V8 dw = (F2 - ((ux * hFx + uy * hFy) + uz * hFz)) / s;
    const V8 px = -(hFx + hux * dw), py = -(hFy + huy * dw), pz = -(hFz + huz * dw);
    const V8 wn = W + dw;
    const M8 w_ok = (wn > 0.0) & (wn < 1.0) & finite8(px) & finite8(py) & finite8(pz);
    const M8 conv = (vsqrt((px * px + py * py) + pz * pz) <= tstep * L) & ((dw <= tweight) & (dw >= -tweight));
    const M8 good = ok & s_ok & w_ok;
    const V8 c = sel(apart, splat(1.0), sel(good, sel(conv, splat(3.0), splat(0.0)), splat(2.0)));
    const M8 step = run & ~apart & good;
    X = sel(step, X + px, X);
    Y = sel(step, Y + py, Y);
    Z = sel(step, Z + pz, Z);
    W = sel(step, wn, W);
    code = sel(run, c, code);
    const M8 fin = step & conv;
    if (any8(fin)) {
      // Values and gradients at the final point, as kkt_newton (no Hessian).
      V8 ga2x, ga2y, ga2z, gb2x, gb2y, gb2z;
      const V8 fa2 = eval8<NP, false>(K.a, ba, X, Y, Z, ga2x, ga2y, ga2z, nullptr);
      const V8 fb2 = eval8<NP, false>(K.b, bb, X, Y, Z, gb2x, gb2y, gb2z, nullptr);
      FA = sel(fin, fa2, FA);
      FB = sel(fin, fb2, FB);
      GAX = sel(fin, ga2x, GAX);
      GAY = sel(fin, ga2y, GAY);
      GAZ = sel(fin, ga2z, GAZ);
      GBX = sel(fin, gb2x, GBX);
      GBY = sel(fin, gb2y, GBY);
      GBZ = sel(fin, gb2z, GBZ);
    }
    run = run & (c == 0.0);
  }
  // Lanes still iterating after 12 iterations: failed, as kkt_newton.
  code = sel(run, splat(2.0), code);
  st8(K.x, X); st8(K.y, Y); st8(K.z, Z); st8(K.w, W);
  st8(K.fa, FA); st8(K.fb, FB);
  st8(K.gax, GAX); st8(K.gay, GAY); st8(K.gaz, GAZ);
  st8(K.gbx, GBX); st8(K.gby, GBY); st8(K.gbz, GBZ);
  st8(K.code, code);
}

// v into lane j of the arrays of its three components.
inline void put3(double* x, double* y, double* z, int j, const Vec3& v) {
  x[j] = v.x();
  y[j] = v.y();
  z[j] = v.z();
}

// Plane i of n (normal and offset), or past n the padding plane no point is outside of.
struct LanePlane {
  double nx, ny, nz, d;
};
inline LanePlane plane_or_pad(const Vec3* normals, const double* offsets, int n, int i) {
  if (i >= n) return {0.0, 0.0, 0.0, 1.0};
  return {normals[i].x(), normals[i].y(), normals[i].z(), offsets[i]};
}

// n planes (padded to NP) and a blend into lane j.
template <int NP>
[[gnu::always_inline]] inline void put_planes(const Vec3* normals, const double* offsets, int n, double k, double r, double R,
                const Vec3& o, int j, SideLanes<NP>& S) {
  for (int i = 0; i < NP; ++i) {
    const LanePlane q = plane_or_pad(normals, offsets, n, i);
    S.nx[i][j] = q.nx;
    S.ny[i][j] = q.ny;
    S.nz[i][j] = q.nz;
    S.d[i][j] = q.d;
  }
  S.k[j] = k;
  S.r[j] = r;
  S.R[j] = R;
  put3(S.ox, S.oy, S.oz, j, o);
}

// A posed side's planes and blend into lane j.
template <int NP>
[[gnu::always_inline]] inline void put_side(const WorldPotential& P, int j, SideLanes<NP>& S) {
  put_planes<NP>(P.nrm, P.d, P.n, P.k, P.r, P.R, P.o, j, S);
}
template <int NP>
[[gnu::always_inline]] inline void put_side(const WorldPotential* P, int j, SideLanes<NP>& S) {
  put_side<NP>(*P, j, S);
}

// An unposed side's pose into lane j, and with `shape` its body-frame planes and blend too
// (pose_lanes poses them); without, fill_shape has given every lane the same ones.
template <int NP>
[[gnu::always_inline]] inline void put_side(const PotentialPose& P, int j, SideLanes<NP>& S, bool shape) {
  const PotentialGeometry& g = *P.g;
  const int n = static_cast<int>(g.normals.size());
  if (shape) put_planes<NP>(g.normals.data(), g.offsets.data(), n, g.k, g.r, g.R, g.o, j, S);
  const Mat3& R = *P.R;
  S.r00[j] = R(0, 0);
  S.r01[j] = R(0, 1);
  S.r02[j] = R(0, 2);
  S.r10[j] = R(1, 0);
  S.r11[j] = R(1, 1);
  S.r12[j] = R(1, 2);
  S.r20[j] = R(2, 0);
  S.r21[j] = R(2, 1);
  S.r22[j] = R(2, 2);
  put3(S.px, S.py, S.pz, j, P.x);
  S.count[j] = n;
}

// One geometry's body-frame planes and blend into all 8 lanes (a group whose side has one shape,
// as in a scene of one).
template <int NP>
SS_LANES_TARGET void fill_shape(const PotentialGeometry& g, SideLanes<NP>& S) {
  const int n = static_cast<int>(g.normals.size());
  for (int i = 0; i < NP; ++i) {
    const LanePlane q = plane_or_pad(g.normals.data(), g.offsets.data(), n, i);
    st8(S.nx[i], splat(q.nx));
    st8(S.ny[i], splat(q.ny));
    st8(S.nz[i], splat(q.nz));
    st8(S.d[i], splat(q.d));
  }
  st8(S.k, splat(g.k));
  st8(S.r, splat(g.r));
  st8(S.R, splat(g.R));
  st8(S.ox, splat(g.o.x()));
  st8(S.oy, splat(g.o.y()));
  st8(S.oz, splat(g.o.z()));
}

// Whether every lane's pair has the same geometry on this side.
template <class Side>
bool one_shape(const Side P[], const int* idx, int nl) {
  if constexpr (std::is_same_v<Side, PotentialPose>) {
    for (int j = 1; j < nl; ++j)
      if (P[idx[j]].g != P[idx[0]].g) return false;
    return true;
  } else {
    return false;
  }
}

// pose_potential of an unposed side's planes and blend centre in the lanes. Eigen's product of a
// 3x3 matrix and a 3-vector sums rows 0 and 1 as (c0 + c1) + c2 and row 2 as c0 + (c1 + c2) (its
// packets of two rows and the scalar tail), and so do these; PotentialLanes compares the whole
// contact with the one-pair form on poses made by pose_potential.
template <int NP>
SS_LANES_TARGET void pose_lanes(SideLanes<NP>& S) {
  const V8 r00 = ld(S.r00), r01 = ld(S.r01), r02 = ld(S.r02), r10 = ld(S.r10), r11 = ld(S.r11),
           r12 = ld(S.r12), r20 = ld(S.r20), r21 = ld(S.r21), r22 = ld(S.r22);
  const V8 x = ld(S.px), y = ld(S.py), z = ld(S.pz), count = ld(S.count);
  for (int i = 0; i < NP; ++i) {
    const V8 u = ld(S.nx[i]), v = ld(S.ny[i]), t = ld(S.nz[i]);
    const V8 nx = (r00 * u + r01 * v) + r02 * t;
    const V8 ny = (r10 * u + r11 * v) + r12 * t;
    const V8 nz = r20 * u + (r21 * v + r22 * t);
    const M8 real = splat(static_cast<double>(i)) < count;
    st8(S.nx[i], sel(real, nx, V8{}));
    st8(S.ny[i], sel(real, ny, V8{}));
    st8(S.nz[i], sel(real, nz, V8{}));
    st8(S.d[i], sel(real, ld(S.d[i]) + ((nx * x + ny * y) + nz * z), splat(1.0)));
  }
  const V8 u = ld(S.ox), v = ld(S.oy), t = ld(S.oz);
  st8(S.ox, x + ((r00 * u + r01 * v) + r02 * t));
  st8(S.oy, y + ((r10 * u + r11 * v) + r12 * t));
  st8(S.oz, z + (r20 * u + (r21 * v + r22 * t)));
}


template <int NP, class ASide, class BSide>
void kkt_group(const ASide A[], const BSide B[], const int* idx, int nl, const double* L,
               Inner* in, double* w, Solve* s, bool* fin, bool* certified, ContactGeom* const g[],
               std::uint64_t& iters) {
  constexpr bool kPoseA = std::is_same_v<ASide, PotentialPose>;
  constexpr bool kPoseB = std::is_same_v<BSide, PotentialPose>;
  KktLanes<NP> K;
  const bool one_a = one_shape(A, idx, nl), one_b = one_shape(B, idx, nl);
  if constexpr (kPoseA)
    if (one_a) fill_shape<NP>(*A[idx[0]].g, K.a);
  if constexpr (kPoseB)
    if (one_b) fill_shape<NP>(*B[idx[0]].g, K.b);
  for (int j = 0; j < 8; ++j) {
    const int q = idx[j < nl ? j : 0];  // lanes past nl copy the first pair, and do not run
    if constexpr (kPoseA)
      put_side<NP>(A[q], j, K.a, !one_a);
    else
      put_side<NP>(A[q], j, K.a);
    if constexpr (kPoseB)
      put_side<NP>(B[q], j, K.b, !one_b);
    else
      put_side<NP>(B[q], j, K.b);
    const SolveTol tol = solve_tol(tol_of(A[q]), tol_of(B[q]));
    K.L[j] = L[q];
    K.tstep[j] = tol.step;
    K.tweight[j] = tol.weight;
    put3(K.x, K.y, K.z, j, in[q].x);
    K.w[j] = w[q];
    K.run[j] = j < nl ? 1.0 : 0.0;
    const Vec3 dc = centre_of(A[q]) - centre_of(B[q]);
    put3(K.dcx, K.dcy, K.dcz, j, dc);
  }
  if constexpr (kPoseA) pose_lanes<NP>(K.a);
  if constexpr (kPoseB) pose_lanes<NP>(K.b);
  kkt_lanes<NP>(K, iters);
  finish_lanes<NP>(K);
  for (int j = 0; j < nl; ++j) {
    const int q = idx[j];
    Inner& r = in[q];
    r.x = Vec3(K.x[j], K.y[j], K.z[j]);
    r.fA = K.fa[j];
    r.fB = K.fb[j];
    r.gA = Vec3(K.gax[j], K.gay[j], K.gaz[j]);
    r.gB = Vec3(K.gbx[j], K.gby[j], K.gbz[j]);
    w[q] = K.w[j];
    const double c = K.code[j];
    certified[q] = c == 1.0;
    s[q] = c == 1.0   ? Solve::kApart
           : c == 2.0 ? Solve::kFailed
                      : (std::max(r.fA, r.fB) < 0 ? Solve::kOverlap : Solve::kApart);
    fin[q] = K.fin[j] > 0;
    if (fin[q]) {
      ContactGeom& gq = *g[q];
      gq.normal = Vec3(K.nx[j], K.ny[j], K.nz[j]);
      gq.overlap = K.ovl[j];
      gq.point = Vec3(K.ptx[j], K.pty[j], K.ptz[j]);
      const double ca = curv_of(A[q]), cb = curv_of(B[q]);
      gq.r_eff = ca * cb / (ca + cb);
    }
  }
}

}  // namespace
#endif  // SS_LANES

#if SS_LANES
namespace {

// The whole of a side (pair_finish, the nested solves, the features of k = 0 bodies); Ps: where
// a PotentialPose is posed, Ps[j] (posing it again gives the same pose).
inline const WorldPotential& whole(const WorldPotential* P, WorldPotential*, int) { return *P; }
inline const WorldPotential& whole(const PotentialPose& P, WorldPotential* Ps, int j) {
  pose_potential(*P.g, P.x, *P.R, Ps[j]);
  return Ps[j];
}

template <class ASide, class BSide>
int pairs_in_lanes(const ASide A[], WorldPotential* As, const BSide B[], WorldPotential* Bs, int m,
                    ContactGeom* const g[], PairWarm warm[], bool touching[], PotentialStats& st) {
  double L[kPairLanes];
  Vec3 cold[kPairLanes];
  Inner in[kPairLanes];
  double w[kPairLanes];
  Solve s[kPairLanes];
  bool fin[kPairLanes] = {}, certified[kPairLanes] = {};
  int idx[kPairLanes];
  int nl = 0, np = 0;
  for (int j = 0; j < m; ++j) {
    bool done = false;
    auto features = [&] { return feature_pair_contact(whole(A[j], As, j), whole(B[j], Bs, j), *g[j]); };
    if (pair_prologue(A[j], B[j], features, warm[j], st, done, L[j], cold[j], in[j], w[j])) {
      touching[j] = done;
      continue;
    }
    idx[nl++] = j;
    np = std::max({np, planes_of(A[j]), planes_of(B[j])});
  }
  if (nl == 1) {  // one pair to solve: the one-pair form, both bodies posed whole once
    const int j = idx[0];
    const WorldPotential& a = whole(A[j], As, j);
    const WorldPotential& b = whole(B[j], Bs, j);
    const Solve sj = kkt_newton(a, b, L[j], in[j], w[j], st.iterations, &certified[j]);
    touching[j] = pair_finish(a, b, *g[j], warm[j], st, L[j], cold[j], sj, in[j], w[j], certified[j]);
    return 0;
  }
  if (nl > 1) {
    if (np <= 4)
      kkt_group<4>(A, B, idx, nl, L, in, w, s, fin, certified, g, st.iterations);
    else if (np <= 8)
      kkt_group<8>(A, B, idx, nl, L, in, w, s, fin, certified, g, st.iterations);
    else if (np <= 16)
      kkt_group<16>(A, B, idx, nl, L, in, w, s, fin, certified, g, st.iterations);
    else
      kkt_group<kMaxPotentialPlanes>(A, B, idx, nl, L, in, w, s, fin, certified, g, st.iterations);
  }
  for (int q = 0; q < nl; ++q) {
    const int j = idx[q];
    const bool apart = s[j] == Solve::kApart || (s[j] == Solve::kOverlap && !(std::max(in[j].fA, in[j].fB) < 0));
    if (fin[j] || apart) {
      // pair_finish of a fast solve that found the bodies apart (it reads neither body), or of
      // a fast overlap whose geometry the lanes made.
      ++st.fast;
      warm[j].x = in[j].x;
      warm[j].w = kept_weight(w[j]);
      keep_certificate(warm[j], certified[j], in[j]);
      touching[j] = fin[j] && g[j]->overlap > 0;
    } else {
      touching[j] = pair_finish(whole(A[j], As, j), whole(B[j], Bs, j), *g[j], warm[j], st, L[j],
                                cold[j], s[j], in[j], w[j], certified[j]);
    }
  }
  return nl;
}

}  // namespace
#endif  // SS_LANES

namespace {
// f(j, n) for the groups [j, j + n) of at most kPairLanes entries, in order; the sum of what it
// returns.
template <class F>
int in_groups(int m, F&& f) {
  int done = 0;
  for (int j = 0; j < m; j += kPairLanes) done += f(j, std::min(kPairLanes, m - j));
  return done;
}
}  // namespace

int potential_pairs(const WorldPotential* const A[], const WorldPotential* const B[], int m,
                    ContactGeom* const g[], PairWarm warm[], bool touching[], PotentialStats& st,
                    bool lanes) {
  if (m > kPairLanes)
    return in_groups(m, [&](int j, int n) {
      return potential_pairs(A + j, B + j, n, g + j, warm + j, touching + j, st, lanes);
    });
#if SS_LANES
  if (lanes && m > 1 && cpu_has_lanes()) {
    return pairs_in_lanes(A, nullptr, B, nullptr, m, g, warm, touching, st);
  }
#endif
  for (int j = 0; j < m; ++j) touching[j] = potential_pair(*A[j], *B[j], *g[j], warm[j], st);
  return 0;
}

int potential_pairs(const WorldPotential* const A[], const PotentialPose B[], WorldPotential Bs[],
                    int m, ContactGeom* const g[], PairWarm warm[], bool touching[],
                    PotentialStats& st, bool lanes) {
  if (m > kPairLanes)
    return in_groups(m, [&](int j, int n) {
      return potential_pairs(A + j, B + j, Bs + j, n, g + j, warm + j, touching + j, st, lanes);
    });
#if SS_LANES
  if (lanes && m > 1 && cpu_has_lanes()) {
    return pairs_in_lanes(A, nullptr, B, Bs, m, g, warm, touching, st);
  }
#endif
  for (int j = 0; j < m; ++j) {
    pose_potential(*B[j].g, B[j].x, *B[j].R, Bs[j]);
    touching[j] = potential_pair(*A[j], Bs[j], *g[j], warm[j], st);
  }
  return 0;
}

int potential_pairs(const PotentialPose A[], WorldPotential As[], const PotentialPose B[],
                    WorldPotential Bs[], int m, ContactGeom* const g[], PairWarm warm[],
                    bool touching[], PotentialStats& st, bool lanes) {
  if (m > kPairLanes)
    return in_groups(m, [&](int j, int n) {
      return potential_pairs(A + j, As + j, B + j, Bs + j, n, g + j, warm + j, touching + j, st, lanes);
    });
#if SS_LANES
  if (lanes && m > 1 && cpu_has_lanes()) {
    return pairs_in_lanes(A, As, B, Bs, m, g, warm, touching, st);
  }
#endif
  int posed = -1;  // the slot of the last A posed: a run of pairs with one A poses it once
  for (int j = 0; j < m; ++j) {
    if (posed < 0 || A[j].g != A[posed].g || A[j].R != A[posed].R || A[j].x != A[posed].x) {
      pose_potential(*A[j].g, A[j].x, *A[j].R, As[j]);
      posed = j;
    }
    pose_potential(*B[j].g, B[j].x, *B[j].R, Bs[j]);
    touching[j] = potential_pair(As[posed], Bs[j], *g[j], warm[j], st);
  }
  return 0;
}

namespace {

/// A map from 2 wall parameters to a world point, with its Jacobian and the curvature term.
/// Plane: p = the coordinates along e1 and e2. Cylinder (radius r about `axis` through o):
/// p = (t, z), the point o + z axis + r u(t) with u(t) = ((1 - t^2) e1 + 2 t e2) / (1 + t^2),
/// the unit circle through e1 (t = 0) in the rational (stereographic) parameter t = tan(phi / 2)
/// of the angle phi from e1: no sine or cosine per point, and e1 is put through the start point
/// so that t stays small while the minimum moves little.
struct WallMap {
  enum Kind { kPlane, kCylinder } kind = kPlane;
  Vec3 o, e1, e2, axis;
  double radius = 0;
  double lo[2] = {-1e300, -1e300}, hi[2] = {1e300, 1e300};
  /// A point of the map with, on a cylinder, its parameter t and h = 1 / (1 + t^2), made once
  /// per point.
  struct At {
    Vec3 x;
    double t = 0, h = 1;
  };
  At at(const double* p) const {
    At a;
    if (kind == kPlane) {
      a.x = o + p[0] * e1 + p[1] * e2;
      return a;
    }
    const double t = p[0], t2 = t * t;
    a.t = t;
    a.h = 1.0 / (1.0 + t2);
    const double c = (1.0 - t2) * a.h, s = 2.0 * t * a.h;
    a.x = o + p[1] * axis + radius * (c * e1 + s * e2);
    return a;
  }
  Vec3 x(const double* p) const { return at(p).x; }
  void jac(const At& a, Vec3& j0, Vec3& j1, double& c00, const Vec3& g) const {
    if (kind == kPlane) {
      j0 = e1;
      j1 = e2;
      c00 = 0;
      return;
    }
    // u = c e1 + s e2: dc/dt = -4 t h^2, ds/dt = 2 (1 - t^2) h^2, d2c/dt2 = (12 t^2 - 4) h^3,
    // d2s/dt2 = 4 t (t^2 - 3) h^3.
    const double t = a.t, t2 = t * t, h = a.h, h2 = h * h, h3 = h2 * h;
    j0 = radius * ((-4.0 * t * h2) * e1 + (2.0 * (1.0 - t2) * h2) * e2);
    j1 = axis;
    c00 = radius * (((12.0 * t2 - 4.0) * h3) * e1 + (4.0 * t * (t2 - 3.0) * h3) * e2).dot(g);
  }
  /// Makes e1 the radial direction of the world point y (e2 = axis x e1; `fallback` when y is on
  /// the axis) so that y's angle is t = 0.
  /// t is kept within +-kMaxT (phi up to 2e-4 rad short of the far side): t^2 stays finite
  /// whatever step Newton proposes. Unlike an angle, t cannot wrap through the far side: a
  /// minimum just past it would end on the bound, and far from t = 0 the map's second
  /// derivative shrinks as (1 + t^2)^-2 (slow steps). Both need a start nearly opposite the
  /// contact; the start is the last step's q* or the radial direction of the particle's centre,
  /// within the particle's size of the contact, which is small against the cylinder. When the
  /// centre is on the axis, `fallback` (and so the shell's fallback normal) is that start's
  /// direction.
  void put_e1_through(const Vec3& y, const Vec3& fallback) {
    const Vec3 rel = y - o;
    const Vec3 radial = rel - axis * axis.dot(rel);
    const double rn = radial.norm();
    e1 = rn > 1e-14 * radius ? Vec3(radial / rn) : fallback;
    e2 = axis.cross(e1);
    lo[0] = -kMaxT;
    hi[0] = kMaxT;
  }
  static constexpr double kMaxT = 1e4;
};

/// Projected Newton for min f_A(map(p)) + (eps / 2) |map(p) - xref|^2 within the parameter box;
/// returns the point. The tie-break term (eps > 0 only for nearly flat potentials, see
/// tie_break()) makes the minimiser unique where f is constant along the wall (a flat face
/// parallel to it): the point of that set nearest xref.
Vec3 wall_min(const WorldPotential& A, const WallMap& m, double* p, double L, std::uint64_t& iters,
              double eps = 0, const Vec3& xref = Vec3::Zero()) {
  for (int i = 0; i < 2; ++i) p[i] = std::clamp(p[i], m.lo[i], m.hi[i]);
  Vec3 g;
  Mat3 H;
  // The point at p (and its angle's cosine and sine) is kept with p: the map is made once per
  // point tried.
  WallMap::At ap = m.at(p);
  auto eval = [&](const WallMap::At& a, Vec3& gg, Mat3& HH) {
    const Vec3& x = a.x;
    double v = A.eval(x, &gg, &HH);
    if (eps > 0) {
      v += 0.5 * eps * (x - xref).squaredNorm();
      gg += eps * (x - xref);
      HH += eps * Mat3::Identity();
    }
    return v;
  };
  // The line search tests its points on the value alone; eval makes the gradient and Hessian at
  // the point it goes on from (the value again with them: a few products, against two thirds of
  // an evaluation for every point tried).
  auto value = [&](const WallMap::At& a) {
    const Vec3& x = a.x;
    double v = A.eval(x);
    if (eps > 0) v += 0.5 * eps * (x - xref).squaredNorm();
    return v;
  };
  double f = eval(ap, g, H);
  for (int it = 0; it < 60; ++it) {
    ++iters;
    Vec3 j0, j1;
    double c00;
    m.jac(ap, j0, j1, c00, g);
    const double g2[2] = {j0.dot(g), j1.dot(g)};
    double h00 = j0.dot(H * j0) + c00, h01 = j0.dot(H * j1), h11 = j1.dot(H * j1);
    bool fixed[2];
    for (int i = 0; i < 2; ++i)
      fixed[i] = (p[i] <= m.lo[i] && g2[i] > 0) || (p[i] >= m.hi[i] && g2[i] < 0) ||
                 m.lo[i] == m.hi[i];
    double step[2] = {0, 0};
    const double sc = std::max(std::abs(h00) + std::abs(h11), 1e-300);
    if (!fixed[0] && !fixed[1]) {
      double shift = 0;
      for (int t = 0; t < 10; ++t) {
        const double a = h00 + shift, c = h11 + shift;
        const double det = a * c - h01 * h01;
        if (a > 0 && det > 0) {
          step[0] = -(c * g2[0] - h01 * g2[1]) / det;
          step[1] = -(a * g2[1] - h01 * g2[0]) / det;
          break;
        }
        shift = shift == 0 ? 1e-8 * sc : shift * 100;
      }
    } else {
      for (int i = 0; i < 2; ++i) {
        if (fixed[i]) continue;
        const double hii = i == 0 ? h00 : h11;
        step[i] = -g2[i] / (hii > 1e-8 * sc ? hii : sc);
      }
    }
    double t = 1, pn[2];
    double fn = 0;
    WallMap::At an;
    bool ok = false;
    for (int ls = 0; ls < 40; ++ls) {
      for (int i = 0; i < 2; ++i) pn[i] = std::clamp(p[i] + t * step[i], m.lo[i], m.hi[i]);
      an = m.at(pn);
      fn = value(an);
      const double dec = g2[0] * (pn[0] - p[0]) + g2[1] * (pn[1] - p[1]);
      if (fn <= f + 1e-4 * dec) {
        ok = true;
        break;
      }
      t *= 0.5;
    }
    if (!ok) break;
    const double move = (an.x - ap.x).norm();
    p[0] = pn[0];
    p[1] = pn[1];
    ap = an;
    f = fn;
    if (move <= 1e-14 * L) break;
    eval(ap, g, H);  // for the next iteration (its value is f)
  }
  return ap.x;
}

/// Tie-break strengths (docs/models.md): the support problem's tangential term eps = this / L
/// (1/m), and the wall-minimum term (relative to the Hessian scale of f, about 2).
constexpr double kSupportTieBreak = 1e-9;
constexpr double kEdgeTieBreak = 2e-8;

/// The objective of the support problem: the height n . x above the plane, plus a tangential
/// tie-break (eps / 2) |P (x - c)|^2 (P = I - n n^T, c = the particle's centre) that makes the
/// deepest point unique where the deepest set is a whole face or edge (k = 0): the point of that
/// set nearest the line through the centre along n (see docs/models.md).
struct SupportObj {
  Vec3 n, c;
  double eps = 0;
  double value(const Vec3& x) const {
    const Vec3 d = x - c;
    const double dn = n.dot(d);
    return n.dot(x) + 0.5 * eps * (d.squaredNorm() - dn * dn);
  }
  Vec3 grad(const Vec3& x) const {
    const Vec3 d = x - c;
    return n + eps * (d - n * n.dot(d));
  }
  Mat3 hess() const { return eps * (Mat3::Identity() - n * n.transpose()); }
};

/// Deepest point of A along -n: argmin obj over f <= 0. x_mu = argmin f + mu obj (Newton with
/// backtracking); g(mu) = f(x_mu) increases with mu, dg/dmu = mu a^T K^-1 a (a = grad obj,
/// K = H + mu hess obj); Newton on mu inside a bisection bracket. Returns false when it did not
/// converge.
bool support_point(const WorldPotential& A, const SupportObj& o, double L, Vec3& x,
                   double& mu_out, std::uint64_t& iters) {
  double lo = 0, hi = 1e300, mu = 2 * L;
  Vec3 g;
  Mat3 H;
  const Mat3 Ho = o.hess();
  for (int outer = 0; outer < 60; ++outer) {
    double phi = A.eval(x, &g, &H) + mu * o.value(x);
    for (int it = 0; it < 60; ++it) {
      ++iters;
      const Vec3 gr = g + mu * o.grad(x);
      if (gr.norm() <= 1e-13 * L) break;
      const Vec3 p = newton_step(H + mu * Ho, gr);
      double t = 1;
      Vec3 xn = x + p, gn;
      Mat3 Hn;
      double pn = A.eval(xn, &gn, &Hn) + mu * o.value(xn);
      while (!(pn <= phi + 1e-4 * t * gr.dot(p)) && t > 1e-12) {
        t *= 0.5;
        xn = x + t * p;
        pn = A.eval(xn, &gn, &Hn) + mu * o.value(xn);
      }
      if (!(pn <= phi + 1e-4 * t * gr.dot(p))) break;
      x = xn;
      g = gn;
      H = Hn;
      phi = pn;
      if (t * p.norm() <= 1e-14 * L) break;
    }
    const double f = A.eval(x, &g, &H);
    mu_out = mu;
    if (std::abs(f) <= 1e-13 * L * L) return true;
    if (f < 0) lo = mu; else hi = mu;
    Eigen::LDLT<Mat3> ldlt(H + mu * Ho);
    const Vec3 a = o.grad(x);
    const double dg = mu * a.dot(ldlt.solve(a));
    double mn = dg > 0 && std::isfinite(dg) ? mu - f / dg : -1;
    if (!(mn > lo && mn < hi)) mn = hi < 1e299 ? 0.5 * (lo + hi) : 2 * mu;
    if (hi - lo <= 1e-15 * hi) return true;
    mu = mn;
  }
  return false;
}

/// The same support point by Newton on its optimality system g + mu a = 0, f = 0 in (x, mu)
/// jointly (a = grad obj), from a warm (x, mu); false when mu leaves (0, inf), K = H + mu hess obj
/// is not positive definite or 12 iterations do not converge.
bool support_newton(const WorldPotential& A, const SupportObj& o, double L, Vec3& x, double& mu,
                    std::uint64_t& iters) {
  const SolveTol tol = solve_tol(A.tol);
  Vec3 g;
  Mat3 H;
  const Mat3 Ho = o.hess();
  for (int it = 0; it < 12; ++it) {
    ++iters;
    const double f = A.eval(x, &g, &H);
    const Vec3 a = o.grad(x);
    const Vec3 r1 = g + mu * a;
    const Chol3 llt(H + mu * Ho);
    if (!llt.ok) return false;
    const Vec3 hr = llt.solve(r1), ha = llt.solve(a);
    const double s = g.dot(ha);
    if (!(s < 0) || !std::isfinite(s)) return false;
    const double dmu = (f - g.dot(hr)) / s;
    const Vec3 p = -(hr + ha * dmu);
    const double mun = mu + dmu;
    if (!(mun > 0) || !p.allFinite()) return false;
    x += p;
    mu = mun;
    if (p.norm() <= tol.step * L && std::abs(dmu) <= tol.weight * mu) return true;
  }
  return false;
}

Vec3 any_perpendicular(const Vec3& n) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (a - n * n.dot(a)).normalized();
}

}  // namespace

namespace {

/// Weight of the tie-breaks for nearly flat potentials: 1 for k = 0, falling linearly to 0 at
/// k = kFlatK and above (a k-curved face has a unique deepest point, so TC105, k = 0.367, is
/// solved without them).
constexpr double kFlatK = 0.01;
double flatness(const WorldPotential& P) { return P.n > 0 ? std::max(0.0, 1.0 - P.k / kFlatK) : 0.0; }

/// The support objective of the deepest point of A below a plane with unit normal ns (pointing
/// to A's side): the tie-break towards A's centre line.
SupportObj plane_objective(const WorldPotential& A, const Vec3& ns, double L) {
  SupportObj o;
  o.n = ns;
  o.c = A.centre;
  o.eps = kSupportTieBreak * flatness(A) / L;
  return o;
}

/// plane_support after its warm solve: `found`, p and mu are that solve's result where it ran
/// (warm.mu > 0), else found is false; the cold solves where it did not converge, and the warm
/// start (p, mu) updated.
bool plane_support_rest(const WorldPotential& A, const SupportObj& o, double L, WallWarm& warm,
                        Vec3& p, double mu, bool found, PotentialStats& st) {
  const Vec3& ns = o.n;
  if (!found) {
    // Cold: the surface point under the centre, mu from g + mu a = 0 there.
    p = A.centre - ns * potential_line_root(A, A.centre, -ns);
    Vec3 g;
    A.eval(p, &g);
    mu = g.norm() / o.grad(p).norm();
    found = mu > 0 && support_newton(A, o, L, p, mu, st.iterations);
    if (!found) {
      p = A.centre - ns * potential_line_root(A, A.centre, -ns);
      found = support_point(A, o, L, p, mu, st.iterations);
    } else {
      ++st.fast;
    }
  } else {
    ++st.fast;
  }
  warm.p = p;
  warm.mu = found ? mu : 0;
  return found;
}

/// The deepest point of A below a plane with unit normal ns (pointing to A's side): support
/// problem with the tie-break towards A's centre line; warm start (p, mu) updated. Returns false
/// when neither solve converged.
bool plane_support(const WorldPotential& A, const Vec3& ns, double L, WallWarm& warm, Vec3& p,
                   PotentialStats& st) {
  const SupportObj o = plane_objective(A, ns, L);
  double mu = 0;
  bool found = false;
  if (warm.mu > 0) {
    p = warm.p;
    mu = warm.mu;
    found = support_newton(A, o, L, p, mu, st.iterations);
  }
  return plane_support_rest(A, o, L, warm, p, mu, found, st);
}

bool edge_contact(const WorldPotential& A, const Vec3& q, const Vec3& fallback_n, double L,
                  ContactGeom& g) {
  Vec3 grad;
  const double fq = A.eval(q, &grad);
  if (!(fq < 0)) return false;
  const double gn = grad.norm();
  const Vec3 n = gn > 1e-12 * L ? Vec3(-grad / gn) : fallback_n;
  const double delta = potential_line_root(A, q, -n);
  if (!(delta > 0)) return false;
  g.normal = n;
  g.overlap = delta;
  g.point = q - n * (0.5 * delta);
  g.r_eff = A.curv;
  return true;
}

/// k = 0 against a plane wall: the body is the union of the spheres of radius r about the inner
/// polytope's vertices v_i (exact for orthogonal planes), each vertex sphere penetrating the
/// wall by delta_i = r - s_i (s_i: signed height of v_i above the wall towards the particle's
/// side; beyond the wall's extent the distance to its edge or rim, along that direction). The
/// vertex overlaps are combined into one contact by the potential
///   U = k_n Delta^2 / 2,  Delta^2 = S_4 / S_2,  S_p = sum_i <delta_i>^p,
/// which is C1 in the pose and equals delta for a single vertex, for an edge (two equal) and a
/// face (all equal) lying flat; the contact is its exact gradient: force k_n Delta sum_i w_i n_i,
/// w_i = d Delta / d delta_i, applied at sum_i w_i m_i / sum_i w_i (m_i: middle of vertex i's
/// overlap). See docs/models.md (potential walls, k = 0).
bool vertex_wall_contact(const WorldPotential& A, const Wall& w, const Vec3& ns, ContactGeom& g) {
  SoftMax sm;
  for (int i = 0; i < A.nv; ++i) {
    const Vec3& v = A.vert[i];
    const Vec3 rel = v - w.origin;
    const bool within = w.kind == kWallPanel
                            ? std::abs(rel.dot(w.u)) <= w.half_u && std::abs(rel.dot(w.v)) <= w.half_v
                            : (rel - rel.dot(w.normal) * w.normal).norm() <= w.radius;
    double s;
    Vec3 n = ns;
    if (within) {
      s = ns.dot(rel);
    } else {
      const Vec3 e = v - wall_closest_point(w, v);
      s = e.norm();
      if (s > 0) n = e / s;
    }
    const double delta = A.r - s;
    sm.add(delta, 1.0, n, v - n * (A.r - 0.5 * delta));
  }
  return sm.finish(g, A.curv);
}

}  // namespace

/// The deepest point of A's potential on the segment ab (a mesh edge), from the point of the
/// segment nearest `start`; the tie-break towards *xref (default: that starting point).
Vec3 segment_min(const WorldPotential& A, const Vec3& a, const Vec3& b, const Vec3& start,
                 const Vec3* xref, double L, PotentialStats& st) {
  const double len = (b - a).norm();
  WallMap em;
  em.o = a;
  em.e1 = (b - a) / len;
  em.e2 = any_perpendicular(em.e1);
  em.lo[0] = 0;
  em.hi[0] = len;
  em.lo[1] = em.hi[1] = 0;
  double pp[2] = {std::clamp((start - a).dot(em.e1), 0.0, len), 0};
  const Vec3 ref = xref ? *xref : em.x(pp);
  return wall_min(A, em, pp, L, st.iterations, kEdgeTieBreak * flatness(A), ref);
}

/// A potential particle against a mesh wall (two-sided), by the plane walls' rules applied to
/// the triangles within reach:
/// - k = 0: the vertex spheres, each meeting the mesh as a sphere element does (one contact per
///   place, its deepest), combined by the soft maximum of the plane walls;
/// - otherwise, for each triangle, the deepest point p of A below its plane (the support
///   problem, on the side of A's centre); a face contact when p lies over the triangle; when p
///   lies beyond some of its edges, the deepest point of A's potential along each of them (the
///   edge contact of a panel beyond its side: a rim, a ridge). Of all these, the deepest: one
///   contact per mesh wall, as per analytic wall;
/// - with none, a vertex or edge of the mesh may still reach into A: the deepest point of A's
///   potential along the mesh edge nearest the centre (or at that vertex).
/// The support solves start cold (one warm start per pair and wall, not per triangle).
bool potential_mesh(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                    PotentialStats& st) {
  const MeshWall& m = *w.mesh;
  const double L = A.bound;
  const Vec3 c = A.centre - w.origin;
  warm.valid = false;
  if (A.nv > 0) {
    SoftMax sm;
    for (int i = 0; i < A.nv; ++i) {
      ContactGeom vg[4];
      if (mesh_sphere_contacts(m, A.vert[i] - w.origin, A.r, vg, 4) > 0)
        sm.add(vg[0].overlap, 1.0, vg[0].normal, vg[0].point + w.origin);
    }
    return sm.finish(g, A.curv);
  }
  thread_local std::vector<int> cand;
  mesh_candidates(m, c, A.bound, cand);
  double best = 0;
  for (int t : cand) {
    const auto& T = m.tri[static_cast<std::size_t>(t)];
    const Vec3& nt = m.n[static_cast<std::size_t>(t)];
    const double h = nt.dot(c - m.v[T[0]]);
    if (std::abs(h) >= A.bound) continue;
    const Vec3 ns = h >= 0 ? nt : Vec3(-nt);
    WallWarm tw;
    Vec3 p;
    if (!plane_support(A, ns, L, tw, p, st)) ++st.fallbacks;
    const Vec3 pl = p - w.origin;
    const double delta = ns.dot(m.v[T[0]] - pl);
    if (!(delta > 0)) continue;
    // over the triangle: the projection of p inside all three edges
    bool beyond[3];
    bool inside = true;
    for (int e = 0; e < 3; ++e) {
      const Vec3& a = m.v[T[e]];
      const Vec3& b = m.v[T[(e + 1) % 3]];
      beyond[e] = (b - a).cross(pl - a).dot(nt) < 0;
      inside = inside && !beyond[e];
    }
    if (inside) {
      if (delta > best) {
        best = delta;
        g.normal = ns;
        g.overlap = delta;
        g.point = p + ns * (0.5 * delta);
        g.r_eff = A.curv;
      }
      continue;
    }
    // p lies beyond some edges of the triangle: the triangle meets A along them (a rim, a
    // ridge), as a panel beyond its side: the deepest point of A's potential on each such edge.
    for (int e = 0; e < 3; ++e) {
      if (!beyond[e]) continue;
      const Vec3 qe = segment_min(A, m.v[T[e]] + w.origin, m.v[T[(e + 1) % 3]] + w.origin, p, nullptr, L, st);
      ContactGeom ge;
      if (edge_contact(A, qe, ns, L, ge) && ge.overlap > best) {
        best = ge.overlap;
        g = ge;
      }
    }
  }
  if (best > 0) return true;
  const MeshPoint q = mesh_closest_feature(m, c);
  const Vec3 dq = c - q.p;
  const Vec3 away = dq.norm() > 0 ? Vec3(dq / dq.norm()) : Vec3::UnitZ();
  if (q.feat == 0) return false;  // nearest on a face, and no face contact: A is clear of it
  const auto& T = m.tri[static_cast<std::size_t>(q.tri)];
  if (q.feat >= 4) return edge_contact(A, m.v[T[q.feat - 4]] + w.origin, away, L, g);
  const Vec3 qp = q.p + w.origin;
  const Vec3 qe = segment_min(A, m.v[T[q.feat - 1]] + w.origin, m.v[T[q.feat % 3]] + w.origin, qp, &qp, L, st);
  return edge_contact(A, qe, away, L, g);
}

namespace {

/// The cylinder shell's contact in three parts: the map and start of its wall minimum, the
/// minimum (wall_min, or its lanes), and the contact from q*.
struct CylinderSolve {
  WallMap m;
  double p[2] = {0, 0};
  double eps = 0;
  Vec3 cref = Vec3::Zero();
};

void cylinder_setup(const WorldPotential& A, const Wall& w, const WallWarm& warm, CylinderSolve& c) {
  const Vec3 start = warm.valid ? warm.q : A.centre;
  const Vec3 rel = start - w.origin;
  WallMap& m = c.m;
  m.kind = WallMap::kCylinder;
  m.o = w.origin;
  m.axis = w.normal;
  m.radius = w.radius;
  m.put_e1_through(start, (w.u - w.normal * w.normal.dot(w.u)).normalized());
  m.lo[1] = w.axial_min;
  m.hi[1] = w.axial_max;
  c.p[0] = 0;
  c.p[1] = rel.dot(w.normal);
  // Tie-break reference: the wall point nearest the centre (a flat face along the axis touches
  // the shell along a whole segment).
  c.eps = kEdgeTieBreak * flatness(A);
  if (c.eps > 0) c.cref = wall_closest_point(w, A.centre);  // wall_min reads it only then
}

/// cylinder_finish's support problem: A's deepest point below the plane through q* with normal n,
/// from pt and mu (mu <= 0: the solve does not run).
struct CylinderTail {
  SupportObj o;
  Vec3 pt = Vec3::Zero();
  double mu = 0;
};

/// cylinder_finish up to the deepest point's solve: true (and `touching` the result) when it is
/// settled before it (q* outside A; by the shell's ends, the edge contact), else the support
/// problem in t.
bool cylinder_settled(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                      const CylinderSolve& c, const Vec3& q, CylinderTail& t, bool& touching) {
  const double L = A.bound;
  const double* p = c.p;
  const WallMap& m = c.m;
  const bool interior = p[1] > w.axial_min && p[1] < w.axial_max;
  const Vec3 radial = (A.centre - w.origin) - w.normal * (A.centre - w.origin).dot(w.normal);
  const Vec3 dir = radial.norm() > 1e-14 * w.radius ? Vec3(radial.normalized()) : m.e1;
  const Vec3 fallback_n = radial.norm() < w.radius ? Vec3(-dir) : dir;
  Vec3 grad;
  const double fq = A.eval(q, &grad);
  warm.q = q;
  warm.valid = true;
  if (!(fq < 0)) {
    warm.mu = 0;
    touching = false;
    return true;
  }
  const double gn = grad.norm();
  const Vec3 n = gn > 1e-12 * L ? Vec3(-grad / gn) : fallback_n;
  if (!interior) {
    touching = edge_contact(A, q, n, L, g);
    return true;
  }
  // On the shell the wall is locally the plane through q* with normal n: the overlap is the
  // depth of A's deepest point p below it (a conservative force: d delta / dx = n).
  // Warm: last step's deepest point and multiplier; cold: from q* with mu = |grad f(q*)| (the
  // multiplier's value if q* were the deepest point).
  t.o.n = n;
  t.o.c = A.centre;
  t.o.eps = kSupportTieBreak * flatness(A) / L;
  t.pt = warm.mu > 0 ? warm.p : q;
  t.mu = warm.mu > 0 ? warm.mu : gn;
  return false;
}

/// cylinder_finish after the deepest point's Newton solve (`found`: it ran and converged, t.pt
/// and t.mu its result): the bisection where it did not, and the contact.
bool cylinder_rest(const WorldPotential& A, ContactGeom& g, WallWarm& warm, PotentialStats& st,
                   const Vec3& q, CylinderTail& t, bool found) {
  const double L = A.bound;
  Vec3& pt = t.pt;
  double& mu = t.mu;
  if (found) {
    ++st.fast;
  } else {
    pt = q;
    found = support_point(A, t.o, L, pt, mu, st.iterations);
  }
  warm.p = pt;
  warm.mu = found ? mu : 0;
  const Vec3& n = t.o.n;
  if (found) {
    const double delta = n.dot(q - pt);
    if (!(delta > 0)) return false;
    g.normal = n;
    g.overlap = delta;
    g.point = pt + n * (0.5 * delta);
    g.r_eff = A.curv;
    return true;
  }
  ++st.fallbacks;  // the line root below is the fallback
  return edge_contact(A, q, n, L, g);
}

bool cylinder_finish(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                     PotentialStats& st, const CylinderSolve& c, const Vec3& q) {
  CylinderTail t;
  bool touching = false;
  if (cylinder_settled(A, w, g, warm, c, q, t, touching)) return touching;
  const bool found = t.mu > 0 && support_newton(A, t.o, A.bound, t.pt, t.mu, st.iterations);
  return cylinder_rest(A, g, warm, st, q, t, found);
}

}  // namespace

namespace {

/// potential_wall's start on every wall: false (and the warm start cleared) when the wall misses
/// A's bounding sphere; else the solve is counted.
bool wall_reached(const WorldPotential& A, const Wall& w, WallWarm& warm, PotentialStats& st) {
  if (!wall_within(w, A.centre, A.bound)) {
    warm.valid = false;
    warm.mu = 0;
    return false;
  }
  ++st.solves;
  return true;
}

/// potential_wall on a panel or disk up to the deepest point: true (and `touching` the result)
/// when it is settled before it, else ns (the plane's normal towards A's centre) for the support
/// problem.
bool plane_settled(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm, Vec3& ns,
                   bool& touching) {
  // A plane wall: the contact is the deepest point p of A below the wall's plane (on the side
  // of A's centre), n the plane's normal, delta the depth of p; when p lies beyond the wall's
  // extent the wall meets A at its edge or rim instead.
  ns = (A.centre - w.origin).dot(w.normal) < 0 ? Vec3(-w.normal) : w.normal;
  if (ns.dot(A.centre - w.origin) >= A.bound) {  // the plane misses the bounding sphere
    warm.mu = 0;
    touching = false;
    return true;
  }
  if (A.nv > 0) {  // k = 0: the vertex spheres (exact for orthogonal planes, no iteration)
    warm.valid = false;
    touching = vertex_wall_contact(A, w, ns, g);
    return true;
  }
  return false;
}

/// potential_wall on a panel or disk from A's deepest point p below the plane (found: its solve
/// converged): the face contact, or the edge's or the rim's.
bool plane_contact(const WorldPotential& A, const Wall& w, const Vec3& ns, double L, const Vec3& p,
                   bool found, ContactGeom& g, WallWarm& warm, PotentialStats& st) {
  if (!found) ++st.fallbacks;  // p is the last iterate (the depth below is then approximate)
  const double delta = ns.dot(w.origin - p);
  if (!(delta > 0)) return false;
  const Vec3 rel = p - w.origin;
  WallMap m;
  m.o = w.origin;
  double pp[2];
  bool inside;
  if (w.kind == kWallPanel) {
    m.e1 = w.u;
    m.e2 = w.v;
    pp[0] = rel.dot(w.u);
    pp[1] = rel.dot(w.v);
    inside = std::abs(pp[0]) <= w.half_u && std::abs(pp[1]) <= w.half_v;
  } else {
    m.e1 = any_perpendicular(w.normal);
    m.e2 = w.normal.cross(m.e1);
    pp[0] = rel.dot(m.e1);
    pp[1] = rel.dot(m.e2);
    inside = pp[0] * pp[0] + pp[1] * pp[1] <= w.radius * w.radius;
  }
  if (inside) {
    g.normal = ns;
    g.overlap = delta;
    g.point = p + ns * (0.5 * delta);
    g.r_eff = A.curv;
    return true;
  }
  // The edge (panel: the sides p lies beyond, fixed; a corner when both) or the rim.
  const double eps = kEdgeTieBreak * flatness(A);
  Vec3 q;
  if (w.kind == kWallPanel) {
    m.lo[0] = -w.half_u;
    m.hi[0] = w.half_u;
    m.lo[1] = -w.half_v;
    m.hi[1] = w.half_v;
    for (int i = 0; i < 2; ++i) {
      const double hi = i == 0 ? w.half_u : w.half_v;
      pp[i] = std::clamp(pp[i], -hi, hi);
      if (std::abs(pp[i]) >= hi) m.lo[i] = m.hi[i] = pp[i];
    }
    q = wall_min(A, m, pp, L, st.iterations, eps, m.x(pp));
  } else {
    WallMap rim;
    rim.kind = WallMap::kCylinder;
    rim.o = w.origin;
    rim.axis = w.normal;
    rim.radius = w.radius;
    rim.put_e1_through(p, m.e1);
    rim.lo[1] = rim.hi[1] = 0;
    double pr[2] = {0, 0};
    q = wall_min(A, rim, pr, L, st.iterations, eps, rim.x(pr));
  }
  warm.q = q;
  warm.valid = true;
  return edge_contact(A, q, ns, L, g);
}

}  // namespace

bool potential_wall(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                    PotentialStats& st) {
  if (!wall_reached(A, w, warm, st)) return false;
  if (w.kind == kWallMesh) return potential_mesh(A, w, g, warm, st);
  const double L = A.bound;
  if (w.kind == kWallPanel || w.kind == kWallDisk) {
    Vec3 ns;
    bool touching = false;
    if (plane_settled(A, w, g, warm, ns, touching)) return touching;
    Vec3 p;
    const bool found = plane_support(A, ns, L, warm, p, st);
    return plane_contact(A, w, ns, L, p, found, g, warm, st);
  }
  // Cylinder shell.
  CylinderSolve c;
  cylinder_setup(A, w, warm, c);
  const Vec3 q = wall_min(A, c.m, c.p, L, st.iterations, c.eps, c.cref);
  return cylinder_finish(A, w, g, warm, st, c, q);
}

#if SS_LANES
namespace {

// wall_min on the cylinder shell for up to 8 particles at once, one per lane, where the tie-break
// term is 0 (every potential that is not nearly flat, TC105's included): its operations on plain
// doubles in its order, both sides of each test computed and one kept, so each lane ends on the
// one-particle form's point and parameters (tests/contact/potential_lanes_test.cpp).
template <int NP>
struct WallLanes {
  SideLanes<NP> a;
  alignas(64) double ox[8], oy[8], oz[8], e1x[8], e1y[8], e1z[8], e2x[8], e2y[8], e2z[8];
  alignas(64) double ax[8], ay[8], az[8], rad[8], lo0[8], hi0[8], lo1[8], hi1[8], L[8];
  // The parameters (in and out), the point q* (out), 1 for a lane that runs (in).
  alignas(64) double p0[8], p1[8], qx[8], qy[8], qz[8], run[8];
};

SS_LANES_TARGET [[gnu::always_inline]] inline V8 abs8(V8 x) {  // std::abs: the sign bit cleared
  return reinterpret_cast<V8>(reinterpret_cast<M8>(x) & (M8{} + 0x7fffffffffffffffLL));
}
SS_LANES_TARGET [[gnu::always_inline]] inline V8 clamp8(V8 v, V8 lo, V8 hi) {
  return sel(v < lo, lo, sel(hi < v, hi, v));  // std::clamp
}

// Eigen's product of a symmetric 3x3 matrix (lower triangle 00, 10, 20, 11, 21, 22) and a
// 3-vector: rows 0 and 1 summed as (c0 + c1) + c2, row 2 as c0 + (c1 + c2).
SS_LANES_TARGET [[gnu::always_inline]] inline void matvec8(const V8* H, V8 x, V8 y, V8 z, V8& rx, V8& ry, V8& rz) {
  rx = (H[0] * x + H[1] * y) + H[2] * z;
  ry = (H[1] * x + H[3] * y) + H[4] * z;
  rz = H[2] * x + (H[4] * y + H[5] * z);
}

// A cylinder shell's WallMap in 8 lanes: origin, the two radial directions, the axis, the radius.
struct Cyl8 {
  V8 ox, oy, oz, e1x, e1y, e1z, e2x, e2y, e2z, ax, ay, az, rad;
};
// WallMap::at on it: the point at angle parameter p0 (t = tan(phi / 2)) and height p1, with t and
// 1 / (1 + t^2).
SS_LANES_TARGET [[gnu::always_inline]] inline void cyl_at8(const Cyl8& m, V8 p0, V8 p1, V8& x, V8& y, V8& z,
                                                           V8& t, V8& h) {
  t = p0;
  const V8 t2 = t * t;
  h = 1.0 / (1.0 + t2);
  const V8 c = (1.0 - t2) * h, s = 2.0 * t * h;
  x = (m.ox + p1 * m.ax) + m.rad * (c * m.e1x + s * m.e2x);
  y = (m.oy + p1 * m.ay) + m.rad * (c * m.e1y + s * m.e2y);
  z = (m.oz + p1 * m.az) + m.rad * (c * m.e1z + s * m.e2z);
}
// Lane j of the result holds lane p[j] of v.
SS_LANES_TARGET [[gnu::always_inline]] inline V8 shuf8(V8 v, M8 p) { return __builtin_shuffle(v, p); }
SS_LANES_TARGET [[gnu::always_inline]] inline Cyl8 shuf8(const Cyl8& m, M8 p) {
  return {shuf8(m.ox, p),  shuf8(m.oy, p),  shuf8(m.oz, p),  shuf8(m.e1x, p), shuf8(m.e1y, p),
          shuf8(m.e1z, p), shuf8(m.e2x, p), shuf8(m.e2y, p), shuf8(m.e2z, p), shuf8(m.ax, p),
          shuf8(m.ay, p),  shuf8(m.az, p),  shuf8(m.rad, p)};
}

// The last trial step of the wall minimum's line search: 40 trials, t = 1, 1/2, ..., 2^-39.
constexpr double kLastTrial = 0x1p-39;

template <int NP>
SS_LANES_TARGET void wall_min_lanes(WallLanes<NP>& K, std::uint64_t& iters) {
  const SideLanes<NP>& S = K.a;
  const Blend8 sb = blend8(S);
  const Cyl8 cyl{ld(K.ox),  ld(K.oy),  ld(K.oz),  ld(K.e1x), ld(K.e1y), ld(K.e1z), ld(K.e2x),
                 ld(K.e2y), ld(K.e2z), ld(K.ax),  ld(K.ay),  ld(K.az),  ld(K.rad)};
  const V8 e1x = cyl.e1x, e1y = cyl.e1y, e1z = cyl.e1z, e2x = cyl.e2x, e2y = cyl.e2y, e2z = cyl.e2z;
  const V8 ax = cyl.ax, ay = cyl.ay, az = cyl.az, rad = cyl.rad;
  const V8 lo0 = ld(K.lo0), hi0 = ld(K.hi0), lo1 = ld(K.lo1), hi1 = ld(K.hi1), L = ld(K.L);
  V8 P0 = clamp8(ld(K.p0), lo0, hi0), P1 = clamp8(ld(K.p1), lo1, hi1);
  V8 X, Y, Z, T, Hh;
  cyl_at8(cyl, P0, P1, X, Y, Z, T, Hh);
  V8 gx, gy, gz, H[6];
  V8 f = eval8<NP, true>(S, sb, X, Y, Z, gx, gy, gz, H);
  M8 run = ld(K.run) > 0.0;
  for (int it = 0; it < 60; ++it) {
    const int running = count8(run);
    if (running == 0) break;
    iters += static_cast<std::uint64_t>(running);
    // WallMap::jac.
    const V8 t2 = T * T, h2 = Hh * Hh, h3 = h2 * Hh;
    const V8 a1 = -4.0 * T * h2, b1 = 2.0 * (1.0 - t2) * h2;
    const V8 j0x = rad * (a1 * e1x + b1 * e2x), j0y = rad * (a1 * e1y + b1 * e2y), j0z = rad * (a1 * e1z + b1 * e2z);
    const V8 s1 = (12.0 * t2 - 4.0) * h3, s2 = 4.0 * T * (t2 - 3.0) * h3;
    const V8 vx = s1 * e1x + s2 * e2x, vy = s1 * e1y + s2 * e2y, vz = s1 * e1z + s2 * e2z;
    const V8 c00 = rad * ((vx * gx + vy * gy) + vz * gz);
    const V8 g20 = (j0x * gx + j0y * gy) + j0z * gz, g21 = (ax * gx + ay * gy) + az * gz;
    V8 hx, hy, hz;
    matvec8(H, j0x, j0y, j0z, hx, hy, hz);
    const V8 h00 = ((j0x * hx + j0y * hy) + j0z * hz) + c00;
    matvec8(H, ax, ay, az, hx, hy, hz);
    const V8 h01 = (j0x * hx + j0y * hy) + j0z * hz, h11 = (ax * hx + ay * hy) + az * hz;
    const M8 fixed0 = ((P0 <= lo0) & (g20 > 0.0)) | ((P0 >= hi0) & (g20 < 0.0)) | (lo0 == hi0);
    const M8 fixed1 = ((P1 <= lo1) & (g21 > 0.0)) | ((P1 >= hi1) & (g21 < 0.0)) | (lo1 == hi1);
    const V8 sa = abs8(h00) + abs8(h11);
    const V8 sc = sel(sa < 1e-300, splat(1e-300), sa);
    // Both free: the 2x2 Newton step, its diagonal shifted until it is positive definite.
    V8 n0{}, n1{}, shift{};
    M8 done = V8{} != V8{};
    for (int tr = 0; tr < 10; ++tr) {
      const V8 a = h00 + shift, c = h11 + shift;
      const V8 det = a * c - h01 * h01;
      const M8 take = ~done & (a > 0.0) & (det > 0.0);
      n0 = sel(take, -(c * g20 - h01 * g21) / det, n0);
      n1 = sel(take, -(a * g21 - h01 * g20) / det, n1);
      done |= take;
      if (!any8(~done)) break;  // the tries left would change no lane's step
      shift = sel(shift == 0.0, 1e-8 * sc, shift * 100.0);
    }
    // Else each free parameter on its own.
    const V8 d0 = sel(h00 > 1e-8 * sc, h00, sc), d1 = sel(h11 > 1e-8 * sc, h11, sc);
    const M8 free = ~fixed0 & ~fixed1;
    const V8 st0 = sel(free, n0, sel(fixed0, V8{}, -g20 / d0));
    const V8 st1 = sel(free, n1, sel(fixed1, V8{}, -g21 / d1));
    // The line search on values alone: the trials t = 1, 1/2, ..., 2^-39, the first that
    // decreases f enough taken.
    V8 tt = splat(1.0), Q0 = P0, Q1 = P1, QX = X, QY = Y, QZ = Z, QT = T, QH = Hh, fn = f;
    M8 searching = run, ok = V8{} != V8{};
    for (;;) {
      searching &= tt >= kLastTrial;
      const int ns = count8(searching);
      if (ns == 0) break;
      if (ns > 2) {  // one trial per lane
        const V8 c0 = clamp8(P0 + tt * st0, lo0, hi0), c1 = clamp8(P1 + tt * st1, lo1, hi1);
        V8 cx, cy, cz, ct, ch, g_unused_x, g_unused_y, g_unused_z;
        cyl_at8(cyl, c0, c1, cx, cy, cz, ct, ch);
        const V8 fc = eval8<NP, false>(S, sb, cx, cy, cz, g_unused_x, g_unused_y, g_unused_z, nullptr);
        const V8 dec = g20 * (c0 - P0) + g21 * (c1 - P1);
        const M8 acc = searching & (fc <= f + 1e-4 * dec);
        Q0 = sel(acc, c0, Q0);
        Q1 = sel(acc, c1, Q1);
        QX = sel(acc, cx, QX);
        QY = sel(acc, cy, QY);
        QZ = sel(acc, cz, QZ);
        QT = sel(acc, ct, QT);
        QH = sel(acc, ch, QH);
        fn = sel(acc, fc, fn);
        ok |= acc;
        searching &= ~acc;
        tt = sel(searching, tt * 0.5, tt);
        continue;
      }
      // One or two lanes still search (a step whose decrease is lost in rounding halves many
      // times): their next trials spread over all eight lanes, 8 / ns each, in one evaluation.
      // Each trial is the one-lane trial's arithmetic at the same t (a power of 2, exact), and
      // each lane takes the first of its trials that the one-lane search would accept.
      const int per = 8 / ns;
      int lane_of[2] = {};
      for (int l = 0, q = 0; l < 8; ++l)
        if (searching[l] != 0) lane_of[q++] = l;
      // Slot j: trial j % per of lane lane_of[j / per]; the slots past ns * per repeat slot 0.
      M8 pv;
      V8 ts;
      for (int j = 0; j < 8; ++j) {
        const int k = j < ns * per ? j : 0, l = lane_of[k / per];
        double t = tt[l];
        for (int h = 0; h < k % per; ++h) t *= 0.5;
        pv[j] = l;
        ts[j] = t;
      }
      SideLanes<NP> TS;
      for (int i = 0; i < NP; ++i) {
        st8(TS.nx[i], shuf8(ld(S.nx[i]), pv));
        st8(TS.ny[i], shuf8(ld(S.ny[i]), pv));
        st8(TS.nz[i], shuf8(ld(S.nz[i]), pv));
        st8(TS.d[i], shuf8(ld(S.d[i]), pv));
      }
      const Blend8 tb{shuf8(sb.k, pv),  shuf8(sb.r, pv),  shuf8(sb.R, pv),
                      shuf8(sb.ox, pv), shuf8(sb.oy, pv), shuf8(sb.oz, pv)};
      const V8 pP0 = shuf8(P0, pv), pP1 = shuf8(P1, pv);
      const V8 c0 = clamp8(pP0 + ts * shuf8(st0, pv), shuf8(lo0, pv), shuf8(hi0, pv));
      const V8 c1 = clamp8(pP1 + ts * shuf8(st1, pv), shuf8(lo1, pv), shuf8(hi1, pv));
      V8 cx, cy, cz, ct, ch, g_unused_x, g_unused_y, g_unused_z;
      cyl_at8(shuf8(cyl, pv), c0, c1, cx, cy, cz, ct, ch);
      const V8 fc = eval8<NP, false>(TS, tb, cx, cy, cz, g_unused_x, g_unused_y, g_unused_z, nullptr);
      const V8 dec = shuf8(g20, pv) * (c0 - pP0) + shuf8(g21, pv) * (c1 - pP1);
      const M8 acc = fc <= shuf8(f, pv) + 1e-4 * dec;
      for (int qi = 0; qi < ns; ++qi) {
        const int l = lane_of[qi];
        bool taken = false;
        for (int j = qi * per; j < (qi + 1) * per && ts[j] >= kLastTrial && !taken; ++j) {
          if (acc[j] == 0) continue;
          Q0[l] = c0[j], Q1[l] = c1[j], QX[l] = cx[j], QY[l] = cy[j], QZ[l] = cz[j];
          QT[l] = ct[j], QH[l] = ch[j], fn[l] = fc[j];
          ok[l] = -1;
          searching[l] = 0;
          taken = true;
        }
        // Else its next trial (below kLastTrial where its search has run out).
        if (!taken) tt[l] = ts[(qi + 1) * per - 1] * 0.5;
      }
    }
    const M8 go = run & ok;  // lanes without an accepted point stop where they are
    const V8 mx = QX - X, my = QY - Y, mz = QZ - Z;
    const V8 move = vsqrt((mx * mx + my * my) + mz * mz);
    P0 = sel(go, Q0, P0);
    P1 = sel(go, Q1, P1);
    X = sel(go, QX, X);
    Y = sel(go, QY, Y);
    Z = sel(go, QZ, Z);
    T = sel(go, QT, T);
    Hh = sel(go, QH, Hh);
    f = sel(go, fn, f);
    run = go & ~(move <= 1e-14 * L);
    if (any8(run)) {  // the gradient and Hessian at the new point, for the next iteration
      V8 ex, ey, ez, E[6];
      (void)eval8<NP, true>(S, sb, X, Y, Z, ex, ey, ez, E);
      gx = sel(run, ex, gx);
      gy = sel(run, ey, gy);
      gz = sel(run, ez, gz);
      for (int e = 0; e < 6; ++e) H[e] = sel(run, E[e], H[e]);
    }
  }
  st8(K.p0, P0);
  st8(K.p1, P1);
  st8(K.qx, X);
  st8(K.qy, Y);
  st8(K.qz, Z);
}

template <int NP>
void wall_group(const WorldPotential* const A[], CylinderSolve* c, const int* idx, int nl,
                Vec3* q, std::uint64_t& iters) {
  WallLanes<NP> K;
  for (int j = 0; j < 8; ++j) {
    const int i = idx[j < nl ? j : 0];  // lanes past nl copy the first particle, and do not run
    put_side<NP>(*A[i], j, K.a);
    const WallMap& m = c[i].m;
    put3(K.ox, K.oy, K.oz, j, m.o);
    put3(K.e1x, K.e1y, K.e1z, j, m.e1);
    put3(K.e2x, K.e2y, K.e2z, j, m.e2);
    put3(K.ax, K.ay, K.az, j, m.axis);
    K.rad[j] = m.radius;
    K.lo0[j] = m.lo[0];
    K.hi0[j] = m.hi[0];
    K.lo1[j] = m.lo[1];
    K.hi1[j] = m.hi[1];
    K.L[j] = A[i]->bound;
    K.p0[j] = c[i].p[0];
    K.p1[j] = c[i].p[1];
    K.run[j] = j < nl ? 1.0 : 0.0;
  }
  wall_min_lanes<NP>(K, iters);
  for (int j = 0; j < nl; ++j) {
    const int i = idx[j];
    c[i].p[0] = K.p0[j];
    c[i].p[1] = K.p1[j];
    q[i] = Vec3(K.qx[j], K.qy[j], K.qz[j]);
  }
}

// support_newton for up to 8 particles at once, one per lane (each with its own objective, any
// tie-break weight): its operations on plain doubles in its order, every test computed and the
// lane stopped where the one-particle form returns, so each lane ends on that form's point and
// multiplier (tests/contact/potential_lanes_test.cpp).
template <int NP>
struct SupportLanes {
  SideLanes<NP> a;
  // The objective (n, c, eps), L and the tolerances (in); the point and multiplier (in and out),
  // 1 for a lane that runs (in), 1 where the solve converged (out).
  alignas(64) double nx[8], ny[8], nz[8], cx[8], cy[8], cz[8], eps[8], L[8], tstep[8], tweight[8];
  alignas(64) double x[8], y[8], z[8], mu[8], run[8], found[8];
};

template <int NP>
SS_LANES_TARGET void support_lanes(SupportLanes<NP>& K, std::uint64_t& iters) {
  const SideLanes<NP>& S = K.a;
  const Blend8 sb = blend8(S);
  const V8 nx = ld(K.nx), ny = ld(K.ny), nz = ld(K.nz), cx = ld(K.cx), cy = ld(K.cy), cz = ld(K.cz);
  const V8 eps = ld(K.eps), L = ld(K.L), tstep = ld(K.tstep), tweight = ld(K.tweight);
  // SupportObj::hess: eps (I - n n^T), its lower triangle.
  const V8 o00 = eps * (1.0 - nx * nx), o10 = eps * (0.0 - ny * nx), o20 = eps * (0.0 - nz * nx);
  const V8 o11 = eps * (1.0 - ny * ny), o21 = eps * (0.0 - nz * ny), o22 = eps * (1.0 - nz * nz);
  V8 X = ld(K.x), Y = ld(K.y), Z = ld(K.z), MU = ld(K.mu);
  M8 run = ld(K.run) > 0.0, found = V8{} != V8{};
  for (int it = 0; it < 12; ++it) {
    const int running = count8(run);
    if (running == 0) break;
    iters += static_cast<std::uint64_t>(running);
    V8 gx, gy, gz, H[6];
    const V8 f = eval8<NP, true>(S, sb, X, Y, Z, gx, gy, gz, H);
    // SupportObj::grad.
    const V8 dx = X - cx, dy = Y - cy, dz = Z - cz;
    const V8 dn = (nx * dx + ny * dy) + nz * dz;
    const V8 ax = nx + eps * (dx - nx * dn), ay = ny + eps * (dy - ny * dn), az = nz + eps * (dz - nz * dn);
    const V8 r1x = gx + MU * ax, r1y = gy + MU * ay, r1z = gz + MU * az;
    // Chol3 of H + mu hess.
    const Chol8 llt = chol8(H[0] + MU * o00, H[1] + MU * o10, H[2] + MU * o20, H[3] + MU * o11,
                            H[4] + MU * o21, H[5] + MU * o22);
    const M8 ok = llt.ok;
    V8 hrx, hry, hrz, hax, hay, haz;
    solve8(llt, r1x, r1y, r1z, hrx, hry, hrz);
    solve8(llt, ax, ay, az, hax, hay, haz);
    const V8 s = (gx * hax + gy * hay) + gz * haz;
    const M8 s_ok = (s < 0.0) & finite8(s);
    const V8 dmu = (f - ((gx * hrx + gy * hry) + gz * hrz)) / s;
    const V8 px = -(hrx + hax * dmu), py = -(hry + hay * dmu), pz = -(hrz + haz * dmu);
    const V8 mun = MU + dmu;
    const M8 mu_ok = (mun > 0.0) & finite8(px) & finite8(py) & finite8(pz);
    const M8 step = run & ok & s_ok & mu_ok;
    X = sel(step, X + px, X);
    Y = sel(step, Y + py, Y);
    Z = sel(step, Z + pz, Z);
    MU = sel(step, mun, MU);
    const M8 conv = step & (vsqrt((px * px + py * py) + pz * pz) <= tstep * L) & (abs8(dmu) <= tweight * MU);
    found |= conv;
    run = step & ~conv;  // a failed test ends a lane as the one-particle form returns false
  }
  st8(K.x, X);
  st8(K.y, Y);
  st8(K.z, Z);
  st8(K.mu, MU);
  st8(K.found, sel(found, splat(1.0), V8{}));
}

// support_newton of the nl particles A[idx[q]] from x[q], mu[q] (updated where found[q]).
template <int NP>
void support_group(const WorldPotential* const A[], const SupportObj* o, const int* idx, int nl,
                   Vec3* x, double* mu, bool* found, std::uint64_t& iters) {
  SupportLanes<NP> K;
  for (int j = 0; j < 8; ++j) {
    const int q = j < nl ? j : 0;  // lanes past nl copy the first particle, and do not run
    const WorldPotential& a = *A[idx[q]];
    put_side<NP>(a, j, K.a);
    const SolveTol tol = solve_tol(a.tol);
    put3(K.nx, K.ny, K.nz, j, o[q].n);
    put3(K.cx, K.cy, K.cz, j, o[q].c);
    K.eps[j] = o[q].eps;
    K.L[j] = a.bound;
    K.tstep[j] = tol.step;
    K.tweight[j] = tol.weight;
    put3(K.x, K.y, K.z, j, x[q]);
    K.mu[j] = mu[q];
    K.run[j] = j < nl ? 1.0 : 0.0;
  }
  support_lanes<NP>(K, iters);
  for (int q = 0; q < nl; ++q) {
    found[q] = K.found[q] > 0;
    if (found[q]) {
      x[q] = Vec3(K.x[q], K.y[q], K.z[q]);
      mu[q] = K.mu[q];
    }
  }
}

}  // namespace
#endif  // SS_LANES

int potential_walls(const WorldPotential* const A[], const Wall* const W[], int m,
                    ContactGeom* const g[], WallWarm warm[], bool touching[], PotentialStats& st,
                    bool lanes, int* supports_in_lanes) {
  if (m > kPairLanes)
    return in_groups(m, [&](int j, int n) {
      return potential_walls(A + j, W + j, n, g + j, warm + j, touching + j, st, lanes, supports_in_lanes);
    });
#if SS_LANES
  if (lanes && m > 1 && cpu_has_lanes()) {
    // potential_wall in three parts. Up to the cylinder's wall minimum and the planes' support
    // problem; the minima in lanes; the cylinders' support problem set up from them; the warm
    // support solves of both in lanes; the rest one particle at a time. Mesh walls, cold plane
    // solves and nearly flat potentials against a cylinder (tie-break term not 0) go one
    // particle at a time whole.
    enum Part : std::uint8_t { kWhole, kCylinder, kPlane };
    Part part[kPairLanes] = {};
    CylinderSolve c[kPairLanes];
    CylinderTail tail[kPairLanes];
    Vec3 q[kPairLanes], ns[kPairLanes];
    int idx[kPairLanes];
    int nl = 0, np = 0;
    for (int j = 0; j < m; ++j) {
      const WorldPotential& a = *A[j];
      const Wall& w = *W[j];
      const bool plane = w.kind == kWallPanel || w.kind == kWallDisk;
      if (!(plane || (w.kind == kWallCylinder && flatness(a) == 0.0))) {
        touching[j] = potential_wall(a, w, *g[j], warm[j], st);
        continue;
      }
      if (!wall_reached(a, w, warm[j], st)) {
        touching[j] = false;
        continue;
      }
      if (plane) {
        if (plane_settled(a, w, *g[j], warm[j], ns[j], touching[j])) continue;
        part[j] = kPlane;
        tail[j].o = plane_objective(a, ns[j], a.bound);
        tail[j].pt = warm[j].p;
        tail[j].mu = warm[j].mu;  // > 0: the warm solve runs
        continue;
      }
      cylinder_setup(a, w, warm[j], c[j]);
      part[j] = kCylinder;
      idx[nl++] = j;
      np = std::max(np, a.n);
    }
    if (nl == 1) {  // one particle: the one-particle minimum
      const int j = idx[0];
      q[j] = wall_min(*A[j], c[j].m, c[j].p, A[j]->bound, st.iterations, c[j].eps, c[j].cref);
    } else if (nl > 1) {
      if (np <= 4)
        wall_group<4>(A, c, idx, nl, q, st.iterations);
      else if (np <= 8)
        wall_group<8>(A, c, idx, nl, q, st.iterations);
      else if (np <= 16)
        wall_group<16>(A, c, idx, nl, q, st.iterations);
      else
        wall_group<kMaxPotentialPlanes>(A, c, idx, nl, q, st.iterations);
    }
    // The support solves that run: the planes' warm ones, the cylinders' with mu > 0.
    SupportObj so[kPairLanes];
    Vec3 sx[kPairLanes];
    double smu[kPairLanes];
    bool sfound[kPairLanes] = {}, found[kPairLanes] = {};
    int sidx[kPairLanes];
    int ns_run = 0, nps = 0;
    for (int j = 0; j < m; ++j) {
      if (part[j] == kCylinder &&
          cylinder_settled(*A[j], *W[j], *g[j], warm[j], c[j], q[j], tail[j], touching[j])) {
        part[j] = kWhole;
        continue;
      }
      if (part[j] == kWhole || !(tail[j].mu > 0)) continue;
      so[ns_run] = tail[j].o;
      sx[ns_run] = tail[j].pt;
      smu[ns_run] = tail[j].mu;
      sidx[ns_run++] = j;
      nps = std::max(nps, A[j]->n);
    }
    if (ns_run == 1) {
      const int j = sidx[0];
      found[j] = support_newton(*A[j], tail[j].o, A[j]->bound, tail[j].pt, tail[j].mu, st.iterations);
    } else if (ns_run > 1) {
      if (nps <= 4)
        support_group<4>(A, so, sidx, ns_run, sx, smu, sfound, st.iterations);
      else if (nps <= 8)
        support_group<8>(A, so, sidx, ns_run, sx, smu, sfound, st.iterations);
      else if (nps <= 16)
        support_group<16>(A, so, sidx, ns_run, sx, smu, sfound, st.iterations);
      else
        support_group<kMaxPotentialPlanes>(A, so, sidx, ns_run, sx, smu, sfound, st.iterations);
      for (int qn = 0; qn < ns_run; ++qn) {
        const int j = sidx[qn];
        found[j] = sfound[qn];
        if (found[j]) {
          tail[j].pt = sx[qn];
          tail[j].mu = smu[qn];
        }
      }
    }
    for (int j = 0; j < m; ++j) {
      if (part[j] == kCylinder) {
        touching[j] = cylinder_rest(*A[j], *g[j], warm[j], st, q[j], tail[j], found[j]);
      } else if (part[j] == kPlane) {
        const WorldPotential& a = *A[j];
        Vec3 p = tail[j].pt;
        const bool f = plane_support_rest(a, tail[j].o, a.bound, warm[j], p, tail[j].mu, found[j], st);
        touching[j] = plane_contact(a, *W[j], ns[j], a.bound, p, f, *g[j], warm[j], st);
      }
    }
    if (supports_in_lanes && ns_run > 1) *supports_in_lanes += ns_run;
    return nl > 1 ? nl : 0;
  }
#endif
  for (int j = 0; j < m; ++j) touching[j] = potential_wall(*A[j], *W[j], *g[j], warm[j], st);
  return 0;
}

}  // namespace ss::pairs
