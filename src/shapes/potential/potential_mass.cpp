#include "shapes/potential/potential_mass.h"

#include "core/error.h"

#include <array>
#include <cmath>

namespace ss {

double potential_ray(const PotentialGeometry& p, const Vec3& c0, const Vec3& u, double t_guess) {
  double t = std::max(t_guess, 1e-300);
  Vec3 g;
  double f = potential_eval(p, c0 + t * u, &g);
  for (int i = 0; f <= 0 && i < 200; ++i) {
    t *= 2.0;
    f = potential_eval(p, c0 + t * u, &g);
  }
  // Newton from outside on a convex function: monotone, never overshoots the root.
  for (int it = 0; it < 100; ++it) {
    const double fp = g.dot(u);
    if (!(fp > 0)) break;
    const double dt = f / fp;
    t -= dt;
    f = potential_eval(p, c0 + t * u, &g);
    if (std::abs(dt) <= 1e-15 * t || f <= 0) break;
  }
  return t;
}

namespace {

constexpr int kQ = 5;
constexpr std::array<double, kQ> kX = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                       0.5384693101056831, 0.9061798459386640};
constexpr std::array<double, kQ> kW = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                       0.4786286704993665, 0.2369268850561891};

using Acc = std::array<double, 10>;  // V, Mx, My, Mz, Sxx, Syy, Szz, Sxy, Sxz, Syz

Vec3 face_dir(int face, double a, double b) {
  const int ax = face / 2;
  const double s = face % 2 ? -1.0 : 1.0;
  Vec3 d;
  d[ax] = s;
  d[(ax + 1) % 3] = a;
  d[(ax + 2) % 3] = b;
  return d;
}

struct Integrator {
  const PotentialGeometry& p;
  Vec3 c0;
  double guess;
  int rays = 0;
  double max_rho = 0;

  Acc cell(int face, double a0, double a1, double b0, double b1) {
    Acc s{};
    const double ha = 0.5 * (a1 - a0), hb = 0.5 * (b1 - b0);
    for (int i = 0; i < kQ; ++i)
      for (int j = 0; j < kQ; ++j) {
        const double a = a0 + ha * (1 + kX[i]), b = b0 + hb * (1 + kX[j]);
        const Vec3 d = face_dir(face, a, b);
        const double dn = d.norm();
        const Vec3 u = d / dn;
        const double rho = potential_ray(p, c0, u, guess);
        ++rays;
        max_rho = std::max(max_rho, rho);
        const double w = kW[i] * kW[j] * ha * hb / (dn * dn * dn);
        const double r3 = rho * rho * rho, r4 = r3 * rho, r5 = r4 * rho;
        s[0] += w * r3 / 3.0;
        for (int k = 0; k < 3; ++k) s[1 + k] += w * r4 / 4.0 * u[k];
        s[4] += w * r5 / 5.0 * u.x() * u.x();
        s[5] += w * r5 / 5.0 * u.y() * u.y();
        s[6] += w * r5 / 5.0 * u.z() * u.z();
        s[7] += w * r5 / 5.0 * u.x() * u.y();
        s[8] += w * r5 / 5.0 * u.x() * u.z();
        s[9] += w * r5 / 5.0 * u.y() * u.z();
      }
    return s;
  }

