// Mass properties of a union of spheres by the product method (see union_mass.h).
//
// Work is done in a normalised frame: origin at the centre of the bounding box, lengths in units of
// the largest radius, so that every tolerance below is scale free and the moments are well
// conditioned. Outline:
//  1. Spheres inside another sphere, and duplicates, are dropped: they add nothing to the union.
//  2. Breakpoints in z: sphere bottoms and tops, the lowest and highest point of every circle where
//     two spheres meet (there the two slice circles are tangent), and the heights of the points
//     where three sphere surfaces meet (there an arc of the slice boundary shrinks to nothing).
//     Between two breakpoints the slice boundary keeps its combinatorial structure, so the slice
//     integrands are analytic inside; at the ends they behave like analytic functions of
//     sqrt(z - z0), which the substitution z = a + (b - a) sin^2(pi u / 2) makes analytic in u.
//  3. Each slice: union of discs, integrals of 1, x, y, x^2, y^2, xy by Green's theorem over the arcs
//     of each circle not covered by another disc (closed forms in the arc end angles).
//  4. On each piece, Gauss-Legendre with 10 and with 20 nodes; the 20-node value is kept and the
//     difference is its (pessimistic) error estimate. The piece with the largest weighted error is
//     bisected until the summed error bound meets rel_tol.
#include "shapes/clump/union_mass.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"

