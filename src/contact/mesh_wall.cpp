#include "contact/mesh_wall.h"

#include "contact/mesh_query.h"

#include "core/error.h"
#include "shapes/mesh_io.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace ss {

namespace {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

/// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5) and its
/// feature: 0 inside, 1..3 edge ab, bc, ca, 4..6 vertex a, b, c.
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int& feat) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    feat = 4;
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    feat = 5;
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    feat = 1;
    return a + (d1 / (d1 - d3)) * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    feat = 6;
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    feat = 3;
    return a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    feat = 2;
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  feat = 0;
  const double den = 1.0 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

/// Squared distance of p to a node's box (0 inside).
inline double box_dist2(const MeshWall::Node& nd, const Vec3& p) {
  const Vec3 q = nd.axis.transpose() * (p - nd.centre);
  const Vec3 out = (q.cwiseAbs() - nd.extent).cwiseMax(0.0);
  return out.squaredNorm();
}

/// Triangles whose box lies within r of c: a walk down the hierarchy (no allocation once the
/// thread's stack has grown).
void candidates(const MeshWall& m, const Vec3& c, double r, std::vector<int>& out) {
  out.clear();
  thread_local std::vector<int> stack;
  stack.clear();
  stack.push_back(0);
  const double r2 = r * r * (1 + 1e-9);
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const MeshWall::Node& nd = m.nodes[static_cast<std::size_t>(i)];
    if (box_dist2(nd, c) > r2) continue;
    if (nd.child < 0) out.push_back(-nd.child - 1);
    else {
      stack.push_back(nd.child + 1);
      stack.push_back(nd.child);
    }
  }
  std::sort(out.begin(), out.end());
}

}  // namespace

std::shared_ptr<const MeshWall> make_mesh_wall(const Mesh& mesh, double scale, const std::string& file) {
  auto m = std::make_shared<MeshWall>();
  m->file = file;
  for (const Vec3& p : mesh.vertices) m->v.push_back(scale * p);
  m->tri = mesh.triangles;
  if (m->tri.empty()) throw RuntimeError("mesh wall '" + file + "' has no triangles");
  m->lo = m->hi = m->v.front();
  for (const Vec3& p : m->v) {
    m->lo = m->lo.cwiseMin(p);
    m->hi = m->hi.cwiseMax(p);
  }
  std::map<std::pair<int, int>, int> edges;
  m->vertex_tris.assign(m->v.size(), {});
  for (std::size_t t = 0; t < m->tri.size(); ++t) {
    const auto& T = m->tri[t];
    const Vec3 nn = (m->v[T[1]] - m->v[T[0]]).cross(m->v[T[2]] - m->v[T[0]]);
    if (!(nn.norm() > 0)) throw RuntimeError("mesh wall '" + file + "': triangle " + std::to_string(t) + " is degenerate after scaling");
    m->n.push_back(nn.normalized());
    std::array<int, 3> ids{};
    for (int e = 0; e < 3; ++e) {
      const int a = T[e], b = T[(e + 1) % 3];
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = edges.find(key);
      if (it == edges.end()) {
        it = edges.emplace(key, static_cast<int>(m->edge_tris.size())).first;
        m->edge_tris.emplace_back();
      }
      ids[e] = it->second;
      m->edge_tris[it->second].push_back(static_cast<int>(t));
      m->vertex_tris[T[e]].push_back(static_cast<int>(t));
    }
    m->edge_id.push_back(ids);
  }
  m->vertex_on_boundary.assign(m->v.size(), 0);
  for (std::size_t t = 0; t < m->tri.size(); ++t)
    for (int e = 0; e < 3; ++e)
      if (m->edge_tris[static_cast<std::size_t>(m->edge_id[t][e])].size() == 1) {
        m->vertex_on_boundary[static_cast<std::size_t>(m->tri[t][e])] = 1;
        m->vertex_on_boundary[static_cast<std::size_t>(m->tri[t][(e + 1) % 3])] = 1;
      }
  auto bvh = std::make_shared<Bvh>();
  std::vector<fcl::Vector3d> pts(m->v.begin(), m->v.end());
  std::vector<fcl::Triangle> tris;
  for (const auto& T : m->tri) tris.emplace_back(T[0], T[1], T[2]);
  bvh->beginModel(static_cast<int>(tris.size()), static_cast<int>(pts.size()));
  bvh->addSubModel(pts, tris);
  bvh->endModel();
  bvh->computeLocalAABB();
  m->nodes.resize(static_cast<std::size_t>(bvh->getNumBVs()));
  for (int i = 0; i < bvh->getNumBVs(); ++i) {
    const auto& bn = bvh->getBV(i);
    MeshWall::Node& nd = m->nodes[static_cast<std::size_t>(i)];
    nd.centre = bn.bv.obb.To;
    nd.axis = bn.bv.obb.axis;
    // widened by a rounding margin so that a triangle on the box face is never missed
    nd.extent = bn.bv.obb.extent.array() + 1e-12 * (m->hi - m->lo).norm();
    nd.child = bn.isLeaf() ? -(bn.primitiveId() + 1) : bn.leftChild();
  }
  m->bvh = bvh;
  return m;
}

