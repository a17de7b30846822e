#include "contact/pairs/hull_contact.h"

#include "contact/pairs/sphere_wall.h"

#include <ccd/ccd.h>

#include <algorithm>
#include <cmath>

namespace ss::pairs {

PosedHull posed_hull(const HullGeometry& g, const Vec3& x, const Mat3& R) {
  PosedHull h;
  h.g = &g;
  h.n = static_cast<int>(std::min<std::size_t>(g.vertices.size(), kMaxHullVertices));
  for (int i = 0; i < h.n; ++i) h.v[i] = x + R * g.vertices[static_cast<std::size_t>(i)];
  h.x = x;
  h.R = R;
  h.r = g.r;
  return h;
}

PosedHull posed_sphere(const Vec3& c, double r) {
  PosedHull h;
  h.n = 1;
  h.v[0] = c;
  h.x = c;
  h.r = r;
  return h;
}

namespace {

int argmax_dot(const PosedHull& h, const Vec3& d) {
  int best = 0;
  double bd = h.v[0].dot(d);
  for (int i = 1; i < h.n; ++i) {
    const double t = h.v[i].dot(d);
    if (t > bd) {
      bd = t;
      best = i;
    }
  }
  return best;
}

void ccd_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const PosedHull& h = *static_cast<const PosedHull*>(obj);
  const Vec3 d(dir->v[0], dir->v[1], dir->v[2]);
  const double nd = d.norm();
  const Vec3 p = h.v[argmax_dot(h, d)] + (nd > 0 ? h.r / nd : 0.0) * d;
  out->v[0] = p.x();
  out->v[1] = p.y();
  out->v[2] = p.z();
}

void ccd_center(const void* obj, ccd_vec3_t* out) {
  const PosedHull& h = *static_cast<const PosedHull*>(obj);
  out->v[0] = h.x.x();
  out->v[1] = h.x.y();
  out->v[2] = h.x.z();
}

/// Closest point of segment [p, q] to x.
Vec3 closest_on_segment(const Vec3& p, const Vec3& q, const Vec3& x) {
  const Vec3 d = q - p;
  const double dd = d.squaredNorm();
  const double t = dd > 0 ? std::clamp((x - p).dot(d) / dd, 0.0, 1.0) : 0.0;
  return p + t * d;
}

/// Closest points of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection 5.1.9).
void closest_segments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3& c1,
                      Vec3& c2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double eps = 1e-30;
  double s = 0, t = 0;
  if (a <= eps && e <= eps) {
  } else if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      // Parallel segments: any s; take the middle of the overlap of their projections.
      if (den > 1e-12 * a * e) {
        s = std::clamp((b * f - c * e) / den, 0.0, 1.0);
      } else {
        const double s0 = std::clamp(-c / a, 0.0, 1.0), s1 = std::clamp((b - c) / a, 0.0, 1.0);
        s = 0.5 * (s0 + s1);
      }
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  c1 = p1 + s * d1;
  c2 = p2 + t * d2;
}

/// A contact feature of a posed hull: kind 1 vertex, 2 edge, 3 face (idx: its vertex ids).
struct Feature {
  int kind = 0;
  int nv = 0;
  int idx[kMaxHullVertices];
  Vec3 fn = Vec3::Zero();  ///< face: outward normal, world
};

