#include "shapes/potential/potential_shape.h"

#include "core/error.h"
#include "shapes/potential/cgal_hull.h"
#include "shapes/potential/potential_mass.h"
#include "shapes/reference_particle.h"

#include <Eigen/LU>

#include <cmath>
#include <sstream>

namespace ss {

PotentialSpec rounded_hull_spec(const std::vector<Vec3>& points, double sphere_radius, double r,
                                Vec3* centroid) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : points) c += p;
  c /= static_cast<double>(points.size());
  std::vector<Vec3> rel;
  for (const Vec3& p : points) rel.push_back(p - c);
  PotentialSpec s;
  s.r = r;
  for (const HullPlane& h : convex_hull_planes(rel)) {
    s.normals.push_back(h.normal);
    // Flat face of the potential particle at n . x = d + r = face distance + sphere radius.
    s.offsets.push_back(h.offset + sphere_radius - r);
  }
  if (centroid) *centroid = c;
  return s;
}

void fit_sphere_blend(PotentialSpec& s, const std::vector<Vec3>& points, double sphere_radius) {
  double rs = 0;
  for (double d : s.offsets) rs += d + s.r;
  s.R = rs / static_cast<double>(s.offsets.size());
  // Tip of the farthest sphere along the direction of its centre.
  Vec3 far = points.front();
  for (const Vec3& p : points)
    if (p.norm() > far.norm()) far = p;
  const Vec3 x = far.normalized() * (far.norm() + sphere_radius);
  double sum = 0;
  for (std::size_t i = 0; i < s.normals.size(); ++i) {
    const double a = s.normals[i].dot(x) - s.offsets[i];
    if (a > 0) sum += a * a;
  }
  const double A = sum - s.r * s.r, B = x.squaredNorm() - s.R * s.R;
  // (1 - k) A + k B = 0; without a sign change the pure rounded polytope is kept (k = 0).
  s.k = (A < 0 && B > 0) ? A / (A - B) : 0.0;
}

std::vector<Vec3> potential_vertices(const std::vector<Vec3>& n, const std::vector<double>& d) {
  std::vector<Vec3> out;
  const std::size_t m = n.size();
  double scale = 0;
  for (double di : d) scale = std::max(scale, std::abs(di));
  const double tol = 1e-10 * std::max(scale, 1e-300);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = i + 1; j < m; ++j)
      for (std::size_t k = j + 1; k < m; ++k) {
        Mat3 A;
        A.row(0) = n[i].transpose();
        A.row(1) = n[j].transpose();
        A.row(2) = n[k].transpose();
        if (std::abs(A.determinant()) < 1e-9) continue;
        const Vec3 y = A.partialPivLu().solve(Vec3(d[i], d[j], d[k]));
        bool feasible = y.allFinite();
        for (std::size_t l = 0; l < m && feasible; ++l) feasible = n[l].dot(y) <= d[l] + tol;
        if (!feasible) continue;
        bool dup = false;
        for (const Vec3& q : out) dup = dup || (q - y).norm() <= 1e3 * tol;
        if (!dup) out.push_back(y);
      }
  return out;
}

std::vector<std::array<int, 2>> potential_edges(const std::vector<Vec3>& n,
                                                const std::vector<double>& d,
                                                const std::vector<Vec3>& v) {
  double scale = 0;
  for (double di : d) scale = std::max(scale, std::abs(di));
  const double tol = 1e-8 * std::max(scale, 1e-300);
  std::vector<std::array<int, 2>> out;
  for (std::size_t a = 0; a < v.size(); ++a)
    for (std::size_t b = a + 1; b < v.size(); ++b) {
      int shared = 0;
      for (std::size_t l = 0; l < n.size(); ++l)
        shared += std::abs(n[l].dot(v[a]) - d[l]) <= tol && std::abs(n[l].dot(v[b]) - d[l]) <= tol;
      if (shared >= 2) out.push_back({static_cast<int>(a), static_cast<int>(b)});
    }
  return out;
}