int mesh_sphere_contacts(const MeshWall& m, const Vec3& c, double r, ContactGeom* out, int max,
                         int* all) {
  thread_local std::vector<int> cand;
  candidates(m, c, r, cand);
  struct Hit {
    Vec3 p;
    double d;
    int feat;  // 0 face, 1 edge, 2 vertex
    int id;    // triangle, global edge or vertex
  };
  thread_local std::vector<Hit> hits;
  hits.clear();
  for (int t : cand) {
    const auto& T = m.tri[static_cast<std::size_t>(t)];
    int f = 0;
    const Vec3 p = closest_on_triangle(c, m.v[T[0]], m.v[T[1]], m.v[T[2]], f);
    const double d = (c - p).norm();
    if (!(d < r)) continue;
    if (f == 0) hits.push_back({p, d, 0, t});
    else if (f <= 3) hits.push_back({p, d, 1, m.edge_id[static_cast<std::size_t>(t)][f - 1]});
    else hits.push_back({p, d, 2, T[f - 4]});
  }
  // Which triangles, edges and vertices already hold a face (or an edge) contact.
  auto has_face = [&](int t) {
    for (const Hit& h : hits)
      if (h.feat == 0 && h.id == t) return true;
    return false;
  };
  // Two face contacts on triangles that share an edge folded by less than kFlatFold are one
  // place of contact on a faceted curved surface (a polygonal cylinder seen from inside: both
  // faces' slabs overlap near the fold, and both would carry the whole overlap): the nearer is
  // kept. Sharper folds (a real valley) keep both.
  constexpr double kFlatFoldCos = 0.98480775301220802;  // cos(10 deg)
  auto nearer_flat_neighbour = [&](const Hit& h) {
    const auto t = static_cast<std::size_t>(h.id);
    for (const Hit& o : hits) {
      if (o.feat != 0 || o.id == h.id || !(o.d < h.d || (o.d == h.d && o.id < h.id))) continue;
      if (std::abs(m.n[t].dot(m.n[static_cast<std::size_t>(o.id)])) < kFlatFoldCos) continue;
      for (int e = 0; e < 3; ++e)
        for (int u : m.edge_tris[static_cast<std::size_t>(m.edge_id[t][e])])
          if (u == o.id) return true;
    }
    return false;
  };
  thread_local std::vector<Hit> kept;
  kept.clear();
  for (const Hit& h : hits) {
    bool keep = true;
    if (h.feat == 0) {
      keep = !nearer_flat_neighbour(h);
    } else if (h.feat == 1) {
      for (int t : m.edge_tris[static_cast<std::size_t>(h.id)]) keep = keep && !has_face(t);
    } else if (h.feat == 2) {
      for (int t : m.vertex_tris[static_cast<std::size_t>(h.id)]) {
        keep = keep && !has_face(t);
        // an edge contact of a triangle at this vertex that is as near (a farther one is
        // another place of contact, e.g. across a concave corner)
        for (const Hit& o : hits)
          if (o.feat == 1 && o.d <= h.d + 1e-12 * r)
            for (int u : m.edge_tris[static_cast<std::size_t>(o.id)]) keep = keep && u != t;
      }
    }
    for (const Hit& o : kept)  // an edge or vertex reported by each of its triangles: once
      if (o.feat == h.feat && o.id == h.id && h.feat != 0) keep = false;
    if (keep) kept.push_back(h);
  }
  std::stable_sort(kept.begin(), kept.end(), [](const Hit& a, const Hit& b) { return a.d < b.d; });
  if (all) *all = static_cast<int>(kept.size());
  const int n = std::min<int>(max, static_cast<int>(kept.size()));
  for (int i = 0; i < n; ++i) {
    const Hit& h = kept[static_cast<std::size_t>(i)];
    ContactGeom& g = out[i];
    const Vec3 d = c - h.p;
    g.normal = h.d > 1e-14 * r ? Vec3(d / h.d)
                               : (h.feat == 0 ? m.n[static_cast<std::size_t>(h.id)] : Vec3::UnitZ());
    g.overlap = r - h.d;
    g.point = h.p - g.normal * (0.5 * g.overlap);
    g.r_eff = r;
  }
  return n;
}

