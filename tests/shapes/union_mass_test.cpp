// Tests of the mass properties of a union of spheres. Every expected value comes from an
// independent route: closed forms (sphere, lens, parallel axis theorem), an exact 1D integration of
// coaxial sphere pairs, a brute-force column grid written here, or published TC105 numbers.
#include "shapes/clump/union_mass.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

using ss::kPi;
using ss::Mat3;
using ss::MassProperties;
using ss::union_of_spheres_mass;
using ss::Vec3;

/// Volume of a sphere of radius r.
double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

/// Largest absolute entry of a matrix.
double max_abs(const Mat3& m) { return m.cwiseAbs().maxCoeff(); }

/// Inertia tensor (per unit density times `density`) from central second moments J = int r r^T dV.
Mat3 inertia_from_second_moments(const Mat3& j, double density) {
  return density * (j.trace() * Mat3::Identity() - j);
}

/// Reference mass properties (volume, centroid, central second moments J = int r r^T dV).
struct Reference {
  /// Volume.
  double volume = 0;
  /// Centroid.
  Vec3 centroid = Vec3::Zero();
  /// Central second moments, int (r - c)(r - c)^T dV.
  Mat3 j = Mat3::Zero();
};

/// Rigorous brute-force reference: the midpoint rule over an adaptive quadtree of (x, y) cells,
/// exact integration along each vertical column, and a proven error bound per cell. It shares
/// nothing with the product method (no slices, no Green's theorem, no breakpoints).
///
/// Column at (x, y): the union U of the chords [zc - s, zc + s], s = sqrt(r^2 - rho^2), found by
/// sorting and merging; the integrand of each of the 10 moments (of 1, x, y, z, x^2, y^2, z^2, xy,
/// xz, yz) is F = w(x, y) * G_m with G_m = int_U z^(m-1) dz (m = 1, 2, 3) and w one of 1, x, y,
/// x^2, y^2, xy. On a cell C of side h the midpoint error |int_C F - h^2 F(centre)| is bounded by
/// the smaller of:
///  (a) first order, any cell: h^2 sup_C |F(p) - F(centre)| <=
///      h^2 [W1 h/sqrt(2) Zmax^(m-1) G_hi + W0 Zmax^(m-1) (G_hi - G_lo)],
///      where over C |w| <= W0, |grad w| <= W1, |z| <= Zmax on the body, and G_lo, G_hi are the
///      lengths of the unions of the shortest and of the longest chords over C (the union at any
///      point of C lies between these two, so G_m moves by at most the integral of |z|^(m-1) over
///      their difference);
///  (b) second order, on "regular" cells (every sphere misses all of C or covers all of it with
///      chord half-length >= s_lo > 0, and the ranges of all chord ends over C are disjoint, so the
///      union keeps one structure and F = w * sum_k +-e_k^m / m over its end heights e_k is smooth
///      on C): M h^4 / 12, M >= sup_C ||Hessian F||_2 (Taylor to second order; the linear term
///      integrates to zero, and int_C |p - centre|^2 = h^4 / 6), from ||Hessian s|| <= r^2/s_lo^3,
///      |grad s| <= rho_max / s_lo and the product rule.
/// The cell with the largest bound is split in four until the summed bounds, each normalised by
/// a scale of its quantity, fall below `target`. Round-off of the sums (~1e-13 relative) is far
/// below the bounds and is not counted.
class ColumnQuadtree {
 public:
  /// Number of integrated quantities.
  static constexpr std::size_t kNq = 10;
  /// Values or bounds of the 10 moments, frame of origin().
  using Moments = std::array<double, kNq>;