ShapeTemplate potential_template(const PotentialSpec& spec, double rho, double iso_tol,
                                 double mass_tol, const std::vector<Vec3>& ref_input) {
  if (spec.normals.size() > static_cast<std::size_t>(kMaxPotentialPlanes))
    throw RuntimeError("a potential particle may have at most " +
                       std::to_string(kMaxPotentialPlanes) + " planes");
  PotentialGeometry in;
  in.normals = spec.normals;
  in.offsets = spec.offsets;
  in.r = spec.r;
  in.k = spec.k;
  in.R = spec.R;
  in.o = Vec3::Zero();
  const PotentialMass m = potential_mass(in, Vec3::Zero(), mass_tol);
  ShapeTemplate t;
  t.representation = "potential";
  const Mat3 Rm = set_principal_frame(t, m.solid, rho, iso_tol);
  const Vec3 cm = m.solid.centroid;
  auto g = std::make_shared<PotentialGeometry>();
  for (std::size_t i = 0; i < in.normals.size(); ++i) {
    g->normals.push_back(Rm.transpose() * in.normals[i]);
    g->offsets.push_back(in.offsets[i] - in.normals[i].dot(cm));
  }
  if (in.k == 0.0 && !in.normals.empty()) {  // the k = 0 contact model (potential_contact.cpp)
    const std::vector<Vec3> verts = potential_vertices(in.normals, in.offsets);
    if (verts.size() > static_cast<std::size_t>(kMaxPotentialVertices))
      throw RuntimeError("a potential particle with k = 0 may have at most " +
                         std::to_string(kMaxPotentialVertices) + " vertices");
    for (const Vec3& v : verts) g->vertices.push_back(Rm.transpose() * (v - cm));
    g->edges = potential_edges(in.normals, in.offsets, verts);
    if (g->edges.size() > static_cast<std::size_t>(kMaxPotentialEdges))
      throw RuntimeError("a potential particle with k = 0 may have at most " +
                         std::to_string(kMaxPotentialEdges) + " edges");
  }
  g->r = in.r;
  g->k = in.k;
  g->R = in.R;
  g->o = Rm.transpose() * (-cm);
  g->bound_radius = potential_bound_radius(in, Vec3::Zero(), cm);
  // Curvature radius for the contact law: the rounding radius r (edges and corners, where the
  // TC105 particles touch), or the radius of the surface when it is a sphere.
  const bool sphere = in.normals.empty() || in.k >= 1.0;
  g->curvature_radius =
      sphere ? std::sqrt(in.R * in.R + (in.k > 0 ? (1 - in.k) * in.r * in.r / in.k : 0.0)) : in.r;
  t.mass_rel_tolerance = std::max(m.rel_error, 1e-12);
  std::ostringstream how;
  how << "adaptive cubature of f <= 0 over directions (" << m.rays << " rays, estimated error "
      << m.rel_error << ")";
  t.mass_method = how.str();
  t.elements.push_back(ElementDef{kElemPotential, Vec3::Zero(), g->bound_radius});
  t.bound_radius = g->bound_radius;
  t.lever_arm = g->bound_radius;
  for (const Vec3& p : ref_input) t.reference_points.push_back(Rm.transpose() * (p - cm));
  {
    std::ostringstream d;
    d << g->normals.size() << " planes, r = " << g->r * 1e3 << " mm, k = " << g->k << ", R = "
      << g->R * 1e3 << " mm, contact curvature radius " << g->curvature_radius * 1e3 << " mm";
    t.details = d.str();
  }
  t.geometry = std::move(g);
  return t;
}