  // Returns the accepted value; adds the error estimate to err.
  Acc adapt(int face, double a0, double a1, double b0, double b1, const Acc& whole, double tolv,
            double tols, int depth, double& errv, double& errs, bool& failed) {
    const double am = 0.5 * (a0 + a1), bm = 0.5 * (b0 + b1);
    const Acc q[4] = {cell(face, a0, am, b0, bm), cell(face, am, a1, b0, bm),
                      cell(face, a0, am, bm, b1), cell(face, am, a1, bm, b1)};
    Acc sum{};
    for (const auto& c : q)
      for (int k = 0; k < 10; ++k) sum[k] += c[k];
    const double dv = std::abs(sum[0] - whole[0]);
    double ds = 0;
    for (int k = 4; k < 10; ++k) ds = std::max(ds, std::abs(sum[k] - whole[k]));
    const double area = (a1 - a0) * (b1 - b0) / 24.0;
    if ((dv <= tolv * area && ds <= tols * area) || depth >= 11) {
      if (depth >= 11 && !(dv <= tolv * area && ds <= tols * area)) failed = true;
      errv += dv;
      errs += ds;
      return sum;
    }
    Acc out{};
    const double box[4][4] = {{a0, am, b0, bm}, {am, a1, b0, bm}, {a0, am, bm, b1}, {am, a1, bm, b1}};
    for (int c = 0; c < 4; ++c) {
      const Acc r = adapt(face, box[c][0], box[c][1], box[c][2], box[c][3], q[c], tolv, tols,
                          depth + 1, errv, errs, failed);
      for (int k = 0; k < 10; ++k) out[k] += r[k];
    }
    return out;
  }
};

}  // namespace

PotentialMass potential_mass(const PotentialGeometry& p, const Vec3& c0, double rel_tol) {
  if (!(potential_eval(p, c0) < 0))
    throw RuntimeError("potential particle: the reference point is not inside the body "
                       "(f(c0) >= 0); check the planes and offsets");
  double guess = p.r;
  for (double d : p.offsets) guess = std::max(guess, d + p.r);
  guess = std::max(guess, p.R);
  Integrator in{p, c0, guess};
  constexpr int kInit = 4;
  // First pass: estimate of the totals for the absolute tolerances.
  std::vector<std::array<double, 5>> cells;
  std::vector<Acc> vals;
  Acc total{};
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i < kInit; ++i)
      for (int j = 0; j < kInit; ++j) {
        const double a0 = -1 + 2.0 * i / kInit, a1 = -1 + 2.0 * (i + 1) / kInit;
        const double b0 = -1 + 2.0 * j / kInit, b1 = -1 + 2.0 * (j + 1) / kInit;
        cells.push_back({static_cast<double>(f), a0, a1, b0, b1});
        vals.push_back(in.cell(f, a0, a1, b0, b1));
        for (int k = 0; k < 10; ++k) total[k] += vals.back()[k];
      }
  const double tolv = 0.25 * rel_tol * std::abs(total[0]);
  const double tols = 0.25 * rel_tol * (total[4] + total[5] + total[6]);
  double errv = 0, errs = 0;
  bool failed = false;
  Acc I{};
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const auto& b = cells[c];
    const Acc r = in.adapt(static_cast<int>(b[0]), b[1], b[2], b[3], b[4], vals[c], tolv, tols, 1,
                           errv, errs, failed);
    for (int k = 0; k < 10; ++k) I[k] += r[k];
  }
  if (failed)
    throw RuntimeError("potential particle: the mass integration did not reach the tolerance");
  PotentialMass m;
  m.rays = in.rays;
  m.max_radius_c0 = in.max_rho;
  const double V = I[0];
  const Vec3 M(I[1], I[2], I[3]);
  const Vec3 cen = M / V;  // relative to c0
  Mat3 S;
  S << I[4], I[7], I[8], I[7], I[5], I[9], I[8], I[9], I[6];
  S -= V * cen * cen.transpose();  // second moment about the centroid
  m.solid.volume = V;
  m.solid.centroid = c0 + cen;
  m.solid.inertia = S.trace() * Mat3::Identity() - S;
  m.rel_error = std::max(errv / V, errs / (I[4] + I[5] + I[6]));
  return m;
}

double potential_bound_radius(const PotentialGeometry& p, const Vec3& c0, const Vec3& c) {
  constexpr int kN = 48;
  double guess = std::max(p.r, p.R);
  for (double d : p.offsets) guess = std::max(guess, d + p.r);
  double best = 0;
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i <= kN; ++i)
      for (int j = 0; j <= kN; ++j) {
        const Vec3 u = face_dir(f, -1 + 2.0 * i / kN, -1 + 2.0 * j / kN).normalized();
        const double rho = potential_ray(p, c0, u, guess);
        best = std::max(best, (c0 + rho * u - c).norm());
      }
  return 1.01 * best;
}

}  // namespace ss