  /// The union of the spheres of centres c and radii r.
  ColumnQuadtree(const std::vector<Vec3>& c, const std::vector<double>& r) : r_(r) {
    Vec3 lo = c[0] - Vec3::Constant(r[0]), hi = c[0] + Vec3::Constant(r[0]);
    for (std::size_t i = 1; i < c.size(); ++i) {
      lo = lo.cwiseMin(c[i] - Vec3::Constant(r[i]));
      hi = hi.cwiseMax(c[i] + Vec3::Constant(r[i]));
    }
    origin_ = 0.5 * (lo + hi);  // moments about the box centre, for conditioning
    side_ = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    x_lo_ = lo.x() - origin_.x();
    y_lo_ = lo.y() - origin_.y();
    double rmax = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      c_.push_back(c[i] - origin_);
      zmax_ = std::max(zmax_, std::abs(c_.back().z()) + r[i]);
      rmax = std::max(rmax, r[i]);
    }
    const double v = sphere_volume(rmax);
    for (std::size_t q = 0; q < kNq; ++q) scale_[q] = v * std::pow(rmax, kOrder[q]);
  }

  /// Refines until sum_q bound_q / scale_q <= target (or max_cells cells), then writes the
  /// integrals and their error bounds.
  void run(double target, std::size_t max_cells, Moments& value, Moments& bound) {
    std::vector<Cell> heap;
    const int n0 = 16;
    const double h0 = side_ / n0;
    double total = 0;
    for (int i = 0; i < n0; ++i) {
      for (int j = 0; j < n0; ++j) {
        heap.push_back(make_cell(x_lo_ + i * h0, y_lo_ + j * h0, h0));
        total += heap.back().priority;
      }
    }
    const auto less = [](const Cell& a, const Cell& b) { return a.priority < b.priority; };
    std::make_heap(heap.begin(), heap.end(), less);
    while (total > target && heap.size() + 3 <= max_cells) {
      std::pop_heap(heap.begin(), heap.end(), less);
      const Cell p = heap.back();
      heap.pop_back();
      total -= p.priority;
      const double h = 0.5 * p.h;
      for (int k = 0; k < 4; ++k) {
        heap.push_back(make_cell(p.x0 + (k & 1) * h, p.y0 + (k >> 1) * h, h));
        total += heap.back().priority;
        std::push_heap(heap.begin(), heap.end(), less);
      }
    }
    value.fill(0);
    bound.fill(0);
    Moments v{}, b{};
    for (const Cell& cell : heap) {
      evaluate(cell.x0, cell.y0, cell.h, v, b);
      for (std::size_t q = 0; q < kNq; ++q) {
        value[q] += v[q];
        bound[q] += b[q];
      }
    }
  }

  /// Centre of the bounding box: the frame of run()'s moments.
  const Vec3& origin() const { return origin_; }

 private:
  /// Per quantity (1, x, y, z, xx, yy, zz, xy, xz, yz): weight (0: 1, 1: x, 2: y, 3: x^2, 4: y^2,
  /// 5: xy), power m of the column integral, and length order (for the scale).
  static constexpr std::array<std::size_t, kNq> kWeight{0, 1, 2, 0, 3, 4, 0, 5, 1, 2};
  static constexpr std::array<int, kNq> kM{1, 1, 1, 2, 1, 1, 3, 1, 2, 2};
  static constexpr std::array<double, kNq> kOrder{0, 1, 1, 1, 2, 2, 2, 2, 2, 2};

  /// A quadtree leaf: lower corner, side, normalised error bound.
  struct Cell {
    double x0, y0, h, priority;
  };
  /// A chord of the centre column.
  struct Chord {
    double lo, hi;
    std::size_t sphere;
  };

  /// The leaf [x0, x0 + h] x [y0, y0 + h] with its priority.
  Cell make_cell(double x0, double y0, double h) {
    Moments v{}, b{};
    evaluate(x0, y0, h, v, b);
    double p = 0;
    for (std::size_t q = 0; q < kNq; ++q) p += b[q] / scale_[q];
    return {x0, y0, h, p};
  }

  /// Length of the union of the chords [zc_i - s_i, zc_i + s_i] with s_i > 0.
  double union_length(const std::vector<double>& s) {
    iv_.clear();
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] > 0) iv_.emplace_back(c_[i].z() - s[i], c_[i].z() + s[i]);
    }
    std::sort(iv_.begin(), iv_.end());
    double len = 0;
    for (std::size_t k = 0; k < iv_.size();) {
      double b = iv_[k].second;
      std::size_t l = k + 1;
      for (; l < iv_.size() && iv_[l].first <= b; ++l) b = std::max(b, iv_[l].second);
      len += b - iv_[k].first;
      k = l;
    }
    return len;
  }

  /// Midpoint values and error bounds of the moments over the cell [x0, x0 + h] x [y0, y0 + h].
  void evaluate(double x0, double y0, double h, Moments& value, Moments& bound) {
    const std::size_t n = c_.size();
    const double x = x0 + 0.5 * h, y = y0 + 0.5 * h, area = h * h;
    // Per sphere: farthest distance of the cell from the sphere axis, chord half-length range.
    s_lo_.assign(n, 0.0);
    s_hi_.assign(n, 0.0);
    rho_max_.assign(n, 0.0);
    bool regular = true;
    for (std::size_t i = 0; i < n; ++i) {
      const double cx = c_[i].x(), cy = c_[i].y(), r2 = r_[i] * r_[i];
      const double dxmin = std::max({0.0, x0 - cx, cx - x0 - h});
      const double dymin = std::max({0.0, y0 - cy, cy - y0 - h});
      const double dxmax = std::max(std::abs(x0 - cx), std::abs(x0 + h - cx));
      const double dymax = std::max(std::abs(y0 - cy), std::abs(y0 + h - cy));
      const double rho2_min = dxmin * dxmin + dymin * dymin;
      const double rho2_max = dxmax * dxmax + dymax * dymax;
      rho_max_[i] = std::sqrt(rho2_max);
      if (rho2_min >= r2) continue;  // misses the cell
      s_hi_[i] = std::sqrt(r2 - rho2_min);
      if (rho2_max < r2) {
        s_lo_[i] = std::sqrt(r2 - rho2_max);
      } else {
        regular = false;  // the silhouette of sphere i crosses the cell
      }
    }
    if (regular) {  // ... and the ranges of all chord ends must be disjoint
      ends_.clear();
      for (std::size_t i = 0; i < n; ++i) {
        if (s_hi_[i] <= 0) continue;
        ends_.emplace_back(c_[i].z() - s_hi_[i], c_[i].z() - s_lo_[i]);
        ends_.emplace_back(c_[i].z() + s_lo_[i], c_[i].z() + s_hi_[i]);
      }
      std::sort(ends_.begin(), ends_.end());
      for (std::size_t k = 1; k < ends_.size() && regular; ++k) {
        regular = ends_[k].first > ends_[k - 1].second;
      }
    }

    // Centre column: merged chords, G_1..3, and the spheres whose chord ends bound the union.
    chords_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = x - c_[i].x(), dy = y - c_[i].y();
      const double q = r_[i] * r_[i] - dx * dx - dy * dy;
      if (q <= 0) continue;
      const double s = std::sqrt(q);
      chords_.push_back({c_[i].z() - s, c_[i].z() + s, i});
    }
    std::sort(chords_.begin(), chords_.end(),
              [](const Chord& a, const Chord& b) { return a.lo < b.lo; });
    std::array<double, 3> g{};
    bounding_.clear();
    for (std::size_t k = 0; k < chords_.size();) {
      const double a = chords_[k].lo;
      double b = chords_[k].hi;
      std::size_t top = chords_[k].sphere;
      bounding_.push_back(chords_[k].sphere);
      std::size_t l = k + 1;
      for (; l < chords_.size() && chords_[l].lo <= b; ++l) {
        if (chords_[l].hi > b) {
          b = chords_[l].hi;
          top = chords_[l].sphere;
        }
      }
      bounding_.push_back(top);
      g[0] += b - a;
      g[1] += (b * b - a * a) / 2;
      g[2] += (b * b * b - a * a * a) / 3;
      k = l;
    }

    // Weights w and bounds W0 >= |w|, W1 >= |grad w|, W2 >= ||Hessian w|| over the cell.
    const double xm = std::max(std::abs(x0), std::abs(x0 + h));
    const double ym = std::max(std::abs(y0), std::abs(y0 + h));
    const std::array<double, 6> w{1, x, y, x * x, y * y, x * y};
    const std::array<double, 6> w0{1, xm, ym, xm * xm, ym * ym, xm * ym};
    const std::array<double, 6> w1{0, 1, 1, 2 * xm, 2 * ym, std::hypot(xm, ym)};
    const std::array<double, 6> w2{0, 0, 0, 2, 2, 1};

    // (a): the union lengths of the shortest and longest chords.
    const double g_hi = union_length(s_hi_);
    const double g_lo = union_length(s_lo_);
    // (b): bounds of |Phi_m|, |grad Phi_m|, ||Hessian Phi_m||, Phi_m = sum_k +-e_k^m / m.
    std::array<double, 3> p0{}, p1{}, p2{};
    if (regular) {
      for (const std::size_t i : bounding_) {
        const double e = std::abs(c_[i].z()) + s_hi_[i];
        const double e1 = rho_max_[i] / s_lo_[i];
        const double e2 = r_[i] * r_[i] / (s_lo_[i] * s_lo_[i] * s_lo_[i]);
        const std::array<double, 3> phi{e, e * e / 2, e * e * e / 3};
        const std::array<double, 3> dphi{1, e, e * e};
        const std::array<double, 3> ddphi{0, 1, 2 * e};
        for (std::size_t m = 0; m < 3; ++m) {
          p0[m] += phi[m];
          p1[m] += dphi[m] * e1;
          p2[m] += ddphi[m] * e1 * e1 + dphi[m] * e2;
        }
      }
    }
    const std::array<double, 3> zp{1, zmax_, zmax_ * zmax_};
    for (std::size_t q = 0; q < kNq; ++q) {
      const std::size_t k = kWeight[q], m = static_cast<std::size_t>(kM[q] - 1);
      value[q] = area * w[k] * g[m];
      double b = area * zp[m] * (w1[k] * h / std::sqrt(2.0) * g_hi + w0[k] * (g_hi - g_lo));
      if (regular) {
        const double hess = w2[k] * p0[m] + 2 * w1[k] * p1[m] + w0[k] * p2[m];
        b = std::min(b, hess * area * area / 12);
      }
      bound[q] = b;
    }
  }

  std::vector<Vec3> c_;
  std::vector<double> r_;
  Vec3 origin_ = Vec3::Zero();
  double side_ = 0, x_lo_ = 0, y_lo_ = 0, zmax_ = 0;
  Moments scale_{};
  std::vector<double> s_lo_, s_hi_, rho_max_;
  std::vector<std::pair<double, double>> ends_, iv_;
  std::vector<Chord> chords_;
  std::vector<std::size_t> bounding_;
};