/// The feature of h facing direction u (unit): its vertices within `band` of the extreme one.
/// False when they form no vertex, edge or face of h (the caller then makes one contact at the
/// cores' closest points).
bool feature(const PosedHull& h, const Vec3& u, double band, Feature& f) {
  const double top = h.v[argmax_dot(h, u)].dot(u);
  int in[kMaxHullVertices], m = 0;
  for (int i = 0; i < h.n; ++i)
    if (h.v[i].dot(u) >= top - band) in[m++] = i;
  if (m == 1 || !h.g) {
    f.kind = 1;
    f.nv = 1;
    f.idx[0] = in[0];
    return true;
  }
  if (m == 2)
    for (const auto& e : h.g->edges)
      if ((e[0] == in[0] && e[1] == in[1]) || (e[0] == in[1] && e[1] == in[0])) {
        f.kind = 2;
        f.nv = 2;
        f.idx[0] = in[0];
        f.idx[1] = in[1];
        return true;
      }
  // The face best aligned with u that holds every vertex of the band.
  double best = -2;
  for (std::size_t k = 0; k < h.g->faces.size(); ++k) {
    const auto& loop = h.g->faces[k];
    bool all = true;
    for (int j = 0; j < m && all; ++j) all = std::find(loop.begin(), loop.end(), in[j]) != loop.end();
    if (!all) continue;
    const Vec3 nw = h.R * h.g->normals[k];
    const double al = nw.dot(u);
    if (al > best) {
      best = al;
      f.kind = 3;
      f.fn = nw;
      f.nv = static_cast<int>(std::min<std::size_t>(loop.size(), kMaxHullVertices));
      for (int j = 0; j < f.nv; ++j) f.idx[j] = loop[static_cast<std::size_t>(j)];
    }
  }
  return best > -2;
}

/// Closest point of the convex face f of h (its plane) to x.
Vec3 closest_on_face(const PosedHull& h, const Feature& f, const Vec3& x) {
  const Vec3& v0 = h.v[f.idx[0]];
  const Vec3 proj = x - (x - v0).dot(f.fn) * f.fn;
  bool inside = true;
  for (int i = 0; i < f.nv && inside; ++i) {
    const Vec3& a = h.v[f.idx[i]];
    const Vec3& b = h.v[f.idx[(i + 1) % f.nv]];
    inside = (b - a).cross(proj - a).dot(f.fn) >= 0;
  }
  if (inside) return proj;
  Vec3 best = v0;
  double bd = 1e300;
  for (int i = 0; i < f.nv; ++i) {
    const Vec3 c = closest_on_segment(h.v[f.idx[i]], h.v[f.idx[(i + 1) % f.nv]], x);
    const double d = (c - x).squaredNorm();
    if (d < bd) {
      bd = d;
      best = c;
    }
  }
  return best;
}

/// Face k of h as a feature.
Feature face_feature(const PosedHull& h, std::size_t k) {
  Feature f;
  const auto& loop = h.g->faces[k];
  f.kind = 3;
  f.fn = h.R * h.g->normals[k];
  f.nv = static_cast<int>(std::min<std::size_t>(loop.size(), kMaxHullVertices));
  for (int j = 0; j < f.nv; ++j) f.idx[j] = loop[static_cast<std::size_t>(j)];
  return f;
}

/// Closest points of one feature pair (FeaturePair in hull_contact.h).
void pair_points(const PosedHull& A, const PosedHull& B, const FeaturePair& fp, Vec3& pa, Vec3& pb) {
  if (fp.kind == 0) {
    pa = A.v[fp.i];
    pb = B.g ? closest_on_face(B, face_feature(B, static_cast<std::size_t>(fp.j)), pa) : B.v[0];
  } else if (fp.kind == 1) {
    pb = B.v[fp.j];
    pa = closest_on_face(A, face_feature(A, static_cast<std::size_t>(fp.i)), pb);
  } else {
    const auto& ea = A.g->edges[static_cast<std::size_t>(fp.i)];
    const auto& eb = B.g->edges[static_cast<std::size_t>(fp.j)];
    closest_segments(A.v[ea[0]], A.v[ea[1]], B.v[eb[0]], B.v[eb[1]], pa, pb);
  }
}

