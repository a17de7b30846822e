#include "contact/pairs/potential_contact.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace ss::pairs {

WorldPotential posed_potential(const PotentialGeometry& g, const Vec3& x, const Mat3& Rm) {
  WorldPotential P;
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
  return P;
}

WorldPotential sphere_potential(const Vec3& c, double r) {
  WorldPotential P;
  P.n = 0;
  P.k = 1;
  P.R = r;
  P.o = c;
  P.centre = c;
  P.bound = r;
  P.curv = r;
  return P;
}

double potential_line_root(const WorldPotential& P, const Vec3& x0, const Vec3& u) {
  Vec3 g0;
  const double f0 = P.eval(x0, &g0);
  return potential_line_root(P, x0, u, f0, g0);
}

double potential_line_root(const WorldPotential& P, const Vec3& x0, const Vec3& u, double f0,
                           const Vec3& g0) {
  double s = (x0 - P.centre).norm() + P.bound;
  Vec3 g;
  // Start: the tangent step from x0, -f(x0) / (g(x0) . u), which lands on or outside the surface
  // because f is convex (f(x0 + s u) >= f(x0) + s g . u = 0); for a shallow contact it is already
  // within round-off of the root. Otherwise the far side of the bounding sphere.
  const double slope0 = g0.dot(u);
  if (f0 < 0 && slope0 > 0) s = std::min(s, -f0 / slope0);
  double f = P.eval(x0 + s * u, &g);
  for (int i = 0; f < 0 && i < 60; ++i) {  // only if the bound was not enclosing
    s *= 2.0;
    f = P.eval(x0 + s * u, &g);
  }
  // Newton from outside on the convex restriction: monotone toward the root.
  for (int it = 0; it < 100; ++it) {
    const double fp = g.dot(u);
    if (!(fp > 0)) break;
    const double ds = f / fp;
    s -= ds;
    f = P.eval(x0 + s * u, &g);
    if (std::abs(ds) <= 1e-15 * (s + P.bound) || f <= 0) break;
  }
  return std::max(s, 0.0);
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


/// Warm-started Newton on the optimality system of min_x max(f_A, f_B) in (x, w) jointly:
///   F1 = (1 - w) g_A + w g_B = 0,  F2 = f_B - f_A = 0,
///   J = [[H_w, u], [u^T, 0]], u = g_B - g_A (one Cholesky of the 3x3 H_w per iteration).
/// Each iterate also gives a separation certificate: (1 - w) f_A + w f_B is strongly convex with
/// modulus m = 2 ((1 - w) k_A + w k_B) (H >= 2 k I), so its minimum is at least
/// h(x) - |grad h(x)|^2 / (2 m); when that is positive the bodies are apart (weak duality).
/// Returns kFailed (the caller runs the nested solve) when w leaves (0, 1), H_w is not positive
/// definite (k = 0 with fewer than three active planes), or 12 iterations do not converge.
Solve kkt_newton(const WorldPotential& A, const WorldPotential& B, double L, Inner& in, double& w,
                 std::uint64_t& iters) {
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
      if (lower > 1e-12 * L * L) return Solve::kApart;
    }
    const Vec3 u = in.gB - in.gA;
    Eigen::LLT<Mat3> llt(in.H);
    if (llt.info() != Eigen::Success) return Solve::kFailed;
    const Vec3 hF = llt.solve(F1), hu = llt.solve(u);
    const double s = u.dot(hu);
    if (!(s > 0) || !std::isfinite(s)) return Solve::kFailed;
    const double dw = (F2 - u.dot(hF)) / s;
    const Vec3 p = -(hF + hu * dw);
    const double wn = w + dw;
    if (!(wn > 0 && wn < 1) || !p.allFinite()) return Solve::kFailed;
    in.x += p;
    w = wn;
    if (p.norm() <= 1e-11 * L && std::abs(dw) <= 1e-9) {
      // Values and gradients at the final point (the caller needs no Hessian).
      in.fA = A.eval(in.x, &in.gA);
      in.fB = B.eval(in.x, &in.gB);
      return std::max(in.fA, in.fB) < 0 ? Solve::kOverlap : Solve::kApart;
    }
  }
  return Solve::kFailed;
}

}  // namespace

