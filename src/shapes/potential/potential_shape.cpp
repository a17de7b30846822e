#include "shapes/potential/potential_shape.h"

#include "core/error.h"
#include "shapes/potential/cgal_hull.h"
#include "shapes/potential/potential_mass.h"
#include "shapes/reference_particle.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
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

namespace {

double hessian_bound(const std::vector<Vec3>& normals, double k) {
  Mat3 S = Mat3::Zero();
  for (const Vec3& n : normals) S.noalias() += n * n.transpose();
  const double lambda = normals.empty() ? 0.0 : Eigen::SelfAdjointEigenSolver<Mat3>(S, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  // The eigenvalue to within a few units of round-off of the trace: 1e-9 of it above covers that.
  return 2.0 * ((1.0 - k) * (lambda + 1e-9 * S.trace()) + k) * (1.0 + 1e-9);
}

double fingerprint(const PotentialGeometry& g) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over the bytes of every value f reads
  auto add = [&](double x) {
    unsigned char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    for (unsigned char c : b) h = (h ^ c) * 1099511628211ULL;
  };
  for (const Vec3& n : g.normals) add(n.x()), add(n.y()), add(n.z());
  for (double d : g.offsets) add(d);
  for (double x : {g.r, g.k, g.R, g.o.x(), g.o.y(), g.o.z(), g.hessian_bound}) add(x);
  add(static_cast<double>(g.normals.size()));
  return static_cast<double>((h >> 12) | 1);  // below 2^53: exact as a double, and not 0
}

}  // namespace