/// Closest points of the two cores (separate), over every vertex-face and edge-edge pair; the
/// winning pair in *fp.
void core_closest(const PosedHull& A, const PosedHull& B, Vec3& pa, Vec3& pb, FeaturePair* fp) {
  double best = 1e300;
  FeaturePair win;
  auto consider = [&](const Vec3& x, const Vec3& y, int kind, int i, int j) {
    const double d = (x - y).squaredNorm();
    if (d < best) {
      best = d;
      pa = x;
      pb = y;
      win = {kind, i, j};
    }
  };
  if (!A.g && !B.g) {
    consider(A.v[0], B.v[0], 0, 0, 0);
    if (fp) *fp = win;
    return;
  }
  // A vertex behind a face's plane is left out for that face: the closest point of a convex body
  // to an outside point lies on a face that the point is in front of.
  if (B.g)
    for (std::size_t k = 0; k < B.g->faces.size(); ++k) {
      const Feature f = face_feature(B, k);
      for (int i = 0; i < A.n; ++i)
        if ((A.v[i] - B.v[f.idx[0]]).dot(f.fn) > 0)
          consider(A.v[i], closest_on_face(B, f, A.v[i]), 0, i, static_cast<int>(k));
    }
  if (A.g)
    for (std::size_t k = 0; k < A.g->faces.size(); ++k) {
      const Feature f = face_feature(A, k);
      for (int i = 0; i < B.n; ++i)
        if ((B.v[i] - A.v[f.idx[0]]).dot(f.fn) > 0)
          consider(closest_on_face(A, f, B.v[i]), B.v[i], 1, static_cast<int>(k), i);
    }
  // Edge pairs whose bounding spheres are farther apart than the best pair so far cannot win.
  if (A.g && B.g) {
    const double bd = std::sqrt(best);
    for (std::size_t i = 0; i < A.g->edges.size(); ++i) {
      const auto& ea = A.g->edges[i];
      const Vec3 ma = 0.5 * (A.v[ea[0]] + A.v[ea[1]]);
      const double ha = A.g->edge_half_length[i];
      for (std::size_t j = 0; j < B.g->edges.size(); ++j) {
        const auto& eb = B.g->edges[j];
        const double reach = bd + ha + B.g->edge_half_length[j];
        if ((ma - 0.5 * (B.v[eb[0]] + B.v[eb[1]])).squaredNorm() >= reach * reach) continue;
        Vec3 x, y;
        closest_segments(A.v[ea[0]], A.v[ea[1]], B.v[eb[0]], B.v[eb[1]], x, y);
        consider(x, y, 2, static_cast<int>(i), static_cast<int>(j));
      }
    }
  }
  if (fp) *fp = win;
}

/// True when pa, pb (points of the two cores) are their closest points: the planes through them
/// normal to pa - pb support both cores (every vertex of A on pa's side, of B on pb's side), so
/// the cores are at least |pa - pb| apart. tol: length allowed across each plane.
bool certified(const PosedHull& A, const PosedHull& B, const Vec3& pa, const Vec3& pb, double tol) {
  const Vec3 d = pa - pb;
  const double len = d.norm();
  if (!(len > 0)) return false;
  const double ta = pa.dot(d) - tol * len, tb = pb.dot(d) + tol * len;
  for (int i = 0; i < A.n; ++i)
    if (A.v[i].dot(d) < ta) return false;
  for (int i = 0; i < B.n; ++i)
    if (B.v[i].dot(d) > tb) return false;
  return true;
}

/// Twice the area of triangle a b c.
double area2(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a).norm(); }