/// A grid reference with rigorous error bounds.
struct GridCheck {
  /// The reference.
  Reference ref;
  /// Bound of |ref.volume - exact|.
  double volume_tol = 0;
  /// Bound of |ref.centroid - exact|.
  double centroid_tol = 0;
  /// Bound of the entries of |ref.j - exact|.
  double j_tol = 0;
};

/// The quadtree reference for the union of spheres (c, r), refined to `target`, with the bounds
/// of the derived quantities propagated exactly (not to first order): with V, M (first moments),
/// S (second moments) off by at most bV, bM, bS and c = M / V,
///   |d c_a| <= (bM_a + |c_a| bV) / (V - bV),
///   |d J_ab| <= bS_ab + (|c_a| bM_b + |c_b| bM_a + bM_a bM_b / V + |c_a c_b| bV) V / (V - bV).
GridCheck grid_check(const std::vector<Vec3>& c, const std::vector<double>& r, double target) {
  ColumnQuadtree qt(c, r);
  ColumnQuadtree::Moments v{}, b{};
  qt.run(target, 3000000, v, b);
  const double vol = v[0], bv = b[0];
  const Vec3 m1(v[1], v[2], v[3]), bm(b[1], b[2], b[3]);
  const Vec3 cc = m1 / vol, ca = cc.cwiseAbs();
  Mat3 s2, bs;
  s2 << v[4], v[7], v[8], v[7], v[5], v[9], v[8], v[9], v[6];
  bs << b[4], b[7], b[8], b[7], b[5], b[9], b[8], b[9], b[6];
  GridCheck g;
  g.ref.volume = vol;
  g.ref.centroid = qt.origin() + cc;
  g.ref.j = s2 - m1 * m1.transpose() / vol;
  g.volume_tol = bv;
  g.centroid_tol = ((bm + bv * ca) / (vol - bv)).norm();
  const Mat3 dj = bs + (ca * bm.transpose() + bm * ca.transpose() + bm * bm.transpose() / vol +
                        bv * ca * ca.transpose()) *
                           (vol / (vol - bv));
  g.j_tol = dj.maxCoeff();
  return g;
}