void finish_potential_geometry(PotentialGeometry& g) {
  g.hessian_bound = hessian_bound(g.normals, g.k);
  g.fingerprint = fingerprint(g);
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
  g->solve_tolerance = spec.solve_tolerance;
  g->o = Rm.transpose() * (-cm);
  g->bound_radius = potential_bound_radius(in, Vec3::Zero(), cm);
  finish_potential_geometry(*g);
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

ShapeTemplate build_potential(Config& cfg) { return prepare_potential(cfg)(); }

namespace {
/// min over directions u of max_i n_i . u, over a Fibonacci set of directions: > 0 when the
/// half-spaces n_i . x <= d_i bound a finite region whatever the offsets (the normals surround
/// the origin); about 0 or below when some direction escapes every plane.
double plane_cover(const std::vector<Vec3>& normals) {
  const int n = 4000;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  double worst = 1.0;
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / n, rho = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3 u(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
    double best = -1.0;
    for (const Vec3& nn : normals) best = std::max(best, nn.dot(u));
    worst = std::min(worst, best);
  }
  return worst;
}
}  // namespace

std::function<ShapeTemplate()> prepare_potential(Config& cfg) {
  const ReferenceSpec ref_spec = read_reference_spec(cfg);
  const std::string P = "shape.potential.";
  const std::string geom = cfg.choice(P + "geometry", "reference", {"reference", "points", "planes"});
  const std::string blend = cfg.choice(P + "sphere_blend", "fit", {"fit", "given"});
  const double iso_tol = cfg.number(P + "isotropic_tolerance", 1e-3, Bounds::closed(0, 1));
  const double mass_tol = cfg.number(P + "mass_tolerance", 1e-6, Bounds::closed(1e-10, 1e-2));
  const bool match = cfg.boolean(P + "match_clump_mass", false);
  // Below about 1e-12 a step of solve_tolerance L (L ~ 5 mm) is a few ulps of the world
  // coordinates of a device (0.1 to 0.3 m): the test could then never pass.
  const double solve_tol = cfg.number(P + "solve_tolerance", kPotentialSolveTolerance,
                                      Bounds::closed(1e-12, 1e-4), "relative to the body size");
  const double r_in = cfg.number(P + "rounding_radius", 0.0, Bounds::closed(0, 1e3),
                                 "m (0: the sphere radius)");
  std::vector<Vec3> normals, pts;
  std::vector<double> offsets;
  double rs = ref_spec.radius;
  if (geom == "planes") {
    for (const char* k : {"points", "point_radius"}) cfg.mark_known(P + k);
    normals = cfg.vec3_list(P + "normals");
    offsets = cfg.number_list(P + "offsets", Bounds::closed(-1e3, 1e3));
    if (offsets.size() != normals.size())
      cfg.fail(P + "offsets", std::to_string(offsets.size()) + " offsets",
               "give one offset per normal (" + std::to_string(normals.size()) + ")");
    if (normals.size() > static_cast<std::size_t>(kMaxPotentialPlanes))
      cfg.fail(P + "normals", std::to_string(normals.size()) + " planes",
               "at most " + std::to_string(kMaxPotentialPlanes) + " planes");
    for (auto& n : normals) {
      if (n.norm() < 1e-12) cfg.fail(P + "normals", "[0, 0, 0]", "normals must be non-zero");
      n.normalize();
    }
  } else {
    if (geom == "points") {
      pts = cfg.vec3_list(P + "points");
      rs = cfg.number(P + "point_radius", 0.0, Bounds::closed(0, 1e3), "m");
    } else {
      for (const char* k : {"points", "point_radius"}) cfg.mark_known(P + k);
    }
    for (const char* k : {"normals", "offsets"}) cfg.mark_known(P + k);
  }
  const double r = (geom != "planes" && r_in == 0.0) ? rs : r_in;
  if (geom != "planes" && !(r > 0))
    cfg.fail(P + "rounding_radius", "0", "a positive rounding radius (point_radius is 0)");
  double k_given = 0, R_given = 0;
  if (blend == "given") {
    k_given = cfg.number(P + "k", 0.1, Bounds::closed(0, 1), "");
    R_given = cfg.number(P + "R", 0.0, Bounds::closed(0, 1e3), "m (0: mean of d_i + r)");
  } else {
    if (geom == "planes")
      cfg.fail(P + "sphere_blend", "\"fit\"",
               "\"given\" with geometry = \"planes\" (the fit needs the sphere centres)");
    cfg.mark_known(P + "k");
    cfg.mark_known(P + "R");
  }
  if (geom == "planes") {
    if (k_given < 1.0 && !(r > 0)) cfg.fail(P + "rounding_radius", "0", "a positive rounding radius");
    // Without the sphere blend (k = 0) only the planes bound the particle: they must surround it.
    if (k_given == 0.0 && plane_cover(normals) < 0.05)
      cfg.fail(P + "normals", std::to_string(normals.size()) + " planes",
               "the planes do not enclose a finite particle (some direction leaves every "
               "half-space n . x <= d): add planes facing that way, or a sphere blend k > 0");
  }
  std::map<std::string, std::string> where;  // the source of each key a build error can name
  for (const std::string& k : {P + "points", std::string("particle.sphere_centres"),
                               P + "rounding_radius", P + "R", P + "geometry"})
    where[k] = cfg.where(k);
  return [=]() -> ShapeTemplate {
    auto fail = [&](const std::string& key, const std::string& value, const std::string& why) {
      throw ConfigError(where.at(key), key, value, why);
    };
    const ReferenceParticle ref = reference_particle(ref_spec);
    PotentialSpec spec;
    std::vector<Vec3> ref_input;  // reference sphere centres in the potential's input frame
    if (geom == "planes") {
      spec.normals = normals;
      spec.offsets = offsets;
      spec.r = r;
      // The input origin is taken as the centroid of the reference particle.
      for (const Vec3& c : ref.centres) ref_input.push_back(c - ref.solid.centroid);
    } else {
      const std::vector<Vec3> p = geom == "points" ? pts : ref.centres;
      Vec3 c;
      try {
        spec = rounded_hull_spec(p, rs, r, &c);
      } catch (const RuntimeError& e) {
        fail(geom == "points" ? P + "points" : "particle.sphere_centres", "", e.what());
      }
      for (double d : spec.offsets)
        if (!(d > 0))
          fail(P + "rounding_radius", fmt_number(r) + " m",
               "a rounding radius below (face distance + sphere radius) for every face");
      if (blend == "fit") {
        std::vector<Vec3> rel;
        for (const Vec3& q : p) rel.push_back(q - c);
        fit_sphere_blend(spec, rel, rs);
      }
      for (const Vec3& q : ref.centres) ref_input.push_back(q - c);
    }
    if (blend == "given") {
      spec.k = k_given;
      double R = R_given;
      if (R == 0.0) {
        for (double d : spec.offsets) R += d + spec.r;
        R = spec.offsets.empty() ? 0.0 : R / static_cast<double>(spec.offsets.size());
      }
      spec.R = R;
      if (spec.k == 1.0 && !(spec.R > 0)) fail(P + "R", "0", "a positive R when k = 1");
    }
    spec.solve_tolerance = solve_tol;
    ShapeTemplate t;
    try {
      t = potential_template(spec, ref.density, iso_tol, mass_tol, ref_input);
    } catch (const RuntimeError& e) {
      fail(P + "geometry", "\"" + geom + "\"", e.what());
    }
    if (!(std::isfinite(t.mass) && t.mass > 0 && t.inertia.allFinite() && t.bound_radius < 1e6 * r + 1.0))
      fail(P + "geometry", "\"" + geom + "\"",
           "the particle has no finite volume (mass " + fmt_number(t.mass) +
               " kg): check the planes and the blend");
    record_reference(t, ref, match);
    return t;
  };
}

}  // namespace ss