bool potential_pair(const WorldPotential& A, const WorldPotential& B, ContactGeom& g,
                    PairWarm& warm, PotentialStats& st) {
  const Vec3 dc = A.centre - B.centre;
  const double rs = A.bound + B.bound;
  if (dc.squaredNorm() >= rs * rs) {  // bounding spheres apart
    warm.w = 0;
    return false;
  }
  ++st.solves;
  const double L = std::max(A.bound, B.bound);
  const Vec3 cold_x = B.centre + dc * (B.bound / rs);
  Inner in;
  double w = warm.w > 0 ? warm.w : 0.5;
  in.x = warm.w > 0 ? warm.x : cold_x;
  Solve s = kkt_newton(A, B, L, in, w, st.iterations);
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
  warm.w = std::max(w, 1e-12);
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
    n = dc;
  if (!(n.norm() > 0)) n = Vec3::UnitZ();
  n.normalize();
  const double sB = potential_line_root(B, x, n, in.fB, in.gB);
  const double sA = potential_line_root(A, x, -n, in.fA, in.gA);
  g.normal = n;
  g.overlap = sA + sB;
  g.point = x + n * (0.5 * (sB - sA));
  g.r_eff = A.curv * B.curv / (A.curv + B.curv);
  return g.overlap > 0;
}