/// Expects `m` (density rho) to agree with the grid reference `g` within the grid's bounds plus
/// the product's own stated bound (its centroid error, not covered by rel_tolerance, is ~1e-12 of
/// the size; 1e-9 of the size is allowed), and the grid bounds to be tight enough for the
/// comparison to mean something: 5e-4 of the volume, 2e-3 of the smallest principal inertia.
void expect_matches_grid(const MassProperties& m, const GridCheck& g, double rho) {
  const double size = std::cbrt(m.volume);
  const Vec3 eig = Eigen::SelfAdjointEigenSolver<Mat3>(m.inertia).eigenvalues();
  const double i_tol = 2 * rho * g.j_tol;  // |dI| entries <= 2 max |dJ| entries
  EXPECT_LT(g.volume_tol, 5e-4 * g.ref.volume);
  EXPECT_LT(i_tol, 2e-3 * eig.minCoeff());
  EXPECT_NEAR(m.volume, g.ref.volume, g.volume_tol + m.rel_tolerance * m.volume);
  EXPECT_NEAR(m.mass, rho * g.ref.volume, rho * g.volume_tol + m.rel_tolerance * m.mass);
  EXPECT_LE((m.centroid - g.ref.centroid).norm(), g.centroid_tol + 1e-9 * size);
  const Mat3 ig = inertia_from_second_moments(g.ref.j, rho);
  EXPECT_LE(max_abs(m.inertia - ig), i_tol + m.rel_tolerance * eig.minCoeff())
      << "product:\n" << m.inertia << "\ngrid:\n" << ig;
}

