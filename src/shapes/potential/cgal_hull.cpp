#include "shapes/potential/cgal_hull.h"

#include "core/error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace ss {

std::vector<HullPlane> convex_hull_planes(const std::vector<Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using P3 = K::Point_3;
  if (points.size() < 4) throw RuntimeError("a convex hull needs at least 4 points");
  std::vector<P3> pts;
  Vec3 c = Vec3::Zero();
  double scale = 0;
  for (const Vec3& p : points) {
    pts.emplace_back(p.x(), p.y(), p.z());
    c += p;
  }
  c /= static_cast<double>(points.size());
  for (const Vec3& p : points) scale = std::max(scale, (p - c).norm());
  CGAL::Surface_mesh<P3> mesh;
  CGAL::convex_hull_3(pts.begin(), pts.end(), mesh);
  if (mesh.number_of_faces() < 4) throw RuntimeError("the points are coplanar: no solid hull");
  std::vector<HullPlane> out;
  for (auto f : mesh.faces()) {
    Vec3 v[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    int i = 0;
    for (auto vd : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (i >= 3) break;
      const P3& p = mesh.point(vd);
      v[i++] = Vec3(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
    }
    Vec3 n = (v[1] - v[0]).cross(v[2] - v[0]);
    if (n.norm() <= 1e-14 * scale * scale) continue;  // sliver
    n.normalize();
    if (n.dot(v[0] - c) < 0) n = -n;  // outward (c is inside the hull)
    const double d = n.dot(v[0]);
    bool dup = false;
    for (const auto& h : out)
      if (h.normal.dot(n) > 1.0 - 1e-10 && std::abs(h.offset - d) <= 1e-10 * scale) dup = true;
    if (!dup) out.push_back({n, d});
  }
  if (out.size() < 4) throw RuntimeError("the convex hull has fewer than 4 distinct faces");
  return out;
}

HullPolytope convex_hull_polytope(const std::vector<Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using P3 = K::Point_3;
  if (points.size() < 4) throw RuntimeError("a solid convex hull needs at least 4 points");
  std::vector<P3> pts;
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : points) {
    pts.emplace_back(p.x(), p.y(), p.z());
    c += p;
  }
  c /= static_cast<double>(points.size());
  double scale = 0;
  for (const Vec3& p : points) scale = std::max(scale, (p - c).norm());
  using Mesh = CGAL::Surface_mesh<P3>;
  Mesh mesh;
  CGAL::convex_hull_3(pts.begin(), pts.end(), mesh);
  if (mesh.number_of_faces() < 4) throw RuntimeError("the points are coplanar: no solid hull");
  std::vector<Vec3> mv;
  std::map<Mesh::Vertex_index, int> index;
  for (auto v : mesh.vertices()) {
    const P3& p = mesh.point(v);
    index[v] = static_cast<int>(mv.size());
    mv.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  }
  Vec3 inner = Vec3::Zero();  // the mean of the hull's vertices lies inside it
  for (const Vec3& p : mv) inner += p;
  inner /= static_cast<double>(mv.size());
  // Triangles grouped by their plane.
  struct Group {
    Vec3 n;
    double d;
    std::vector<int> verts;
  };
  std::vector<Group> groups;
  for (auto f : mesh.faces()) {
    int ids[3] = {0, 0, 0}, i = 0;
    for (auto vd : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (i >= 3) break;
      ids[i++] = index[vd];
    }
    Vec3 n = (mv[ids[1]] - mv[ids[0]]).cross(mv[ids[2]] - mv[ids[0]]);
    if (n.norm() <= 1e-14 * scale * scale) continue;  // sliver
    n.normalize();
    if (n.dot(mv[ids[0]] - inner) < 0) n = -n;
    const double d = n.dot(mv[ids[0]]);
    Group* g = nullptr;
    for (auto& h : groups)
      if (h.n.dot(n) > 1.0 - 1e-10 && std::abs(h.d - d) <= 1e-10 * scale) g = &h;
    if (!g) {
      groups.push_back({n, d, {}});
      g = &groups.back();
    }
    for (int k : ids)
      if (std::find(g->verts.begin(), g->verts.end(), k) == g->verts.end()) g->verts.push_back(k);
  }
  if (groups.size() < 4) throw RuntimeError("the convex hull has fewer than 4 distinct faces");
  // Each face's vertices ordered counter-clockwise about its outward normal; points on an edge of
  // the face (collinear with their neighbours) dropped.
  HullPolytope out;
  std::vector<int> used(mv.size(), -1);
  for (auto& g : groups) {
    Vec3 fc = Vec3::Zero();
    for (int k : g.verts) fc += mv[k];
    fc /= static_cast<double>(g.verts.size());
    const Vec3 e1 = (mv[g.verts[0]] - fc).normalized(), e2 = g.n.cross(e1);
    std::vector<std::pair<double, int>> ang;
    for (int k : g.verts) ang.emplace_back(std::atan2((mv[k] - fc).dot(e2), (mv[k] - fc).dot(e1)), k);
    std::sort(ang.begin(), ang.end());
    std::vector<int> loop;
    for (auto& a : ang) loop.push_back(a.second);
    std::vector<int> kept;
    const std::size_t m = loop.size();
    for (std::size_t i = 0; i < m; ++i) {
      const Vec3& p0 = mv[loop[(i + m - 1) % m]];
      const Vec3& p1 = mv[loop[i]];
      const Vec3& p2 = mv[loop[(i + 1) % m]];
      if ((p1 - p0).cross(p2 - p1).dot(g.n) > 1e-12 * scale * scale) kept.push_back(loop[i]);
    }
    if (kept.size() < 3) continue;
    std::vector<int> face;
    for (int k : kept) {
      if (used[k] < 0) {
        used[k] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mv[k]);
      }
      face.push_back(used[k]);
    }
    out.faces.push_back(face);
    out.normals.push_back(g.n);
  }
  if (out.faces.size() < 4) throw RuntimeError("the convex hull has fewer than 4 distinct faces");
  return out;
}

}  // namespace ss