namespace ss {

namespace {

constexpr double kTwoPi = 2.0 * kPi;

/// Gauss-Legendre node counts of the low and high rule of each piece.
constexpr int kLowNodes = 10;
constexpr int kHighNodes = 20;

/// Most pieces the adaptive quadrature may create before it gives up.
constexpr std::size_t kMaxPieces = 200000;

/// Smallest and largest rel_tol accepted.
constexpr double kMinRelTol = 1e-12;
constexpr double kMaxRelTol = 0.1;

/// Relative round-off floor of the result (per unit of (1 + c^2), c the normalised centroid
/// offset bound), reported when the quadrature error estimate is smaller.
constexpr double kRoundoffFloor = 1e-13;

/// sqrt(18): bound of the Frobenius (hence spectral) norm of dI = tr(dJ) 1 - dJ in units of the
/// largest entry of dJ (diagonal entries of dI <= 2 max|dJ|, off-diagonal <= max|dJ|).
constexpr double kInertiaNormFactor = 4.242640687119286;

/// Index of each integrated quantity: integrals over the body of 1, x, y, z, x^2, y^2, z^2, xy,
/// xz, yz.
enum Quantity : int { kV = 0, kX, kY, kZ, kXX, kYY, kZZ, kXY, kXZ, kYZ, kNumQuantities };

/// The integrals of 1, x, y, z, x^2, y^2, z^2, xy, xz, yz over a body or part of it.
using Moments = std::array<double, kNumQuantities>;

/// A sphere in the normalised frame.
struct Ball {
  /// Centre.
  Vec3 p;
  /// Radius.
  double r;
};

/// A disc of a z slice: centre (cx, cy), radius r.
struct Disc {
  /// Centre, x.
  double cx;
  /// Centre, y.
  double cy;
  /// Radius.
  double r;
};

/// An angular interval [t0, t1] of a circle, radians, 0 <= t0 <= t1 <= 2 pi.
struct AngleInterval {
  /// Start angle.
  double t0;
  /// End angle.
  double t1;
};

/// Integrals over a plane region of 1, x, y, x^2, y^2, xy.
struct PlaneMoments {
  /// Area.
  double a = 0;
  /// Integral of x.
  double x = 0;
  /// Integral of y.
  double y = 0;
  /// Integral of x^2.
  double xx = 0;
  /// Integral of y^2.
  double yy = 0;
  /// Integral of x y.
  double xy = 0;
};

/// Adds to `m` the Green's theorem boundary integrals along the counter-clockwise arc t0..t1 of the
/// circle of centre (a, b) and radius R (x = a + R cos t, y = b + R sin t):
///   area = 1/2 (x dy - y dx), int x = x^2/2 dy, int y = -y^2/2 dx, int x^2 = x^3/3 dy,
///   int y^2 = -y^3/3 dx, int xy = x^2 y/2 dy,
/// each expanded in powers of cos t and sin t, integrated in closed form.
void add_arc(double a, double b, double R, double t0, double t1, PlaneMoments& m) {
  const double s0 = std::sin(t0), c0 = std::cos(t0);
  const double s1 = std::sin(t1), c1 = std::cos(t1);
  const double dt = t1 - t0;
  const double sc = s1 * c1 - s0 * c0;
  const double s1_2 = s1 * s1, s0_2 = s0 * s0, c1_2 = c1 * c1, c0_2 = c0 * c0;
  const double i_c = s1 - s0;                                          // int cos
  const double i_s = c0 - c1;                                          // int sin
  const double i_c2 = 0.5 * (dt + sc);                                 // int cos^2
  const double i_s2 = 0.5 * (dt - sc);                                 // int sin^2
  const double i_c3 = i_c - (s1_2 * s1 - s0_2 * s0) / 3.0;             // int cos^3
  const double i_s3 = i_s + (c1_2 * c1 - c0_2 * c0) / 3.0;             // int sin^3
  const double sin2 = 2.0 * sc;                                        // [sin 2t]
  const double sin4 = 4.0 * (s1 * c1 * (c1_2 - s1_2) - s0 * c0 * (c0_2 - s0_2));  // [sin 4t]
  const double i_c4 = 0.375 * dt + 0.25 * sin2 + sin4 / 32.0;          // int cos^4
  const double i_s4 = 0.375 * dt - 0.25 * sin2 + sin4 / 32.0;          // int sin^4
  const double i_sc = 0.5 * (s1_2 - s0_2);                             // int sin cos
  const double i_sc2 = -(c1_2 * c1 - c0_2 * c0) / 3.0;                 // int sin cos^2
  const double i_sc3 = -(c1_2 * c1_2 - c0_2 * c0_2) / 4.0;             // int sin cos^3
  const double R2 = R * R, R3 = R2 * R;
  const double a2 = a * a, b2 = b * b;
  m.a += 0.5 * (a * R * i_c + b * R * i_s + R2 * dt);
  m.x += 0.5 * R * (a2 * i_c + 2.0 * a * R * i_c2 + R2 * i_c3);
  m.y += 0.5 * R * (b2 * i_s + 2.0 * b * R * i_s2 + R2 * i_s3);
  m.xx += R / 3.0 * (a2 * a * i_c + 3.0 * a2 * R * i_c2 + 3.0 * a * R2 * i_c3 + R3 * i_c4);
  m.yy += R / 3.0 * (b2 * b * i_s + 3.0 * b2 * R * i_s2 + 3.0 * b * R2 * i_s3 + R3 * i_s4);
  m.xy += 0.5 * R * (a2 * b * i_c + a2 * R * i_sc + 2.0 * a * b * R * i_c2 + 2.0 * a * R2 * i_sc2 +
                     b * R2 * i_c3 + R3 * i_sc3);
}

/// Adds to `m` the exact moments of the full disc of centre (a, b) and radius R.
void add_disc(double a, double b, double R, PlaneMoments& m) {
  const double area = kPi * R * R;
  m.a += area;
  m.x += area * a;
  m.y += area * b;
  m.xx += area * (a * a + 0.25 * R * R);
  m.yy += area * (b * b + 0.25 * R * R);
  m.xy += area * a * b;
}

/// Exact moments of a union of discs; owns its scratch space so that repeated calls do not
/// allocate once the buffers have grown.
class DiscUnion {
 public:
  /// Integrals of 1, x, y, x^2, y^2, xy over the union of `discs` (radii > 0).
  PlaneMoments integrate(const std::vector<Disc>& discs) {
    const std::size_t n = discs.size();
    keep_.assign(n, 1);
    // A disc inside another one (or a duplicate of an earlier one) adds nothing.
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const double d = std::hypot(discs[j].cx - discs[i].cx, discs[j].cy - discs[i].cy);
        if (d == 0.0 && discs[i].r == discs[j].r) {
          if (j < i) { keep_[i] = 0; break; }
          continue;
        }
        if (d + discs[i].r <= discs[j].r) { keep_[i] = 0; break; }
      }
    }
    PlaneMoments m;
    for (std::size_t i = 0; i < n; ++i) {
      if (!keep_[i]) continue;
      const Disc& di = discs[i];
      covered_.clear();
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i || !keep_[j]) continue;
        const Disc& dj = discs[j];
        const double dx = dj.cx - di.cx, dy = dj.cy - di.cy;
        const double d = std::hypot(dx, dy);
        // Apart (or touching), or j inside i: j covers no arc of i. (i inside j was dropped.)
        if (d >= di.r + dj.r || d <= di.r - dj.r) continue;
        const double cos_a =
            std::clamp((d * d + (di.r - dj.r) * (di.r + dj.r)) / (2.0 * d * di.r), -1.0, 1.0);
        const double half = std::acos(cos_a);
        double t0 = std::atan2(dy, dx) - half;  // in [-2 pi, pi]
        if (t0 < 0.0) t0 += kTwoPi;
        const double t1 = t0 + 2.0 * half;
        if (t1 > kTwoPi) {
          covered_.push_back({t0, kTwoPi});
          covered_.push_back({0.0, t1 - kTwoPi});
        } else {
          covered_.push_back({t0, t1});
        }
      }
      if (covered_.empty()) {
        add_disc(di.cx, di.cy, di.r, m);
        continue;
      }
      std::sort(covered_.begin(), covered_.end(),
                [](const AngleInterval& p, const AngleInterval& q) { return p.t0 < q.t0; });
      double cur = 0.0;
      for (const AngleInterval& c : covered_) {
        if (c.t0 > cur) add_arc(di.cx, di.cy, di.r, cur, c.t0, m);
        cur = std::max(cur, c.t1);
      }
      if (cur < kTwoPi) add_arc(di.cx, di.cy, di.r, cur, kTwoPi, m);
    }
    return m;
  }

 private:
  /// Per disc: 1 when it is part of the union boundary computation.
  std::vector<unsigned char> keep_;
  /// Covered arcs of the current circle.
  std::vector<AngleInterval> covered_;
};