/// Exact mass properties of two spheres whose centres lie on the axis through `base` along unit
/// `u`: sphere 1 of radius r1 at t = 0, sphere 2 of radius r2 at t = d. Every cross-section normal
/// to the axis is a disc (the larger of two concentric ones), of squared radius
/// R^2(t) = max(r1^2 - t^2, r2^2 - (t - d)^2), a piecewise quadratic; V = int pi R^2 dt,
/// int t dV = int pi t R^2 dt, int t^2 dV = int pi t^2 R^2 dt, and the second moment about a
/// transverse direction is int pi R^4 / 4 dt. The pieces are split where the two quadratics cross
/// and at the sphere ends, and integrated by a 5-point Gauss-Legendre rule, exact for these
/// degree-4 polynomials.
Reference coaxial_pair(const Vec3& base, const Vec3& u, double r1, double r2, double d) {
  std::vector<double> cuts{-r1, r1, d - r2, d + r2};
  if (d > 0) cuts.push_back((d * d + r1 * r1 - r2 * r2) / (2 * d));
  const double tlo = std::min(-r1, d - r2), thi = std::max(r1, d + r2);
  for (double& t : cuts) t = std::clamp(t, tlo, thi);
  std::sort(cuts.begin(), cuts.end());
  const std::array<double, 5> gx{-0.9061798459386640, -0.5384693101056831, 0.0,
                                 0.5384693101056831, 0.9061798459386640};
  const std::array<double, 5> gw{0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                 0.4786286704993665, 0.2369268850561891};
  const auto r2_of = [&](double t, int which) {
    return which == 1 ? r1 * r1 - t * t : r2 * r2 - (t - d) * (t - d);
  };
  double v = 0, mt = 0, mtt = 0, trans = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    if (b <= a) continue;
    const double mid = 0.5 * (a + b);
    // On this piece R^2 is one of the quadratics (the larger one), or 0 outside both spheres.
    int which = r2_of(mid, 1) >= r2_of(mid, 2) ? 1 : 2;
    if (r2_of(mid, which) <= 0) continue;
    for (std::size_t q = 0; q < gx.size(); ++q) {
      const double t = mid + 0.5 * (b - a) * gx[q];
      const double wq = 0.5 * (b - a) * gw[q];
      const double R2 = r2_of(t, which);
      v += wq * kPi * R2;
      mt += wq * kPi * t * R2;
      mtt += wq * kPi * t * t * R2;
      trans += wq * kPi * R2 * R2 / 4;
    }
  }
  Reference ref;
  ref.volume = v;
  const double tc = mt / v;
  ref.centroid = base + tc * u;
  const double axial = mtt - v * tc * tc;
  ref.j = axial * u * u.transpose() + trans * (Mat3::Identity() - u * u.transpose());
  return ref;
}