/// The manifold: `inc` (edge or face of body I) clipped against the side planes of the
/// reference face `ref` of body F. ref_is_b: the reference face belongs to B. Returns the number
/// of contacts written.
int manifold(const PosedHull& F, const Feature& ref, const PosedHull& I, const Feature& inc,
             bool ref_is_b, double rA, double rB, double r_eff, HullContacts& out) {
  // Incident polygon (or segment), clipped plane by plane (Sutherland-Hodgman).
  constexpr int kMaxPts = 2 * kMaxHullVertices + 8;
  Vec3 poly[kMaxPts], next[kMaxPts];
  int np = inc.nv;
  for (int i = 0; i < np; ++i) poly[i] = I.v[inc.idx[i]];
  const bool segment = inc.kind == 2;
  const Vec3 nr = ref.fn;  // outward normal of the reference face
  for (int e = 0; e < ref.nv && np > 0; ++e) {
    const Vec3& a = F.v[ref.idx[e]];
    const Vec3& b = F.v[ref.idx[(e + 1) % ref.nv]];
    const Vec3 side = nr.cross(b - a);  // inward: the loop is counter-clockwise about nr
    auto inside = [&](const Vec3& p) { return side.dot(p - a); };
    int m = 0;
    const int edges = segment ? 1 : np;
    for (int i = 0; i < edges; ++i) {
      const Vec3& p = poly[i];
      const Vec3& q = poly[(i + 1) % np];
      const double dp = inside(p), dq = inside(q);
      if (segment) {
        if (dp >= 0 && dq >= 0) {
          next[m++] = p;
          next[m++] = q;
        } else if (dp >= 0 || dq >= 0) {
          const Vec3 x = p + (dp / (dp - dq)) * (q - p);
          next[m++] = dp >= 0 ? p : x;
          next[m++] = dp >= 0 ? x : q;
        }
        continue;
      }
      if (dp >= 0) next[m++] = p;
      if ((dp >= 0) != (dq >= 0) && m < kMaxPts) next[m++] = p + (dp / (dp - dq)) * (q - p);
    }
    np = std::min(m, kMaxPts);
    std::copy(next, next + np, poly);
  }
  // Depth of each clipped point below the reference face, and its contact.
  const Vec3 n = ref_is_b ? nr : Vec3(-nr);  // from B to A
  const Vec3& r0 = F.v[ref.idx[0]];
  ContactGeom c[kMaxPts];
  int nc = 0;
  for (int i = 0; i < np; ++i) {
    const double s = (poly[i] - r0).dot(nr);  // gap between the cores at this point
    const double d = rA + rB - s;
    if (!(d > 0)) continue;
    const Vec3 on_ref = poly[i] - s * nr;
    const Vec3 pa = ref_is_b ? poly[i] : on_ref, pb = ref_is_b ? on_ref : poly[i];
    ContactGeom& g = c[nc++];
    g.normal = n;
    g.overlap = d;
    g.point = 0.5 * (pa + pb) + 0.5 * (rB - rA) * n;
    g.r_eff = r_eff;
  }
  if (nc == 0) return 0;
  // At most kHullSlots: the deepest, the farthest from it, then the largest triangle, then the
  // point that adds the most area.
  int pick[kHullSlots], k = 0;
  bool used[kMaxPts] = {};
  auto take = [&](int i) {
    pick[k++] = i;
    used[i] = true;
  };
  int deepest = 0;
  for (int i = 1; i < nc; ++i)
    if (c[i].overlap > c[deepest].overlap) deepest = i;
  take(deepest);
  const double tiny = 1e-12 * (rA + rB);
  if (nc > 1) {
    int far = -1;
    double fd = tiny * tiny;
    for (int i = 0; i < nc; ++i)
      if (!used[i] && (c[i].point - c[pick[0]].point).squaredNorm() > fd) {
        fd = (c[i].point - c[pick[0]].point).squaredNorm();
        far = i;
      }
    if (far >= 0) take(far);
  }
  while (k >= 2 && k < kHullSlots) {
    int bi = -1;
    double ba = tiny * tiny;
    for (int i = 0; i < nc; ++i) {
      if (used[i]) continue;
      double a = 0;
      for (int j = 0; j < k; ++j) a += area2(c[pick[j]].point, c[pick[(j + 1) % k]].point, c[i].point);
      if (k >= 3) a -= area2(c[pick[0]].point, c[pick[1]].point, c[pick[2]].point);
      if (a > ba) {
        ba = a;
        bi = i;
      }
    }
    if (bi < 0) break;
    take(bi);
  }
  for (int j = 0; j < k; ++j) out.c[j] = c[pick[j]];
  out.n = k;
  return k;
}

}  // namespace