/// The slice integrands: at height z, the integrals over the slice of 1, x, y, z, x^2, ... (the
/// z factors applied), whose integrals over z are the body moments.
class SliceIntegrand {
 public:
  /// Integrand of the union of `balls` (kept by reference).
  explicit SliceIntegrand(const std::vector<Ball>& balls) : balls_(balls) {
    discs_.reserve(balls.size());
  }

  /// Writes the slice integrands at height z into `f`.
  void eval(double z, Moments& f) {
    discs_.clear();
    for (const Ball& b : balls_) {
      const double dz = z - b.p.z();
      if (std::abs(dz) >= b.r) continue;
      discs_.push_back({b.p.x(), b.p.y(), std::sqrt((b.r - dz) * (b.r + dz))});
    }
    const PlaneMoments m = union_.integrate(discs_);
    f[kV] = m.a;
    f[kX] = m.x;
    f[kY] = m.y;
    f[kZ] = z * m.a;
    f[kXX] = m.xx;
    f[kYY] = m.yy;
    f[kZZ] = z * z * m.a;
    f[kXY] = m.xy;
    f[kXZ] = z * m.x;
    f[kYZ] = z * m.y;
  }

 private:
  /// The spheres.
  const std::vector<Ball>& balls_;
  /// Scratch: discs of the current slice.
  std::vector<Disc> discs_;
  /// Scratch: the disc union integrator.
  DiscUnion union_;
};

/// Gauss-Legendre rule on [-1, 1].
struct GaussRule {
  /// Nodes.
  std::vector<double> x;
  /// Weights.
  std::vector<double> w;
};

/// The n-node Gauss-Legendre rule (Newton iteration on the Legendre polynomial P_n).
GaussRule gauss_legendre(int n) {
  GaussRule g;
  const auto nn = static_cast<std::size_t>(n);
  g.x.resize(nn);
  g.w.resize(nn);
  const double dn = static_cast<double>(n);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (static_cast<double>(i) + 0.75) / (dn + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double dk = static_cast<double>(k);
        const double p2 = ((2.0 * dk - 1.0) * x * p1 - (dk - 1.0) * p0) / dk;
        p0 = p1;
        p1 = p2;
      }
      dp = dn * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-16) break;
    }
    g.x[static_cast<std::size_t>(i)] = x;
    g.w[static_cast<std::size_t>(i)] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
  return g;
}

/// One piece [a, b] of the z range with its quadrature result and error estimate.
struct Piece {
  /// Lower end.
  double a;
  /// Upper end.
  double b;
  /// High-rule integrals of the slice integrands over [a, b].
  Moments q;
  /// |high - low| per quantity.
  Moments err;
  /// Weighted error: this piece's share of the relative error bound.
  double weight;
};