namespace {

/// A map from 2 wall parameters to a world point, with its Jacobian and the curvature term.
struct WallMap {
  enum Kind { kPlane, kCylinder } kind = kPlane;
  Vec3 o, e1, e2, axis;
  double radius = 0;
  double lo[2] = {-1e300, -1e300}, hi[2] = {1e300, 1e300};
  Vec3 x(const double* p) const {
    if (kind == kPlane) return o + p[0] * e1 + p[1] * e2;
    return o + p[1] * axis + radius * (std::cos(p[0]) * e1 + std::sin(p[0]) * e2);
  }
  void jac(const double* p, Vec3& j0, Vec3& j1, double& c00, const Vec3& g) const {
    if (kind == kPlane) {
      j0 = e1;
      j1 = e2;
      c00 = 0;
      return;
    }
    const double c = std::cos(p[0]), s = std::sin(p[0]);
    j0 = radius * (-s * e1 + c * e2);
    j1 = axis;
    c00 = -radius * (c * e1 + s * e2).dot(g);
  }
};

/// Projected Newton for min f_A(map(p)) within the parameter box; returns the point.
Vec3 wall_min(const WorldPotential& A, const WallMap& m, double* p, double L, std::uint64_t& iters) {
  for (int i = 0; i < 2; ++i) p[i] = std::clamp(p[i], m.lo[i], m.hi[i]);
  Vec3 g;
  Mat3 H;
  double f = A.eval(m.x(p), &g, &H);
  for (int it = 0; it < 60; ++it) {
    ++iters;
    Vec3 j0, j1;
    double c00;
    m.jac(p, j0, j1, c00, g);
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
    Vec3 gn;
    Mat3 Hn;
    bool ok = false;
    for (int ls = 0; ls < 40; ++ls) {
      for (int i = 0; i < 2; ++i) pn[i] = std::clamp(p[i] + t * step[i], m.lo[i], m.hi[i]);
      fn = A.eval(m.x(pn), &gn, &Hn);
      const double dec = g2[0] * (pn[0] - p[0]) + g2[1] * (pn[1] - p[1]);
      if (fn <= f + 1e-4 * dec) {
        ok = true;
        break;
      }
      t *= 0.5;
    }
    if (!ok) break;
    const double move = (m.x(pn) - m.x(p)).norm();
    p[0] = pn[0];
    p[1] = pn[1];
    f = fn;
    g = gn;
    H = Hn;
    if (move <= 1e-14 * L) break;
  }
  return m.x(p);
}

/// Deepest point of A along -n: argmin n . x over f <= 0. x_mu = argmin f + mu n . x (Newton with
/// backtracking); g(mu) = f(x_mu) increases with mu, dg/dmu = mu n^T H^-1 n; Newton on mu inside
/// a bisection bracket. Returns false when it did not converge.
bool support_point(const WorldPotential& A, const Vec3& n, double L, Vec3& x, double& mu_out,
                   std::uint64_t& iters) {
  double lo = 0, hi = 1e300, mu = 2 * L;
  Vec3 g;
  Mat3 H;
  for (int outer = 0; outer < 60; ++outer) {
    double phi = A.eval(x, &g, &H) + mu * n.dot(x);
    for (int it = 0; it < 60; ++it) {
      ++iters;
      const Vec3 gr = g + mu * n;
      if (gr.norm() <= 1e-13 * L) break;
      const Vec3 p = newton_step(H, gr);
      double t = 1;
      Vec3 xn = x + p, gn;
      Mat3 Hn;
      double pn = A.eval(xn, &gn, &Hn) + mu * n.dot(xn);
      while (!(pn <= phi + 1e-4 * t * gr.dot(p)) && t > 1e-12) {
        t *= 0.5;
        xn = x + t * p;
        pn = A.eval(xn, &gn, &Hn) + mu * n.dot(xn);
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
    Eigen::LDLT<Mat3> ldlt(H);
    const double dg = mu * n.dot(ldlt.solve(n));
    double mn = dg > 0 && std::isfinite(dg) ? mu - f / dg : -1;
    if (!(mn > lo && mn < hi)) mn = hi < 1e299 ? 0.5 * (lo + hi) : 2 * mu;
    if (hi - lo <= 1e-15 * hi) return true;
    mu = mn;
  }
  return false;
}

/// The same support point by Newton on its optimality system g + mu n = 0, f = 0 in (x, mu)
/// jointly, from a warm (x, mu); false when mu leaves (0, inf), H is not positive definite or 12
/// iterations do not converge.
bool support_newton(const WorldPotential& A, const Vec3& n, double L, Vec3& x, double& mu,
                    std::uint64_t& iters) {
  Vec3 g;
  Mat3 H;
  for (int it = 0; it < 12; ++it) {
    ++iters;
    const double f = A.eval(x, &g, &H);
    const Vec3 r1 = g + mu * n;
    Eigen::LLT<Mat3> llt(H);
    if (llt.info() != Eigen::Success) return false;
    const Vec3 hr = llt.solve(r1), hn = llt.solve(n);
    const double s = g.dot(hn);
    if (!(s < 0) || !std::isfinite(s)) return false;
    const double dmu = (f - g.dot(hr)) / s;
    const Vec3 p = -(hr + hn * dmu);
    const double mun = mu + dmu;
    if (!(mun > 0) || !p.allFinite()) return false;
    x += p;
    mu = mun;
    if (p.norm() <= 1e-11 * L && std::abs(dmu) <= 1e-9 * mu) return true;
  }
  return false;
}

Vec3 any_perpendicular(const Vec3& n) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (a - n * n.dot(a)).normalized();
}

}  // namespace

bool potential_wall(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                    PotentialStats& st) {
  if (wall_distance(w, A.centre) >= A.bound) {
    warm.valid = false;
    warm.mu = 0;
    return false;
  }
  ++st.solves;
  const double L = A.bound;
  const Vec3 start = warm.valid ? warm.q : A.centre;
  const Vec3 rel = start - w.origin;
  Vec3 q;
  Vec3 fallback_n = w.normal;
  bool interior = false;  // q* inside the wall's face (not on an edge or rim): plane contact
  if (w.kind == kWallPanel || w.kind == kWallDisk) {
    WallMap m;
    m.o = w.origin;
    if (w.kind == kWallPanel) {
      m.e1 = w.u;
      m.e2 = w.v;
      m.lo[0] = -w.half_u;
      m.hi[0] = w.half_u;
      m.lo[1] = -w.half_v;
      m.hi[1] = w.half_v;
    } else {
      m.e1 = any_perpendicular(w.normal);
      m.e2 = w.normal.cross(m.e1);
    }
    double p[2] = {rel.dot(m.e1), rel.dot(m.e2)};
    q = wall_min(A, m, p, L, st.iterations);
    interior = w.kind == kWallDisk ? p[0] * p[0] + p[1] * p[1] <= w.radius * w.radius
                                   : std::abs(p[0]) < w.half_u && std::abs(p[1]) < w.half_v;
    if (w.kind == kWallDisk && p[0] * p[0] + p[1] * p[1] > w.radius * w.radius) {
      WallMap rim;
      rim.kind = WallMap::kCylinder;
      rim.o = w.origin;
      rim.e1 = m.e1;
      rim.e2 = m.e2;
      rim.axis = w.normal;
      rim.radius = w.radius;
      rim.lo[1] = rim.hi[1] = 0;
      double pr[2] = {std::atan2(p[1], p[0]), 0};
      q = wall_min(A, rim, pr, L, st.iterations);
    }
    if ((A.centre - w.origin).dot(w.normal) < 0) fallback_n = -w.normal;
  } else {
    WallMap m;
    m.kind = WallMap::kCylinder;
    m.o = w.origin;
    m.axis = w.normal;
    m.e1 = (w.u - w.normal * w.normal.dot(w.u)).normalized();
    m.e2 = w.normal.cross(m.e1);
    m.radius = w.radius;
    m.lo[1] = w.axial_min;
    m.hi[1] = w.axial_max;
    double p[2] = {std::atan2(rel.dot(m.e2), rel.dot(m.e1)), rel.dot(w.normal)};
    q = wall_min(A, m, p, L, st.iterations);
    interior = p[1] > w.axial_min && p[1] < w.axial_max;
    const Vec3 radial = (A.centre - w.origin) - w.normal * (A.centre - w.origin).dot(w.normal);
    const Vec3 dir = radial.norm() > 1e-14 * w.radius ? Vec3(radial.normalized()) : m.e1;
    fallback_n = radial.norm() < w.radius ? Vec3(-dir) : dir;
  }
  Vec3 grad;
  const double fq = A.eval(q, &grad);
  warm.q = q;
  warm.valid = true;
  if (!(fq < 0)) {
    warm.mu = 0;
    return false;
  }
  const double gn = grad.norm();
  const Vec3 n = gn > 1e-12 * L ? Vec3(-grad / gn) : fallback_n;
  if (interior) {
    // On the face the wall is locally the plane through q* with normal n: the overlap is the
    // depth of A's deepest point p below it (a conservative force: d delta / dx = n).
    // Warm: last step's deepest point and multiplier; cold: from q* with mu = |grad f(q*)| (the
    // multiplier's value if q* were the deepest point).
    Vec3 p = warm.mu > 0 ? warm.p : q;
    double mu = warm.mu > 0 ? warm.mu : gn;
    bool found = mu > 0 && support_newton(A, n, L, p, mu, st.iterations);
    if (found) {
      ++st.fast;
    } else {
      p = q;
      found = support_point(A, n, L, p, mu, st.iterations);
    }
    warm.p = p;
    warm.mu = found ? mu : 0;
    if (found) {
      const double delta = n.dot(q - p);
      if (!(delta > 0)) return false;
      g.normal = n;
      g.overlap = delta;
      g.point = p + n * (0.5 * delta);
      g.r_eff = A.curv;
      return true;
    }
    ++st.fallbacks;  // the line root below is the fallback
  }
  const double delta = potential_line_root(A, q, -n);
  if (!(delta > 0)) return false;
  g.normal = n;
  g.overlap = delta;
  g.point = q - n * (0.5 * delta);
  g.r_eff = A.curv;
  return true;
}

}  // namespace ss::pairs