ShapeTemplate build_potential(Config& cfg) {
  const ReferenceParticle ref = read_reference_particle(cfg);
  const std::string P = "shape.potential.";
  const std::string geom = cfg.choice(P + "geometry", "reference", {"reference", "points", "planes"});
  const std::string blend = cfg.choice(P + "sphere_blend", "fit", {"fit", "given"});
  const double iso_tol = cfg.number(P + "isotropic_tolerance", 1e-3, Bounds::closed(0, 1));
  const double mass_tol = cfg.number(P + "mass_tolerance", 1e-6, Bounds::closed(1e-10, 1e-2));
  const bool match = cfg.boolean(P + "match_clump_mass", false);
  double r = cfg.number(P + "rounding_radius", 0.0, Bounds::nonneg(), "m (0: the sphere radius)");

  PotentialSpec spec;
  std::vector<Vec3> ref_input;  // reference sphere centres in the potential's input frame
  if (geom == "planes") {
    for (const char* k : {"points", "point_radius"}) cfg.mark_known(P + k);
    std::vector<Vec3> normals = cfg.vec3_list(P + "normals");
    std::vector<double> offsets = cfg.number_list(P + "offsets", Bounds::any());
    if (offsets.size() != normals.size())
      cfg.fail(P + "offsets", std::to_string(offsets.size()) + " offsets",
               "give one offset per normal (" + std::to_string(normals.size()) + ")");
    for (auto& n : normals) {
      if (n.norm() < 1e-12) cfg.fail(P + "normals", "[0, 0, 0]", "normals must be non-zero");
      n.normalize();
    }
    spec.normals = normals;
    spec.offsets = offsets;
    spec.r = r;
    // The input origin is taken as the centroid of the reference particle.
    for (const Vec3& c : ref.centres) ref_input.push_back(c - ref.solid.centroid);
  } else {
    std::vector<Vec3> pts = ref.centres;
    double rs = ref.radii.front();
    if (geom == "points") {
      pts = cfg.vec3_list(P + "points");
      rs = cfg.number(P + "point_radius", 0.0, Bounds::nonneg(), "m");
    } else {
      for (const char* k : {"points", "point_radius"}) cfg.mark_known(P + k);
    }
    for (const char* k : {"normals", "offsets"}) cfg.mark_known(P + k);
    if (r == 0.0) r = rs;
    if (!(r > 0))
      cfg.fail(P + "rounding_radius", "0", "a positive rounding radius (point_radius is 0)");
    Vec3 c;
    try {
      spec = rounded_hull_spec(pts, rs, r, &c);
    } catch (const RuntimeError& e) {
      cfg.fail(geom == "points" ? P + "points" : "particle.sphere_centres", "", e.what());
    }
    for (double d : spec.offsets)
      if (!(d > 0))
        cfg.fail(P + "rounding_radius", std::to_string(r),
                 "a rounding radius below (face distance + sphere radius) for every face");
    if (blend == "fit") {
      std::vector<Vec3> rel;
      for (const Vec3& p : pts) rel.push_back(p - c);
      fit_sphere_blend(spec, rel, rs);
    }
    for (const Vec3& q : ref.centres) ref_input.push_back(q - c);
  }
  if (blend == "given") {
    spec.k = cfg.number(P + "k", 0.1, Bounds::closed(0, 1), "");
    double R = cfg.number(P + "R", 0.0, Bounds::nonneg(), "m (0: mean of d_i + r)");
    if (R == 0.0) {
      for (double d : spec.offsets) R += d + spec.r;
      R = spec.offsets.empty() ? 0.0 : R / static_cast<double>(spec.offsets.size());
    }
    spec.R = R;
    if (spec.k == 1.0 && !(spec.R > 0)) cfg.fail(P + "R", "0", "a positive R when k = 1");
  } else {
    if (geom == "planes")
      cfg.fail(P + "sphere_blend", "\"fit\"",
               "\"given\" with geometry = \"planes\" (the fit needs the sphere centres)");
    cfg.mark_known(P + "k");
    cfg.mark_known(P + "R");
  }
  if (spec.k < 1.0 && !(spec.r > 0) && !spec.normals.empty())
    cfg.fail(P + "rounding_radius", "0", "a positive rounding radius");

  ShapeTemplate t;
  try {
    t = potential_template(spec, ref.density, iso_tol, mass_tol, ref_input);
  } catch (const RuntimeError& e) {
    cfg.fail(P + "geometry", "\"" + geom + "\"", e.what());
  }
  t.reference_volume = ref.solid.volume;
  if (match) {
    // Group 6's adjustment: the density that gives the clump's mass (inertia scales with it).
    const double f = ref.solid.volume / t.volume;
    t.density *= f;
    t.mass *= f;
    t.inertia *= f;
    t.mass_method += "; density scaled by V_clump / V = " + std::to_string(f) + " (match_clump_mass)";
  }
  return t;
}

}  // namespace ss
