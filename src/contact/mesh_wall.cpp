#include "contact/mesh_wall.h"

#include "core/error.h"
#include "shapes/mesh_io.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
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

/// Triangles whose distance to c may be below r (FCL: sphere of radius r against the hierarchy).
void candidates(const MeshWall& m, const Vec3& c, double r, std::vector<int>& out) {
  out.clear();
  const auto bvh = std::static_pointer_cast<const Bvh>(m.bvh);
  auto sphere = std::make_shared<fcl::Sphered>(r * (1 + 1e-9));
  fcl::CollisionObjectd so(sphere, fcl::Transform3d(Eigen::Translation3d(c)));
  fcl::CollisionObjectd mo(std::const_pointer_cast<Bvh>(bvh), fcl::Transform3d::Identity());
  fcl::CollisionRequestd req(1u << 20, false);
  fcl::CollisionResultd res;
  fcl::collide(&so, &mo, req, res);
  for (std::size_t i = 0; i < res.numContacts(); ++i) {
    const auto& ct = res.getContact(i);
    out.push_back(static_cast<int>(ct.o1 == mo.collisionGeometry().get() ? ct.b1 : ct.b2));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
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
  auto bvh = std::make_shared<Bvh>();
  std::vector<fcl::Vector3d> pts(m->v.begin(), m->v.end());
  std::vector<fcl::Triangle> tris;
  for (const auto& T : m->tri) tris.emplace_back(T[0], T[1], T[2]);
  bvh->beginModel(static_cast<int>(tris.size()), static_cast<int>(pts.size()));
  bvh->addSubModel(pts, tris);
  bvh->endModel();
  bvh->computeLocalAABB();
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
  thread_local std::vector<Hit> kept;
  kept.clear();
  for (const Hit& h : hits) {
    bool keep = true;
    if (h.feat == 1) {
      for (int t : m.edge_tris[static_cast<std::size_t>(h.id)]) keep = keep && !has_face(t);
    } else if (h.feat == 2) {
      for (int t : m.vertex_tris[static_cast<std::size_t>(h.id)]) {
        keep = keep && !has_face(t);
        for (const Hit& o : hits)
          if (o.feat == 1)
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

Vec3 mesh_closest_point(const MeshWall& m, const Vec3& p) {
  const auto bvh = std::static_pointer_cast<const Bvh>(m.bvh);
  auto sphere = std::make_shared<fcl::Sphered>(1e-12);
  fcl::CollisionObjectd so(sphere, fcl::Transform3d(Eigen::Translation3d(p)));
  fcl::CollisionObjectd mo(std::const_pointer_cast<Bvh>(bvh), fcl::Transform3d::Identity());
  fcl::DistanceRequestd req(true);
  fcl::DistanceResultd res;
  fcl::distance(&so, &mo, req, res);
  // The triangle FCL names is refined exactly (its own point is that of its GJK solver).
  const int t = static_cast<int>(res.o1 == mo.collisionGeometry().get() ? res.b1 : res.b2);
  if (t >= 0 && t < static_cast<int>(m.tri.size())) {
    const auto& T = m.tri[static_cast<std::size_t>(t)];
    int f = 0;
    return closest_on_triangle(p, m.v[T[0]], m.v[T[1]], m.v[T[2]], f);
  }
  return Vec3(res.nearest_points[1]);
}

}  // namespace ss
