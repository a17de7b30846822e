#include "contact/pairs/levelset_contact.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ss::pairs {

namespace {

/// Sum of the penetrating nodes of one patch (see levelset_contact.h).
struct Accum {
  Vec3 nsum = Vec3::Zero(), psum = Vec3::Zero();
  double wsum = 0, dmax = 0;
  void add(const Vec3& n, const Vec3& m, double d) {
    nsum += d * n;
    psum += d * m;
    wsum += d;
    dmax = std::max(dmax, d);
  }
  void add(const Accum& o) {
    nsum += o.nsum;
    psum += o.psum;
    wsum += o.wsum;
    dmax = std::max(dmax, o.dmax);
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

/// One penetrating node: normal (B to A), middle point, depth.
struct Hit {
  Vec3 n, m;
  double d;
};

/// The penetrating nodes of one candidate, grouped into patches at the end (make_patches).
/// A per-thread buffer: the kernels run candidates in parallel, one candidate per call.
struct Hits {
  std::vector<Hit> v;
  void add(const Vec3& n, const Vec3& m, double d) { v.push_back({n, m, d}); }
};

Hits& thread_hits() {
  thread_local Hits h;
  h.v.clear();
  return h;
}

/// Groups the hits into patches (levelset_contact.h) and fills out; false when there is none.
///
/// The greedy rule (deepest node first, each node joins the nearest patch whose first node is
/// within rho with an agreeing normal, else starts one) without sorting the hits: the patches'
/// first nodes ("seeds") are found deepest first, a seed being the deepest node that no deeper
/// seed covers; every other node then joins the nearest covering seed deeper than itself, which
/// is the patch the sorted greedy walk would give it. Depth ties go to the earlier node. Cost
/// O(hits x patches) instead of a sort of the hits (which was a tenth of a step at d/50).
bool make_patches(Hits& hits, double rho, double r_eff, const Vec3& fallback,
                  LevelSetContacts& out, LevelSetStats& st) {
  out.n = 0;
  const std::vector<Hit>& v = hits.v;
  const std::size_t nh = v.size();
  if (nh == 0) return false;
  const double rho2 = rho * rho;
  auto covers = [&](std::size_t seed, std::size_t i) {
    return (v[i].m - v[seed].m).squaredNorm() < rho2 && v[i].n.dot(v[seed].n) > 0.5;
  };
  // i deeper than j in the walk order (ties: the earlier node).
  auto deeper = [&](std::size_t i, std::size_t j) {
    return v[i].d > v[j].d || (v[i].d == v[j].d && i < j);
  };
  thread_local std::vector<std::uint8_t> covered;
  thread_local std::vector<std::size_t> seeds;
  covered.assign(nh, 0);
  seeds.clear();
  for (;;) {
    std::size_t best = nh;
    for (std::size_t i = 0; i < nh; ++i)
      if (!covered[i] && (best == nh || deeper(i, best))) best = i;
    if (best == nh) break;
    seeds.push_back(best);
    covered[best] = 1;
    for (std::size_t i = 0; i < nh; ++i)
      if (!covered[i] && covers(best, i)) covered[i] = 1;
  }
  thread_local std::vector<Accum> acc;
  acc.assign(seeds.size(), Accum{});
  for (std::size_t i = 0; i < nh; ++i) {
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t k = 0; k < seeds.size(); ++k) {
      const std::size_t sk = seeds[k];
      if (sk == i) {  // a seed is its own patch
        best = k;
        break;
      }
      if (!deeper(sk, i) || !covers(sk, i)) continue;
      const double d2 = (v[i].m - v[sk].m).squaredNorm();
      if (d2 < bd) {
        bd = d2;
        best = k;
      }
    }
    acc[best].add(v[i].n, v[i].m, v[i].d);
  }
  // More patches than slots: each extra one joins the kept patch with the nearest seed.
  for (std::size_t k = kLevelSetSlots; k < seeds.size(); ++k) {
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t j = 0; j < static_cast<std::size_t>(kLevelSetSlots); ++j) {
      const double d2 = (v[seeds[k]].m - v[seeds[j]].m).squaredNorm();
      if (d2 < bd) {
        bd = d2;
        best = j;
      }
    }
    acc[best].add(acc[k]);
    ++st.patch_merges;
  }
  const std::size_t kept = std::min(seeds.size(), static_cast<std::size_t>(kLevelSetSlots));
  for (std::size_t k = 0; k < kept; ++k)
    if (acc[k].finish(out.c[out.n], r_eff, fallback)) ++out.n;
  return out.n > 0;
}

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 0 ? Vec3(v / n) : fallback;
}

/// Nodes of A inside B. `sign` +1: the contact normal (B to A) is B's outward normal; -1: the
/// roles are swapped (A is the candidate's b), so the normal is flipped.
void nodes_inside(const PosedLevelSet& A, const PosedLevelSet& B, double sign, Hits& acc,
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
      // One sample: the gradient only for a node inside (the same values as a second sample).
      const LevelSetSample s = gb.grid.sample(q, false, true);
      ++st.node_samples;
      if (!(s.phi < 0)) continue;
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

bool levelset_levelset(const PosedLevelSet& A, const PosedLevelSet& B, LevelSetContacts& out,
                       LevelSetStats& st) {
  ++st.contacts;
  Hits& acc = thread_hits();
  nodes_inside(A, B, 1.0, acc, st);
  nodes_inside(B, A, -1.0, acc, st);
  const double ra = A.g->curvature_radius, rb = B.g->curvature_radius;
  return make_patches(acc, levelset_patch_radius(ra, rb), ra * rb / (ra + rb),
                      unit_or(A.x - B.x, Vec3::UnitZ()), out, st);
}

bool sphere_levelset(const Vec3& c, double r, const PosedLevelSet& B, LevelSetContacts& out,
                     LevelSetStats& st) {
  ++st.contacts;
  out.n = 0;
  ContactGeom& g = out.c[0];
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
    out.n = 1;
    return true;
  }
  if (s.phi > 0 && gb.band_outside - 2 * gb.grid.h >= r) return false;  // farther than r
  // The centre is outside the stored band: B's nodes against the analytic sphere.
  ++st.sphere_fallbacks;
  Hits& acc = thread_hits();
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
  return make_patches(acc, levelset_patch_radius(r, rb), reff, unit_or(c - B.x, Vec3::UnitZ()),
                      out, st);
}

bool levelset_wall(const PosedLevelSet& A, const Wall& w, LevelSetContacts& out,
                   LevelSetStats& st) {
  ++st.contacts;
  out.n = 0;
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
    ContactGeom& g = out.c[0];
    g.normal = -unit_or(s.grad, unit_or(q - A.x, Vec3::UnitZ()));
    g.overlap = d;
    g.point = q - g.normal * (0.5 * d);
    g.r_eff = ga.curvature_radius;
    out.n = 1;
    return true;
  }
  Hits& acc = thread_hits();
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
  return make_patches(acc, levelset_patch_radius(ga.curvature_radius, ga.curvature_radius),
                      ga.curvature_radius, side * w.normal, out, st);
}

}  // namespace ss::pairs