bool hull_hull(const PosedHull& A, const PosedHull& B, HullContacts& out, HullStats& st,
               FeaturePair* warm) {
  out.n = 0;
  ++st.tests;
  const double scale = A.r + B.r;
  const double r_eff = A.r * B.r / (A.r + B.r);
  // A separating axis along the line of centres: the support functions prove most pairs of a
  // pile apart without more work.
  auto separates = [&](const Vec3& u) {  // u from B towards A, any length
    return (A.v[argmax_dot(A, -u)].dot(u) - B.v[argmax_dot(B, u)].dot(u)) >= (A.r + B.r) * u.norm();
  };
  if (separates(A.x - B.x)) return false;
  // The cores' closest points: exact separation while the cores are apart, i.e. for any overlap
  // below r_A + r_B. First the feature pair that held them at the previous step, if the support
  // planes certify it; else every vertex-face and edge-edge pair.
  Vec3 pa0 = A.x, pb0 = B.x;
  bool have = false;
  if (warm && warm->kind >= 0) {
    pair_points(A, B, *warm, pa0, pb0);
    have = certified(A, B, pa0, pb0, 1e-10 * scale);
    st.warm_hits += have;
  }
  if (!have) {
    FeaturePair fp;
    core_closest(A, B, pa0, pb0, &fp);
    if (warm) *warm = fp;
  }
  const Vec3 dv0 = pa0 - pb0;
  const double dist0 = dv0.norm();
  if (dist0 >= scale) return false;
  if (!(dist0 > 1e-9 * scale)) {
    // The cores touch or intersect (an overlap beyond the rounding): libccd's MPR on the rounded
    // support functions gives depth, direction and point.
    ++st.mpr_fallbacks;
    ccd_t ccd;
    CCD_INIT(&ccd);
    ccd.support1 = &ccd_support;
    ccd.support2 = &ccd_support;
    ccd.center1 = &ccd_center;
    ccd.center2 = &ccd_center;
    ccd.max_iterations = 100;
    ccd.mpr_tolerance = 1e-10 * scale;
    ccd_real_t depth = 0;
    ccd_vec3_t dir, pos;
    if (ccdMPRPenetration(&A, &B, &ccd, &depth, &dir, &pos) != 0) return false;
    // dir: the way B moves out of A; n from B to A is its opposite.
    Vec3 n(-dir.v[0], -dir.v[1], -dir.v[2]);
    if (!(n.norm() > 0) || !(depth > 0)) return false;
    ContactGeom& g = out.c[0];
    g.normal = n.normalized();
    g.overlap = depth;
    g.point = Vec3(pos.v[0], pos.v[1], pos.v[2]);
    g.r_eff = r_eff;
    out.n = 1;
    return true;
  }
  const Vec3 n0 = dv0 / dist0;
  const double d0 = scale - dist0;
  const double band = d0 + 1e-9 * scale;
  Feature fa, fb;
  const bool ok = feature(A, -n0, band, fa) && feature(B, n0, band, fb);
  auto single = [&](const Vec3& pa, const Vec3& pb) {
    ContactGeom& g = out.c[0];
    g.normal = n0;
    g.overlap = d0;
    g.point = 0.5 * (pa + pb) + 0.5 * (B.r - A.r) * n0;
    g.r_eff = r_eff;
    out.n = 1;
    return true;
  };
  if (!ok) {
    ++st.several_features;
    return single(pa0, pb0);
  }
  if (fa.kind >= 2 && fb.kind >= 2 && (fa.kind == 3 || fb.kind == 3)) {
    // Edge or face on a face: the face better aligned with n0 is the reference.
    const bool ref_b = fb.kind == 3 && (fa.kind != 3 || fb.fn.dot(n0) >= -fa.fn.dot(n0));
    const int k = ref_b ? manifold(B, fb, A, fa, true, A.r, B.r, r_eff, out)
                        : manifold(A, fa, B, fb, false, A.r, B.r, r_eff, out);
    if (k > 0) {
      ++st.manifolds;
      return true;
    }
  }
  // Vertex or edge against vertex, edge or face: the cores' closest points.
  return single(pa0, pb0);
}

