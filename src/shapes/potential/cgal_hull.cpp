#include "shapes/potential/cgal_hull.h"

#include "core/error.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <cmath>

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

}  // namespace ss