/// Relative spread (max - min) / max of the eigenvalues of a symmetric matrix.
double eigen_spread(const Mat3& m) {
  const Vec3 e = Eigen::SelfAdjointEigenSolver<Mat3>(m).eigenvalues();
  return (e.maxCoeff() - e.minCoeff()) / e.maxCoeff();
}

TEST(UnionMass, SingleSphereMatchesClosedForm) {
  const double r = 2.5e-3, rho = 2500.0;
  const Vec3 c(0.1, -0.2, 0.35);
  const MassProperties m = union_of_spheres_mass({c}, {r}, rho);
  const double v = sphere_volume(r), mass = rho * v, i0 = 0.4 * mass * r * r;
  EXPECT_NEAR(m.volume, v, 1e-10 * v);
  EXPECT_NEAR(m.mass, mass, 1e-10 * mass);
  EXPECT_LE((m.centroid - c).norm(), 1e-10 * r);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      EXPECT_NEAR(m.inertia(a, b), a == b ? i0 : 0.0, 1e-10 * i0) << a << "," << b;
    }
  }
  EXPECT_GT(m.rel_tolerance, 0.0);
  EXPECT_LE(m.rel_tolerance, 1e-7);
}

TEST(UnionMass, TwoOverlappingEqualSpheresMatchLensAndGrid) {
  const double r = 1e-3, d = 0.6e-3, rho = 1000.0;
  const Vec3 u = Vec3(1, 2, 2) / 3.0;  // a direction off the axes
  const Vec3 c0(0.2e-3, -0.1e-3, 0.05e-3);
  const std::vector<Vec3> c{c0, c0 + d * u};
  const std::vector<double> radii{r, r};
  const MassProperties m = union_of_spheres_mass(c, radii, rho);

  // Volume: two spheres minus the lens they share.
  const double lens = kPi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12;
  const double v = 2 * sphere_volume(r) - lens;
  EXPECT_NEAR(m.volume, v, 1e-9 * v);
  EXPECT_NEAR(m.mass, rho * v, 1e-9 * rho * v);
  EXPECT_LE((m.centroid - (c0 + 0.5 * d * u)).norm(), 1e-9 * r);  // symmetry

  // Inertia: exact 1D integration over the axis of the pair.
  const Reference exact = coaxial_pair(c0, u, r, r, d);
  EXPECT_NEAR(exact.volume, v, 1e-12 * v);  // the two references agree
  const Mat3 ie = inertia_from_second_moments(exact.j, rho);
  EXPECT_LE(max_abs(m.inertia - ie), 1e-9 * ie.trace()) << m.inertia << "\n" << ie;

  // Inertia: brute-force grid with rigorous error bounds (see ColumnQuadtree).
  expect_matches_grid(m, grid_check(c, radii, 3e-3), rho);
}