/// Scale-free weights that turn per-quantity absolute errors into a bound on the relative error.
struct ErrorScales {
  /// Lower bound of the union volume (normalised frame).
  double volume;
  /// Lower bound of the smallest central inertia eigenvalue (unit density, normalised frame).
  double inertia;
  /// Bound of |centroid component| (normalised frame).
  double centroid;
};

/// Relative error bound (volume plus inertia) that the errors `e` of one piece contribute.
double piece_weight(const Moments& e, const ErrorScales& s) {
  const double m1 = std::max({e[kX], e[kY], e[kZ]});
  const double s2 = std::max({e[kXX], e[kYY], e[kZZ], e[kXY], e[kXZ], e[kYZ]});
  const double dj = s2 + 2.0 * s.centroid * m1 + s.centroid * s.centroid * e[kV];
  return e[kV] / s.volume + kInertiaNormFactor * dj / s.inertia;
}

/// Integrates the slice integrands over [a, b] with the low and high rules into a Piece.
/// Substitution z = a + (b - a) sin^2(pi u / 2), u in [0, 1], removes sqrt-type end singularities.
Piece integrate_piece(double a, double b, const GaussRule& lo, const GaussRule& hi,
                      SliceIntegrand& integrand, const ErrorScales& scales) {
  Piece p{a, b, {}, {}, 0.0};
  const double h = b - a;
  Moments f{};
  const auto apply = [&](const GaussRule& g, Moments& out) {
    out.fill(0.0);
    for (std::size_t k = 0; k < g.x.size(); ++k) {
      const double u = 0.5 * (1.0 + g.x[k]);
      const double sn = std::sin(0.5 * kPi * u), cs = std::cos(0.5 * kPi * u);
      const double z = u <= 0.5 ? a + h * sn * sn : b - h * cs * cs;
      const double jac = 0.5 * g.w[k] * h * kPi * sn * cs;  // 1/2 w dz/du, dz/du = h pi sn cs
      integrand.eval(z, f);
      for (std::size_t q = 0; q < out.size(); ++q) out[q] += jac * f[q];
    }
  };
  Moments low{};
  apply(lo, low);
  apply(hi, p.q);
  for (std::size_t q = 0; q < p.err.size(); ++q) p.err[q] = std::abs(p.q[q] - low[q]);
  p.weight = piece_weight(p.err, scales);
  return p;
}

/// Throws std::invalid_argument with `what` unless `ok`.
void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("union_of_spheres_mass: " + what);
}

/// Checks the input; throws std::invalid_argument naming the first problem.
void validate(const std::vector<Vec3>& centres, const std::vector<double>& radii, double density,
              double rel_tol) {
  require(!centres.empty(), "no spheres given");
  require(centres.size() == radii.size(),
          "centres and radii differ in size (" + std::to_string(centres.size()) + " vs " +
              std::to_string(radii.size()) + ")");
  for (std::size_t i = 0; i < centres.size(); ++i) {
    require(centres[i].allFinite(), "centre " + std::to_string(i) + " is not finite");
    require(std::isfinite(radii[i]) && radii[i] > 0.0,
            "radius " + std::to_string(i) + " must be finite and > 0, got " +
                std::to_string(radii[i]));
  }
  require(std::isfinite(density) && density > 0.0,
          "density must be finite and > 0, got " + std::to_string(density));
  require(std::isfinite(rel_tol) && rel_tol >= kMinRelTol && rel_tol <= kMaxRelTol,
          "rel_tol must be in [1e-12, 0.1], got " + std::to_string(rel_tol));
}