bool mesh_within(const MeshWall& m, const Vec3& p, double d) {
  thread_local std::vector<int> stack;
  stack.clear();
  stack.push_back(0);
  const double d2 = d * d;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const MeshWall::Node& nd = m.nodes[static_cast<std::size_t>(i)];
    if (box_dist2(nd, p) >= d2) continue;
    if (nd.child < 0) {
      const auto& T = m.tri[static_cast<std::size_t>(-nd.child - 1)];
      int f = 0;
      if ((closest_on_triangle(p, m.v[T[0]], m.v[T[1]], m.v[T[2]], f) - p).squaredNorm() < d2) return true;
      continue;
    }
    stack.push_back(nd.child + 1);
    stack.push_back(nd.child);
  }
  return false;
}

bool mesh_segment_crosses(const MeshWall& m, const Vec3& a, const Vec3& b) {
  thread_local std::vector<int> stack;
  stack.clear();
  stack.push_back(0);
  const Vec3 ab = b - a;
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const MeshWall::Node& nd = m.nodes[static_cast<std::size_t>(i)];
    // Segment against the box (slabs in the box frame).
    const Vec3 o = nd.axis.transpose() * (a - nd.centre), d = nd.axis.transpose() * ab;
    double t0 = 0, t1 = 1;
    bool hit = true;
    for (int k = 0; k < 3 && hit; ++k) {
      if (std::abs(d[k]) < 1e-300) {
        hit = std::abs(o[k]) <= nd.extent[k];
        continue;
      }
      double lo = (-nd.extent[k] - o[k]) / d[k], hi = (nd.extent[k] - o[k]) / d[k];
      if (lo > hi) std::swap(lo, hi);
      t0 = std::max(t0, lo);
      t1 = std::min(t1, hi);
      hit = t0 <= t1;
    }
    if (!hit) continue;
    if (nd.child >= 0) {
      stack.push_back(nd.child + 1);
      stack.push_back(nd.child);
      continue;
    }
    // Segment against the triangle (Moller-Trumbore), the parameter in [0, 1].
    const auto& T = m.tri[static_cast<std::size_t>(-nd.child - 1)];
    const Vec3 e1 = m.v[T[1]] - m.v[T[0]], e2 = m.v[T[2]] - m.v[T[0]];
    const Vec3 pv = ab.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300) continue;  // parallel to the plane
    const double inv = 1.0 / det;
    const Vec3 tv = a - m.v[T[0]];
    const double u = tv.dot(pv) * inv;
    if (u < 0 || u > 1) continue;
    const Vec3 qv = tv.cross(e1);
    const double v = ab.dot(qv) * inv;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(qv) * inv;
    if (t >= 0 && t <= 1) return true;
  }
  return false;
}

void mesh_candidates(const MeshWall& m, const Vec3& c, double r, std::vector<int>& out) {
  candidates(m, c, r, out);
}

Vec3 mesh_closest_point(const MeshWall& m, const Vec3& p, bool* boundary) {
  const MeshPoint q = mesh_closest_feature(m, p);
  if (boundary) {
    const auto t = static_cast<std::size_t>(q.tri);
    if (q.feat == 0) *boundary = false;
    else if (q.feat <= 3) *boundary = m.edge_tris[static_cast<std::size_t>(m.edge_id[t][q.feat - 1])].size() == 1;
    else *boundary = m.vertex_on_boundary[static_cast<std::size_t>(m.tri[t][q.feat - 4])] != 0;
  }
  return q.p;
}

MeshPoint mesh_closest_feature(const MeshWall& m, const Vec3& p) {
  // Branch and bound: nearer boxes first, a box skipped once it is farther than the best
  // triangle found.
  thread_local std::vector<std::pair<double, int>> stack;
  stack.clear();
  stack.emplace_back(box_dist2(m.nodes[0], p), 0);
  double best = std::numeric_limits<double>::infinity();
  Vec3 best_p = m.v.front();
  int best_t = 0, best_f = 0;
  while (!stack.empty()) {
    const auto [d2, i] = stack.back();
    stack.pop_back();
    if (d2 >= best) continue;
    const MeshWall::Node& nd = m.nodes[static_cast<std::size_t>(i)];
    if (nd.child < 0) {
      const auto& T = m.tri[static_cast<std::size_t>(-nd.child - 1)];
      int f = 0;
      const Vec3 q = closest_on_triangle(p, m.v[T[0]], m.v[T[1]], m.v[T[2]], f);
      const double e2 = (q - p).squaredNorm();
      if (e2 < best) {
        best = e2;
        best_p = q;
        best_t = -nd.child - 1;
        best_f = f;
      }
      continue;
    }
    const double a = box_dist2(m.nodes[static_cast<std::size_t>(nd.child)], p);
    const double b = box_dist2(m.nodes[static_cast<std::size_t>(nd.child + 1)], p);
    if (a <= b) {  // the nearer child on top of the stack
      stack.emplace_back(b, nd.child + 1);
      stack.emplace_back(a, nd.child);
    } else {
      stack.emplace_back(a, nd.child);
      stack.emplace_back(b, nd.child + 1);
    }
  }
  return {best_p, best_t, best_f};
}

}  // namespace ss
