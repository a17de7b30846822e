#include "shapes/hull/hull_mass.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace ss {

namespace {

struct Moments {
  double v = 0;
  Vec3 m1 = Vec3::Zero();
  Mat3 m2 = Mat3::Zero();
  void add(const Moments& o) {
    v += o.v;
    m1 += o.m1;
    m2 += o.m2;
  }
};

/// Tetrahedron a b c d: V, int x, int x x^T.
Moments tetra(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  Moments m;
  m.v = std::abs((b - a).dot((c - a).cross(d - a))) / 6.0;
  const Vec3 s = a + b + c + d;
  m.m1 = m.v * s / 4.0;
  m.m2 = m.v / 20.0 *
         (a * a.transpose() + b * b.transpose() + c * c.transpose() + d * d.transpose() +
          s * s.transpose());
  return m;
}

// Gauss-Legendre on [0, 1], kGL points (nodes by Newton on P_n, computed once).
constexpr int kGL = 12;
struct GaussLegendre {
  double x[kGL], w[kGL];
  GaussLegendre() {
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < kGL; ++i) {
      double z = std::cos(pi * (i + 0.75) / (kGL + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = z;
        for (int k = 2; k <= kGL; ++k) {
          const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = kGL * (z * p1 - p0) / (z * z - 1);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = 0.5 * (1 - z);
      w[i] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
    }
  }
};
const GaussLegendre& gauss() {
  static const GaussLegendre g;
  return g;
}

/// Moments of the spherical triangle whose flat (gnomonic) triangle is p0 p1 p2.
void flat_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2, double& om, Vec3& m1, Mat3& m2) {
  const Vec3 e1 = p1 - p0, e2 = p2 - p0;
  const Vec3 cr = e1.cross(e2);
  const double area2 = cr.norm();
  if (!(area2 > 0)) return;
  const double h = std::abs(p0.dot(cr / area2));  // distance of the plane from the origin
  const GaussLegendre& gl = gauss();
  for (int i = 0; i < kGL; ++i)
    for (int j = 0; j < kGL; ++j) {
      // Square (x, y) -> triangle u = x, v = y (1 - x), Jacobian (1 - x).
      const double x = gl.x[i], y = gl.x[j];
      const Vec3 p = p0 + x * e1 + y * (1 - x) * e2;
      const double pn = p.norm();
      const double w = gl.w[i] * gl.w[j] * (1 - x) * area2 * h / (pn * pn * pn);
      const Vec3 u = p / pn;
      om += w;
      m1 += w * u;
      m2 += w * u * u.transpose();
    }
}

}  // namespace

void spherical_triangle_moments(const Vec3& a, const Vec3& b, const Vec3& c, double* omega,
                                Vec3* m1, Mat3* m2) {
  double om = 0;
  Vec3 s1 = Vec3::Zero();
  Mat3 s2 = Mat3::Zero();
  // The flat triangle a b c split four ways, twice (16 triangles): the gnomonic integrand
  // h / |p|^3 is analytic but varies strongly over a large triangle.
  std::vector<std::array<Vec3, 3>> tris = {{a, b, c}};
  for (int level = 0; level < 3; ++level) {
    std::vector<std::array<Vec3, 3>> next;
    for (const auto& t : tris) {
      const Vec3 ab = 0.5 * (t[0] + t[1]), bc = 0.5 * (t[1] + t[2]), ca = 0.5 * (t[2] + t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    tris.swap(next);
  }
  for (const auto& t : tris) flat_triangle(t[0], t[1], t[2], om, s1, s2);
  if (omega) *omega = om;
  if (m1) *m1 = s1;
  if (m2) *m2 = s2;
}

std::vector<PolytopeEdge> polytope_edges(const HullPolytope& p) {
  std::map<std::pair<int, int>, std::vector<int>> adj;
  for (std::size_t f = 0; f < p.faces.size(); ++f) {
    const auto& loop = p.faces[f];
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const int a = loop[i], b = loop[(i + 1) % loop.size()];
      adj[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(f));
    }
  }
  std::vector<PolytopeEdge> out;
  for (const auto& [k, fs] : adj) {
    if (fs.size() != 2)
      throw RuntimeError("the hull's edge (" + std::to_string(k.first) + ", " +
                         std::to_string(k.second) + ") has " + std::to_string(fs.size()) +
                         " faces, not 2: the polytope is not closed");
    out.push_back({{k.first, k.second}, {fs[0], fs[1]}});
  }
  return out;
}

HullMass hull_mass(const HullPolytope& p, double r) {
  if (!(r >= 0)) throw RuntimeError("the rounding radius must be >= 0");
  HullMass out;
  Vec3 inner = Vec3::Zero();
  for (const Vec3& v : p.vertices) inner += v;
  inner /= static_cast<double>(p.vertices.size());
  Moments total;
  // The polytope and the face prisms.
  for (std::size_t f = 0; f < p.faces.size(); ++f) {
    const auto& loop = p.faces[f];
    const Vec3 n = p.normals[f] * r;
    for (std::size_t i = 1; i + 1 < loop.size(); ++i) {
      const Vec3 &a = p.vertices[loop[0]], &b = p.vertices[loop[i]], &c = p.vertices[loop[i + 1]];
      const Moments core = tetra(inner, a, b, c);
      out.core_volume += core.v;
      out.core_area += 0.5 * (b - a).cross(c - a).norm();
      total.add(core);
      if (r > 0) {  // prism a b c -> a' b' c', three tetrahedra
        const Vec3 a2 = a + n, b2 = b + n, c2 = c + n;
        total.add(tetra(a, b, c, a2));
        total.add(tetra(b, c, a2, b2));
        total.add(tetra(c, a2, b2, c2));
      }
    }
  }
  const double pi = 3.14159265358979323846;
  // Edge wedges: x = p + s t + rho (cos phi e1 + sin phi e2), s in [0, l], rho in [0, r],
  // phi in [0, theta], Jacobian rho.
  for (const PolytopeEdge& e : polytope_edges(p)) {
    const Vec3 p0 = p.vertices[e.v[0]], p1 = p.vertices[e.v[1]];
    const double l = (p1 - p0).norm();
    const Vec3 t = (p1 - p0) / l;
    const Vec3 n1 = p.normals[e.f[0]], n2 = p.normals[e.f[1]];
    const double c = std::clamp(n1.dot(n2), -1.0, 1.0), theta = std::acos(c);
    out.mean_curvature += 0.5 * l * theta;
    if (!(r > 0) || !(theta > 0)) continue;
    const Vec3 e1 = n1;
    Vec3 e2 = n2 - c * n1;
    e2 /= e2.norm();
    const double s = std::sin(theta);
    const Vec3 W1 = s * e1 + (1 - c) * e2;
    const Mat3 W2 = (theta / 2 + std::sin(2 * theta) / 4) * e1 * e1.transpose() +
                    (theta / 2 - std::sin(2 * theta) / 4) * e2 * e2.transpose() +
                    (s * s / 2) * (e1 * e2.transpose() + e2 * e1.transpose());
    Moments m;
    const double r2 = r * r, r3 = r2 * r, r4 = r3 * r;
    m.v = l * theta * r2 / 2;
    const Vec3 ax1 = l * p0 + l * l / 2 * t;  // int_0^l (p0 + s t) ds
    m.m1 = theta * r2 / 2 * ax1 + l * r3 / 3 * W1;
    const Mat3 yy = l * p0 * p0.transpose() + l * l / 2 * (p0 * t.transpose() + t * p0.transpose()) +
                    l * l * l / 3 * t * t.transpose();
    const Mat3 yz = ax1 * (r3 / 3 * W1).transpose();
    m.m2 = theta * r2 / 2 * yy + yz + yz.transpose() + l * r4 / 4 * W2;
    total.add(m);
  }
  // Vertex sectors: the faces around each vertex give its normal cone, a convex spherical
  // polygon, cut into triangles about the mean normal.
  for (std::size_t vi = 0; vi < p.vertices.size(); ++vi) {
    std::vector<Vec3> ns;
    for (std::size_t f = 0; f < p.faces.size(); ++f)
      if (std::find(p.faces[f].begin(), p.faces[f].end(), static_cast<int>(vi)) != p.faces[f].end())
        ns.push_back(p.normals[f]);
    if (ns.size() < 3) throw RuntimeError("a hull vertex lies on fewer than 3 faces");
    Vec3 axis = Vec3::Zero();
    for (const Vec3& n : ns) axis += n;
    axis.normalize();
    const Vec3 u1 = (ns[0] - ns[0].dot(axis) * axis).normalized(), u2 = axis.cross(u1);
    std::sort(ns.begin(), ns.end(), [&](const Vec3& a, const Vec3& b) {
      return std::atan2(a.dot(u2), a.dot(u1)) < std::atan2(b.dot(u2), b.dot(u1));
    });
    double om = 0;
    Vec3 w1 = Vec3::Zero();
    Mat3 w2 = Mat3::Zero();
    for (std::size_t i = 0; i < ns.size(); ++i) {
      double o;
      Vec3 a1;
      Mat3 a2;
      spherical_triangle_moments(axis, ns[i], ns[(i + 1) % ns.size()], &o, &a1, &a2);
      om += o;
      w1 += a1;
      w2 += a2;
    }
    out.vertex_solid_angle += om;
    const Vec3 v = p.vertices[vi];
    Moments m;
    const double r3 = r * r * r, r4 = r3 * r, r5 = r4 * r;
    m.v = r3 / 3 * om;
    m.m1 = m.v * v + r4 / 4 * w1;
    m.m2 = m.v * v * v.transpose() + r4 / 4 * (v * w1.transpose() + w1 * v.transpose()) + r5 / 5 * w2;
    total.add(m);
  }
  out.steiner_volume = out.core_volume + out.core_area * r + out.mean_curvature * r * r +
                       4.0 / 3.0 * pi * r * r * r;
  out.solid.volume = total.v;
  out.solid.centroid = total.m1 / total.v;
  const Mat3 S = total.m2 - total.v * out.solid.centroid * out.solid.centroid.transpose();
  out.solid.inertia = S.trace() * Mat3::Identity() - S;
  return out;
}

}  // namespace ss