/// Heights (normalised frame) where the slice topology of the union of `balls` can change,
/// sorted, unique, within [zlo, zhi] and including both.
std::vector<double> breakpoints(const std::vector<Ball>& balls, double zlo, double zhi) {
  std::vector<double> z{zlo, zhi};
  const std::size_t n = balls.size();
  for (const Ball& b : balls) {
    z.push_back(b.p.z() - b.r);
    z.push_back(b.p.z() + b.r);
  }
  // Pairs whose surfaces cross: their circle of intersection, lowest and highest point.
  const auto crossing = [&](std::size_t i, std::size_t j) {
    const double d = (balls[j].p - balls[i].p).norm();
    return d < balls[i].r + balls[j].r && d > std::abs(balls[i].r - balls[j].r);
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!crossing(i, j)) continue;
      const Vec3 dv = balls[j].p - balls[i].p;
      const double d = dv.norm();
      const Vec3 e = dv / d;
      const double h = (d * d + balls[i].r * balls[i].r - balls[j].r * balls[j].r) / (2.0 * d);
      const double rho2 = balls[i].r * balls[i].r - h * h;
      if (rho2 <= 0.0) continue;
      const double zc = balls[i].p.z() + h * e.z();
      const double dz = std::sqrt(rho2) * std::sqrt(std::max(0.0, 1.0 - e.z() * e.z()));
      z.push_back(zc - dz);
      z.push_back(zc + dz);
      // Triples: points where three surfaces meet (trilateration in the frame of i, j, k).
      for (std::size_t k = j + 1; k < n; ++k) {
        if (!crossing(i, k) || !crossing(j, k)) continue;
        const Vec3 w = balls[k].p - balls[i].p;
        const double ix = e.dot(w);
        Vec3 ey = w - ix * e;
        const double jy = ey.norm();
        if (jy <= 1e-12 * d) continue;  // collinear centres: events are the pair extremes
        ey /= jy;
        const double x = h;
        const double y = (balls[i].r * balls[i].r - balls[k].r * balls[k].r + ix * ix + jy * jy) /
                             (2.0 * jy) -
                         ix * x / jy;
        const double zz2 = balls[i].r * balls[i].r - x * x - y * y;
        if (zz2 < 0.0) continue;
        const Vec3 ez = e.cross(ey);
        const Vec3 base = balls[i].p + x * e + y * ey;
        const double off = std::sqrt(zz2) * ez.z();
        z.push_back(base.z() - off);
        z.push_back(base.z() + off);
      }
    }
  }
  for (double& v : z) v = std::clamp(v, zlo, zhi);
  std::sort(z.begin(), z.end());
  // Merge breakpoints closer than a tiny fraction of the range (a piece that short adds nothing).
  const double merge = 1e-12 * (zhi - zlo);
  std::vector<double> out;
  out.reserve(z.size());
  for (double v : z) {
    if (out.empty() || v - out.back() > merge) out.push_back(v);
  }
  out.back() = zhi;
  return out;
}

}  // namespace