namespace {

/// A rim of a wall: a segment (panel edge) or a circle (disk rim, cylinder end).
struct Rim {
  bool circle = false;
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  ///< segment ends; circle: a = centre, b = unit normal
  double R = 0;
};

int wall_rims(const Wall& w, Rim* rims) {
  switch (w.kind) {
    case kWallPanel: {
      const Vec3 U = w.half_u * w.u, V = w.half_v * w.v;
      const Vec3 c[4] = {w.origin - U - V, w.origin + U - V, w.origin + U + V, w.origin - U + V};
      for (int k = 0; k < 4; ++k) rims[k] = {false, c[k], c[(k + 1) % 4], 0};
      return 4;
    }
    case kWallDisk: rims[0] = {true, w.origin, w.normal, w.radius}; return 1;
    case kWallCylinder:
      rims[0] = {true, w.origin + w.axial_min * w.normal, w.normal, w.radius};
      rims[1] = {true, w.origin + w.axial_max * w.normal, w.normal, w.radius};
      return 2;
    default: return 0;
  }
}

/// Whether the wall point nearest to c lies on the wall's rim (a vertex sphere meeting an edge).
bool nearest_on_rim(const Wall& w, const Vec3& c) {
  const Vec3 rel = c - w.origin;
  switch (w.kind) {
    case kWallPanel: return std::abs(rel.dot(w.u)) >= w.half_u || std::abs(rel.dot(w.v)) >= w.half_v;
    case kWallDisk: return (rel - rel.dot(w.normal) * w.normal).norm() >= w.radius;
    case kWallCylinder: {
      const double s = rel.dot(w.normal);
      return s <= w.axial_min || s >= w.axial_max;
    }
    default: return false;
  }
}

/// Closest points of segment [p0, p1] (parameter *t) and a rim.
void closest_to_rim(const Vec3& p0, const Vec3& p1, const Rim& rim, double* t, Vec3& pe, Vec3& pr) {
  if (!rim.circle) {
    closest_segments(p0, p1, rim.a, rim.b, pe, pr);
    const Vec3 d = p1 - p0;
    *t = d.squaredNorm() > 0 ? (pe - p0).dot(d) / d.squaredNorm() : 0.0;
    return;
  }
  auto on_circle = [&](const Vec3& p) {
    const Vec3 q = p - rim.a;
    Vec3 radial = q - q.dot(rim.b) * rim.b;
    const double rho = radial.norm();
    radial = rho > 0 ? Vec3(radial / rho) : Vec3(rim.b.unitOrthogonal());
    return Vec3(rim.a + rim.R * radial);
  };
  auto d2 = [&](double u) {
    const Vec3 p = p0 + u * (p1 - p0);
    return (p - on_circle(p)).squaredNorm();
  };
  // Coarse samples, then golden-section search about the best (the distance to a circle along a
  // segment much shorter than the circle has one minimum there).
  constexpr int kS = 16;
  int best = 0;
  for (int i = 1; i <= kS; ++i)
    if (d2(static_cast<double>(i) / kS) < d2(static_cast<double>(best) / kS)) best = i;
  double lo = std::max(0.0, (best - 1.0) / kS), hi = std::min(1.0, (best + 1.0) / kS);
  const double g = 0.6180339887498949;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = d2(x1), f2 = d2(x2);
  for (int it = 0; it < 60; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = d2(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = d2(x2);
    }
  }
  *t = 0.5 * (lo + hi);
  pe = p0 + *t * (p1 - p0);
  pr = on_circle(pe);
}

/// The wall's point of a wall contact (its point is the middle of the overlap, the wall's surface
/// half the overlap along the normal from it, as the sphere-wall kernels place it).
Vec3 wall_point_of(const ContactGeom& g) { return g.point + g.normal * (0.5 * g.overlap); }

/// Whether p lies strictly inside the prism over face f of A's core (its Voronoi region when p
/// is outside the face's plane).
bool over_face(const PosedHull& A, std::size_t f, const Vec3& n, const Vec3& p) {
  const auto& loop = A.g->faces[f];
  const std::size_t k = loop.size();
  const Vec3& v0 = A.v[loop[0]];
  const double orient = (A.v[loop[1]] - v0).cross(A.v[loop[2]] - v0).dot(n) > 0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < k; ++i) {
    const Vec3& a = A.v[loop[i]];
    const Vec3& b = A.v[loop[(i + 1) % k]];
    const Vec3 e = b - a;
    if (!(orient * e.cross(p - a).dot(n) > 1e-12 * e.squaredNorm())) return false;
  }
  return true;
}