TEST(UnionMass, UnequalSpheresStackedAlongZMatchExactIntegration) {
  // Coaxial along z: every slice holds two concentric discs (one inside the other, identical at
  // one height), the degenerate case of the disc union.
  const double r1 = 1.0, r2 = 0.7, d = 1.1;
  const Vec3 c0(0.3, 0.2, -0.4), u(0, 0, 1);
  const MassProperties m = union_of_spheres_mass({c0, c0 + d * u}, {r1, r2}, 1.0);
  const Reference exact = coaxial_pair(c0, u, r1, r2, d);
  EXPECT_NEAR(m.volume, exact.volume, 1e-9 * exact.volume);
  EXPECT_LE((m.centroid - exact.centroid).norm(), 1e-9);
  const Mat3 ie = inertia_from_second_moments(exact.j, 1.0);
  EXPECT_LE(max_abs(m.inertia - ie), 1e-9 * ie.trace()) << m.inertia << "\n" << ie;
}

TEST(UnionMass, DisjointSpheresAddUpByParallelAxisTheorem) {
  const std::vector<Vec3> c{{0, 0, 0}, {3.0, 0.5, 0}, {0.5, -2.5, 1.5}};
  const std::vector<double> r{1.0, 1.2, 0.6};
  const double rho = 3.0;
  const MassProperties m = union_of_spheres_mass(c, r, rho);
  double mass = 0;
  Vec3 mc = Vec3::Zero();
  for (std::size_t i = 0; i < c.size(); ++i) {
    mass += rho * sphere_volume(r[i]);
    mc += rho * sphere_volume(r[i]) * c[i];
  }
  const Vec3 cg = mc / mass;
  Mat3 inertia = Mat3::Zero();
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double mi = rho * sphere_volume(r[i]);
    const Vec3 dv = c[i] - cg;
    inertia += 0.4 * mi * r[i] * r[i] * Mat3::Identity() +
               mi * (dv.squaredNorm() * Mat3::Identity() - dv * dv.transpose());
  }
  EXPECT_NEAR(m.mass, mass, 1e-9 * mass);
  EXPECT_NEAR(m.volume, mass / rho, 1e-9 * mass / rho);
  EXPECT_LE((m.centroid - cg).norm(), 1e-9);
  EXPECT_LE(max_abs(m.inertia - inertia), 1e-9 * inertia.trace()) << m.inertia << "\n" << inertia;
}

TEST(UnionMass, SphereInsideAnotherAndDuplicatesAddNothing) {
  const Vec3 big(1.0, 2.0, 3.0);
  const double r = 2.0, rho = 7.0;
  const MassProperties one = union_of_spheres_mass({big}, {r}, rho);
  // A small sphere strictly inside, one touching the big sphere from inside, and a duplicate.
  const MassProperties many = union_of_spheres_mass(
      {Vec3(1.5, 2.0, 3.2), big, Vec3(1.0, 2.0, 4.5), big}, {0.5, r, 0.5, r}, rho);
  const double v = sphere_volume(r), i0 = 0.4 * rho * v * r * r;
  for (const MassProperties* m : {&one, &many}) {
    EXPECT_NEAR(m->volume, v, 1e-10 * v);
    EXPECT_LE((m->centroid - big).norm(), 1e-10 * r);
    EXPECT_LE(max_abs(m->inertia - i0 * Mat3::Identity()), 1e-10 * i0);
  }
}