MassProperties union_of_spheres_mass(const std::vector<Vec3>& centres,
                                     const std::vector<double>& radii, double density,
                                     double rel_tol) {
  validate(centres, radii, density, rel_tol);
  const std::size_t n = centres.size();

  // Normalised frame: origin at the bounding box centre, unit = largest radius.
  Vec3 lo = centres[0] - Vec3::Constant(radii[0]);
  Vec3 hi = centres[0] + Vec3::Constant(radii[0]);
  double rmax = radii[0];
  for (std::size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(centres[i] - Vec3::Constant(radii[i]));
    hi = hi.cwiseMax(centres[i] + Vec3::Constant(radii[i]));
    rmax = std::max(rmax, radii[i]);
  }
  const Vec3 origin = 0.5 * (lo + hi);
  const double unit = rmax;
  const Vec3 half_extent = 0.5 * (hi - lo) / unit;

  std::vector<Ball> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = {(centres[i] - origin) / unit, radii[i] / unit};
  // Drop spheres inside another one, and duplicates (keep the first).
  std::vector<Ball> balls;
  balls.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    bool inside = false;
    for (std::size_t j = 0; j < n && !inside; ++j) {
      if (j == i) continue;
      const double d = (all[j].p - all[i].p).norm();
      if (d == 0.0 && all[i].r == all[j].r) {
        inside = j < i;
      } else {
        inside = d + all[i].r <= all[j].r;
      }
    }
    if (!inside) balls.push_back(all[i]);
  }

  double zlo = balls[0].p.z() - balls[0].r, zhi = balls[0].p.z() + balls[0].r;
  for (const Ball& b : balls) {
    zlo = std::min(zlo, b.p.z() - b.r);
    zhi = std::max(zhi, b.p.z() + b.r);
  }
  const std::vector<double> zb = breakpoints(balls, zlo, zhi);

  // The union contains the largest sphere (radius 1 here): volume >= 4 pi / 3, and each central
  // inertia eigenvalue >= 2/5 of that (inertia about any axis is monotone in the region and the
  // sphere's inertia about an axis is smallest through its centre).
  const double cbound = half_extent.maxCoeff();
  const ErrorScales scales{4.0 * kPi / 3.0, 0.4 * 4.0 * kPi / 3.0, cbound};

  const GaussRule rule_lo = gauss_legendre(kLowNodes);
  const GaussRule rule_hi = gauss_legendre(kHighNodes);
  SliceIntegrand integrand(balls);

  const auto by_weight = [](const Piece& p, const Piece& q) { return p.weight < q.weight; };
  std::vector<Piece> pieces;
  pieces.reserve(2 * zb.size() + 64);
  for (std::size_t i = 0; i + 1 < zb.size(); ++i) {
    pieces.push_back(integrate_piece(zb[i], zb[i + 1], rule_lo, rule_hi, integrand, scales));
  }
  std::make_heap(pieces.begin(), pieces.end(), by_weight);

  const auto total_weight = [&pieces]() {
    double w = 0.0;
    for (const Piece& p : pieces) w += p.weight;
    return w;
  };
  double weight = total_weight();
  while (true) {
    if (weight <= rel_tol) {
      weight = total_weight();  // recompute: the running sum may drift
      if (weight <= rel_tol) break;
    }
    if (pieces.size() >= kMaxPieces) {
      throw RuntimeError("union_of_spheres_mass: adaptive quadrature did not reach rel_tol " +
                         std::to_string(rel_tol) + " with " + std::to_string(kMaxPieces) +
                         " pieces (error bound " + std::to_string(weight) + ")");
    }
    std::pop_heap(pieces.begin(), pieces.end(), by_weight);
    const Piece worst = pieces.back();
    pieces.pop_back();
    const double mid = 0.5 * (worst.a + worst.b);
    pieces.push_back(integrate_piece(worst.a, mid, rule_lo, rule_hi, integrand, scales));
    std::push_heap(pieces.begin(), pieces.end(), by_weight);
    pieces.push_back(integrate_piece(mid, worst.b, rule_lo, rule_hi, integrand, scales));
    std::push_heap(pieces.begin(), pieces.end(), by_weight);
    weight += pieces[pieces.size() - 1].weight + pieces[pieces.size() - 2].weight - worst.weight;
  }

  // Sum in z order for reproducibility.
  std::sort(pieces.begin(), pieces.end(),
            [](const Piece& p, const Piece& q) { return p.a < q.a; });
  Moments sum{}, err{};
  for (const Piece& p : pieces) {
    for (std::size_t q = 0; q < sum.size(); ++q) {
      sum[q] += p.q[q];
      err[q] += p.err[q];
    }
  }

  const double vol = sum[kV];
  const Vec3 m1(sum[kX], sum[kY], sum[kZ]);
  const Vec3 c = m1 / vol;
  Mat3 s2;
  s2 << sum[kXX], sum[kXY], sum[kXZ],
        sum[kXY], sum[kYY], sum[kYZ],
        sum[kXZ], sum[kYZ], sum[kZZ];
  const Mat3 j = s2 - m1 * m1.transpose() / vol;  // central second moments
  const Mat3 inertia = j.trace() * Mat3::Identity() - j;

  // Error bound: first-order propagation of the quadrature errors into J = S2 - M1 M1^T / V.
  const Vec3 e1(err[kX], err[kY], err[kZ]);
  Mat3 e2;
  e2 << err[kXX], err[kXY], err[kXZ],
        err[kXY], err[kYY], err[kYZ],
        err[kXZ], err[kYZ], err[kZZ];
  const Vec3 ca = c.cwiseAbs();
  const Mat3 dj = e2 + ca * e1.transpose() + e1 * ca.transpose() + err[kV] * ca * ca.transpose();
  const double lambda_min = Eigen::SelfAdjointEigenSolver<Mat3>(inertia, Eigen::EigenvaluesOnly)
                                .eigenvalues()
                                .minCoeff();
  const double rel_v = err[kV] / vol;
  const double rel_i = kInertiaNormFactor * dj.maxCoeff() / lambda_min;
  const double floor = kRoundoffFloor * (1.0 + cbound * cbound);

  MassProperties out;
  const double l3 = unit * unit * unit;
  out.volume = vol * l3;
  out.mass = density * out.volume;
  out.centroid = origin + unit * c;
  out.inertia = (density * l3 * unit * unit) * inertia;
  out.rel_tolerance = std::max({rel_v, rel_i, floor});
  return out;
}

}  // namespace ss
