#include "contact/pairs/levelset_contact.h"

#include <algorithm>
#include <cmath>

namespace ss::pairs {

namespace {

/// Sum of the penetrating nodes of one candidate (see levelset_contact.h).
struct Accum {
  Vec3 nsum = Vec3::Zero(), psum = Vec3::Zero();
  double wsum = 0, dmax = 0;
  void add(const Vec3& n, const Vec3& m, double d) {
    nsum += d * n;
    psum += d * m;
    wsum += d;
    dmax = std::max(dmax, d);
  }
  bool finish(ContactGeom& g, double r_eff, const Vec3& fallback) const {
    if (!(wsum > 0)) return false;
    const double nn = nsum.norm();
    g.normal = nn > 0 ? Vec3(nsum / nn) : fallback;
    g.overlap = dmax;
    g.point = psum / wsum;
    g.r_eff = r_eff;
    return true;
  }
};

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 0 ? Vec3(v / n) : fallback;
}

/// Nodes of A inside B. `sign` +1: the contact normal (B to A) is B's outward normal; -1: the
/// roles are swapped (A is the candidate's b), so the normal is flipped.
void nodes_inside(const PosedLevelSet& A, const PosedLevelSet& B, double sign, Accum& acc,
                  LevelSetStats& st) {
  const LevelSetGeometry& ga = *A.g;
  const LevelSetGeometry& gb = *B.g;
  const Mat3 M = B.G * A.R;          // A body -> B grid
  const Vec3 u = B.G * A.x + B.t;
  const Vec3 ob = gb.off;            // B's centre of mass in B's grid frame
  const double RB = gb.bound_radius, RB2 = RB * RB, hB = gb.grid.h;
  const Vec3 fallback = unit_or(sign * (A.x - B.x), Vec3::UnitZ());
  for (const NodeCluster& cl : ga.clusters) {
    const Vec3 qc = M * cl.centre + u;
    if ((qc - ob).norm() > RB + cl.radius) continue;
    const LevelSetSample sc = gb.grid.sample(qc, false);
    ++st.node_samples;
    // A lower bound of the distance from the cluster centre to B (phi is a distance).
    const double lower =
        sc.saturated ? (sc.phi > 0 ? gb.band_outside - 2 * hB : -1e300) : sc.phi - 0.5 * hB;
    if (lower > cl.radius) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      const Vec3 q = M * ga.nodes[i] + u;
      if ((q - ob).squaredNorm() > RB2) continue;
      LevelSetSample s = gb.grid.sample(q, false);
      ++st.node_samples;
      if (!(s.phi < 0)) continue;
      s = gb.grid.sample(q, true);
      double d = -s.phi;
      if (s.saturated) {
        ++st.band_limited;
        d = std::min(d, gb.band_inside);
      }
      const Vec3 n = unit_or(B.G.transpose() * s.grad, sign * fallback);  // out of B, world
      const Vec3 x = A.x + A.R * ga.nodes[i];
      acc.add(sign * n, x + n * (0.5 * d), d);
    }
  }
}

}  // namespace

PosedLevelSet posed_levelset(const LevelSetGeometry& g, const Vec3& x, const Mat3& R) {
  PosedLevelSet p;
  p.g = &g;
  p.x = x;
  p.R = R;
  // x_grid = rot x_body + off, x_body = R^T (x - xc).
  p.G = g.rot * R.transpose();
  p.t = g.off - p.G * x;
  return p;
}

bool levelset_levelset(const PosedLevelSet& A, const PosedLevelSet& B, ContactGeom& g,
                       LevelSetStats& st) {
  ++st.contacts;
  Accum acc;
  nodes_inside(A, B, 1.0, acc, st);
  nodes_inside(B, A, -1.0, acc, st);
  const double ra = A.g->curvature_radius, rb = B.g->curvature_radius;
  return acc.finish(g, ra * rb / (ra + rb), unit_or(A.x - B.x, Vec3::UnitZ()));
}