/// A panel's corner pressing into a hull face between its vertices and edges, where neither the
/// vertex spheres nor the edges' cylinders reach it (a corner under a face; a face lying on a
/// panel smaller than itself, a post). Over a panel the height above a face's plane is linear, so
/// the panel's point nearest a face is a corner (or an edge, which the edge-rim contacts meet). A
/// corner gives a contact along the face normal when it lies over the face (in its Voronoi
/// region) within r of the core; for a face lying on a panel the corners under it are, with the
/// face's vertices over the panel and the edges crossing the rim, the corners of the overlap, as
/// in the hull-hull manifold. The contact stands for the contacts of the same corner through that
/// face's own vertices and edges (their wall point is the corner), which are dropped: as the corner
/// moves from the face onto an edge or a vertex, one contact hands over to the other with the same
/// overlap.
///
/// Not done for a circle (a disk's rim, a cylinder's end): its point nearest the face moves along
/// the rim as the face turns, and a single point there would double the rim contacts of the
/// face's edges as it enters the face, a jump in the force; a circle's rim under a face's interior
/// is met where it crosses the face's edges.
int rim_into_faces(const PosedHull& A, const Rim* rims, int nr, ContactGeom* c, int* vert,
                   int* edge_of, bool* rim, bool* superseded, int nc, int capacity, HullStats& st) {
  const Vec3 reach_c = A.x;
  const double reach = A.g->bound_radius;  // max |vertex| + r
  for (int k = 0; k < nr; ++k) {
    if (rims[k].circle) continue;
    const Vec3 q = rims[k].a;  // each corner once: the segments run a -> b around the panel
    if ((q - reach_c).squaredNorm() >= reach * reach) continue;
    for (std::size_t f = 0; f < A.g->faces.size(); ++f) {
      const Vec3 n = A.R * A.g->normals[f];
      const auto& loop = A.g->faces[f];
      const double h = (q - A.v[loop[0]]).dot(n);
      if (!(h > 1e-14 * A.r && h < A.r)) continue;
      if (!over_face(A, f, n, q)) continue;
      if (nc >= capacity) {  // not reached by a hull of kMaxHullVertices; counted if it were
        ++st.dropped;
        break;
      }
      auto in_face = [&](int v) { return std::find(loop.begin(), loop.end(), v) != loop.end(); };
      for (int j = 0; j < nc; ++j) {
        if (!rim[j]) continue;
        const bool of_face = vert[j] >= 0 ? in_face(vert[j])
                                          : edge_of[j] >= 0 && in_face(A.g->edges[edge_of[j]][0]) &&
                                                in_face(A.g->edges[edge_of[j]][1]);
        if (of_face && (wall_point_of(c[j]) - q).norm() <= 1e-9 * A.r) superseded[j] = true;
      }
      ContactGeom& g = c[nc];
      g.normal = -n;  // from the wall into the hull
      g.overlap = A.r - h;
      g.point = q - g.normal * (0.5 * g.overlap);
      g.r_eff = A.r;
      vert[nc] = edge_of[nc] = -1;
      rim[nc] = true;
      ++nc;
      ++st.rim_faces;
      break;  // a corner outside the core lies over one face at most
    }
  }
  return nc;
}

}  // namespace