TEST(UnionMass, Tc105ParticleMatchesPublishedValuesAndGrid) {
  // TC105 benchmark, DESIGN section 3 (in the product: data/tc105.toml): four spheres of radius
  // 3.101e-3 m at the vertices of a regular tetrahedron of edge 3.101e-3 m, resin 1111 kg/m^3.
  const double r = 3.101e-3, rho = 1111.0;
  const std::vector<Vec3> c{{0.0, 0.0, 0.0},
                            {3.101e-3, 0.0, 0.0},
                            {1.551e-3, 0.895e-3, 2.532e-3},
                            {1.551e-3, 2.685e-3, 0.0}};
  const std::vector<double> radii(4, r);
  const MassProperties m = union_of_spheres_mass(c, radii, rho);

  // Published (TC105 benchmark, DESIGN section 3): volume 332.97 mm^3, mass 3.699e-4 kg,
  // isotropic inertia 2.869e-9 kg m^2 about the centroid.
  EXPECT_NEAR(m.volume, 332.97e-9, 1e-3 * 332.97e-9);
  EXPECT_NEAR(m.mass, 3.699e-4, 1e-3 * 3.699e-4);
  const Vec3 eig = Eigen::SelfAdjointEigenSolver<Mat3>(m.inertia).eigenvalues();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(eig[k], 2.869e-9, 5e-3 * 2.869e-9) << k;
  EXPECT_LT(eigen_spread(m.inertia), 0.01);  // nearly isotropic (tetrahedral symmetry)
  EXPECT_LE(m.rel_tolerance, 1e-7);

  // The known trap: summing the four spheres ignores the overlaps, about 50 % too heavy.
  const double naive = 4 * rho * sphere_volume(r);
  EXPECT_NEAR(naive / m.mass, 1.5, 0.05);

  // Independent brute-force grid with rigorous error bounds (see ColumnQuadtree).
  expect_matches_grid(m, grid_check(c, radii, 3e-3), rho);
}

TEST(UnionMass, IrregularClusterMatchesGrid) {
  // Unequal spheres in general position: pair and triple overlaps, one sphere poking through two.
  const std::vector<Vec3> c{{0, 0, 0},      {1.1, 0.2, -0.1}, {0.4, 0.9, 0.5},
                            {0.3, 0.3, 1.2}, {-0.8, 0.6, 0.3}, {1.6, 1.3, 0.9}};
  const std::vector<double> r{1.0, 0.8, 0.6, 0.7, 0.5, 0.45};
  const MassProperties m = union_of_spheres_mass(c, r, 2.0, 1e-9);
  EXPECT_LE(m.rel_tolerance, 1e-9);
  expect_matches_grid(m, grid_check(c, r, 5e-3), 2.0);
}

TEST(UnionMass, InvalidInputsThrow) {
  const std::vector<Vec3> c1{Vec3::Zero()};
  const std::vector<double> r1{1.0};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(union_of_spheres_mass({}, {}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, {1.0, 2.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, {0.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, {-1.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, {nan}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, {inf}, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass({Vec3(0, nan, 0)}, r1, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass({Vec3(inf, 0, 0)}, r1, 1.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, r1, 0.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, r1, -5.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, r1, nan), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, r1, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(union_of_spheres_mass(c1, r1, 1.0, nan), std::invalid_argument);
  try {
    union_of_spheres_mass(c1, {-1.0}, 1.0);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radius 0"), std::string::npos) << e.what();
  }
}

}  // namespace