bool sphere_levelset(const Vec3& c, double r, const PosedLevelSet& B, ContactGeom& g,
                     LevelSetStats& st) {
  ++st.contacts;
  const LevelSetGeometry& gb = *B.g;
  const double rb = gb.curvature_radius, reff = r * rb / (r + rb);
  const LevelSetSample s = B.sample(c);
  ++st.node_samples;
  if (!s.saturated) {
    const double d = r - s.phi;
    if (!(d > 0)) return false;
    g.normal = unit_or(s.grad, unit_or(c - B.x, Vec3::UnitZ()));
    g.overlap = d;
    g.point = c - g.normal * (r - 0.5 * d);
    g.r_eff = reff;
    return true;
  }
  if (s.phi > 0 && gb.band_outside - 2 * gb.grid.h >= r) return false;  // farther than r
  // The centre is outside the stored band: B's nodes against the analytic sphere.
  ++st.sphere_fallbacks;
  Accum acc;
  for (const NodeCluster& cl : gb.clusters) {
    const Vec3 cw = B.x + B.R * cl.centre;
    if ((cw - c).norm() > r + cl.radius) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      const Vec3 p = B.x + B.R * gb.nodes[i];
      const double dist = (p - c).norm();
      if (dist >= r) continue;
      const Vec3 n = unit_or(p - c, Vec3::UnitZ());  // out of the sphere (A)
      const double d = r - dist;
      acc.add(-n, p + n * (0.5 * d), d);
    }
  }
  return acc.finish(g, reff, unit_or(c - B.x, Vec3::UnitZ()));
}

bool levelset_wall(const PosedLevelSet& A, const Wall& w, ContactGeom& g, LevelSetStats& st) {
  ++st.contacts;
  const LevelSetGeometry& ga = *A.g;
  // Signed height of p above the wall on the centre's side, the normal there, and whether p
  // lies within the wall's extent.
  double side = 1;
  if (w.kind == kWallCylinder) {
    const Vec3 rel = A.x - w.origin;
    side = (rel - rel.dot(w.normal) * w.normal).norm() < w.radius ? -1.0 : 1.0;  // -1: inside
  } else {
    side = (A.x - w.origin).dot(w.normal) >= 0 ? 1.0 : -1.0;
  }
  auto height = [&](const Vec3& p, Vec3* n, bool* within) {
    const Vec3 rel = p - w.origin;
    switch (w.kind) {
      case kWallPanel: {
        if (within) *within = std::abs(rel.dot(w.u)) <= w.half_u && std::abs(rel.dot(w.v)) <= w.half_v;
        if (n) *n = side * w.normal;
        return side * rel.dot(w.normal);
      }
      case kWallDisk: {
        const double a = rel.dot(w.normal);
        if (within) *within = (rel - a * w.normal).norm() <= w.radius;
        if (n) *n = side * w.normal;
        return side * a;
      }
      case kWallCylinder:
      default: {
        const double a = rel.dot(w.normal);
        const Vec3 radial = rel - a * w.normal;
        const double rho = radial.norm();
        if (within) *within = a >= w.axial_min && a <= w.axial_max;
        if (n) *n = (side > 0 ? 1.0 : -1.0) * unit_or(radial, w.u);
        return side > 0 ? rho - w.radius : w.radius - rho;
      }
    }
  };
  bool centre_within = false;
  height(A.x, nullptr, &centre_within);
  if (!centre_within) {
    // The centre is beyond an edge or rim (e.g. pouring over the top of a cylinder wall): the
    // side is not defined by the centre, and the wall meets the body at its edge. The edge point
    // nearest the centre, q, sampled in A's grid: overlap -phi_A(q), normal -grad phi_A (like a
    // sphere at a plate edge).
    const Vec3 q = wall_closest_point(w, A.x);
    const LevelSetSample s = A.sample(q);
    ++st.node_samples;
    if (!(s.phi < 0)) return false;
    double d = -s.phi;
    if (s.saturated) {
      ++st.band_limited;
      d = std::min(d, ga.band_inside);
    }
    g.normal = -unit_or(s.grad, unit_or(q - A.x, Vec3::UnitZ()));
    g.overlap = d;
    g.point = q - g.normal * (0.5 * d);
    g.r_eff = ga.curvature_radius;
    return true;
  }
  Accum acc;
  for (const NodeCluster& cl : ga.clusters) {
    if (height(A.x + A.R * cl.centre, nullptr, nullptr) > cl.radius) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      const Vec3 p = A.x + A.R * ga.nodes[i];
      Vec3 n;
      bool within = false;
      const double hp = height(p, &n, &within);
      ++st.node_samples;
      if (!(hp < 0) || !within) continue;
      const double d = -hp;
      acc.add(n, p + n * (0.5 * d), d);
    }
  }
  return acc.finish(g, ga.curvature_radius, side * w.normal);
}

}  // namespace ss::pairs