bool hull_wall(const PosedHull& A, const Wall& w, HullContacts& out, HullStats& st) {
  out.n = 0;
  ++st.tests;
  constexpr int kPerVertex = 4;  // a vertex sphere in a mesh's corner meets several faces
  // Vertex spheres, edge-rim contacts, and a panel's corners in faces (one face each).
  constexpr int kMax = kMaxHullVertices * kPerVertex + 2 * kMaxHullVertices + 4;
  ContactGeom c[kMax];
  int vert[kMax];  // the vertex of each vertex-sphere contact (-1: an edge's rim contact)
  int edge_of[kMax];  // the edge of each edge-rim contact (-1: a vertex sphere's)
  bool rim[kMax];  // a vertex sphere's contact at the wall's rim
  int nc = 0;
  for (int i = 0; i < A.n; ++i) {
    const int n0 = nc;
    switch (w.kind) {
      case kWallPanel: nc += sphere_panel(A.v[i], A.r, w, c[nc]); break;
      case kWallDisk: nc += sphere_disk(A.v[i], A.r, w, c[nc]); break;
      case kWallCylinder: nc += sphere_cylinder(A.v[i], A.r, w, c[nc]); break;
      case kWallMesh: {
        const int k = mesh_sphere_contacts(*w.mesh, A.v[i] - w.origin, A.r, &c[nc], kPerVertex);
        for (int j = nc; j < nc + k; ++j) c[j].point += w.origin;
        nc += k;
        break;
      }
      default: break;
    }
    for (int j = n0; j < nc; ++j) {
      vert[j] = i;
      edge_of[j] = -1;
      rim[j] = w.kind != kWallMesh && nearest_on_rim(w, A.v[i]);
    }
  }
  // An edge crossing a rim between its vertices: the rim sinks into the edge's cylinder where
  // neither end sphere reaches it. The contact is at the closest points of edge and rim when that
  // point lies inside the edge and the rim is the wall's nearest part there; it stands for the
  // rim contacts of the edge's own end spheres, which are dropped.
  Rim rims[4];
  const int nr = A.g ? wall_rims(w, rims) : 0;
  bool superseded[kMax] = {};
  for (int k = 0; k < nr; ++k)
    for (std::size_t ei = 0; ei < A.g->edges.size(); ++ei) {
      const auto& e = A.g->edges[ei];
      // Out of reach: the edge's middle farther from the rim than half the edge plus r (the
      // search along the edge is done only for edges that may touch).
      const Vec3 mid = 0.5 * (A.v[e[0]] + A.v[e[1]]);
      const double reach = A.g->edge_half_length[ei] + A.r;
      if (rims[k].circle) {
        const Vec3 q = mid - rims[k].a;
        const double h = q.dot(rims[k].b), rho = (q - h * rims[k].b).norm();
        if ((rho - rims[k].R) * (rho - rims[k].R) + h * h >= reach * reach) continue;
      } else if ((mid - closest_on_segment(rims[k].a, rims[k].b, mid)).squaredNorm() >= reach * reach) {
        continue;
      }
      double t = 0;
      Vec3 pe, pr;
      closest_to_rim(A.v[e[0]], A.v[e[1]], rims[k], &t, pe, pr);
      if (!(t > 1e-9 && t < 1 - 1e-9)) continue;
      const Vec3 d = pe - pr;
      const double dist = d.norm();
      if (!(dist < A.r) || !(dist > 1e-14 * A.r)) continue;
      // The face is nearer (the search along a circle finds its point to about 1e-8 of the edge).
      if ((wall_closest_point(w, pe) - pr).norm() > 1e-6 * A.r) continue;
      // A panel's corner ends two of its rims: the edge meets it once.
      bool seen = false;
      for (int j = 0; j < nc && !seen; ++j)
        seen = edge_of[j] == static_cast<int>(ei) &&
               (wall_point_of(c[j]) - pr).norm() <= 1e-9 * A.r;
      if (seen) continue;
      if (nc >= kMax) {  // not reached by a hull of kMaxHullVertices; counted if it were
        ++st.dropped;
        continue;
      }
      ContactGeom& g = c[nc];
      g.normal = d / dist;
      g.overlap = A.r - dist;
      g.point = pr - g.normal * (0.5 * g.overlap);
      g.r_eff = A.r;
      vert[nc] = -1;
      edge_of[nc] = static_cast<int>(ei);
      rim[nc] = true;
      ++nc;
      ++st.rim_edges;
      for (int j = 0; j < nc - 1; ++j)
        if (rim[j] && (vert[j] == e[0] || vert[j] == e[1])) superseded[j] = true;
    }
  if (A.g && nr > 0) nc = rim_into_faces(A, rims, nr, c, vert, edge_of, rim, superseded, nc, kMax, st);
  int m = 0;
  for (int j = 0; j < nc; ++j)
    if (!superseded[j]) c[m++] = c[j];
  nc = m;
  if (nc == 0) return false;
  if (nc > kHullSlots) {  // keep the deepest (a general hull with many corners on one wall)
    std::stable_sort(c, c + nc, [](const ContactGeom& x, const ContactGeom& y) {
      return x.overlap > y.overlap;
    });
    st.dropped += static_cast<std::uint64_t>(nc - kHullSlots);
    nc = kHullSlots;
  }
  for (int i = 0; i < nc; ++i) out.c[i] = c[i];
  out.n = nc;
  return true;
}

}  // namespace ss::pairs
