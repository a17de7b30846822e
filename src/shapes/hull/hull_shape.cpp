#include "shapes/hull/hull_shape.h"

#include "core/error.h"
#include "shapes/hull/hull_mass.h"
#include "shapes/reference_particle.h"

#include <cmath>
#include <map>
#include <sstream>

namespace ss {

ShapeTemplate hull_template(const HullPolytope& core, double r, double rho, double iso_tol,
                            const std::vector<Vec3>& ref_input) {
  if (core.vertices.size() > static_cast<std::size_t>(kMaxHullVertices))
    throw RuntimeError("a hull may have at most " + std::to_string(kMaxHullVertices) +
                       " vertices (its convex hull has " + std::to_string(core.vertices.size()) + ")");
  const HullMass m = hull_mass(core, r);
  ShapeTemplate t;
  t.representation = "hull";
  const Mat3 R = set_principal_frame(t, m.solid, rho, iso_tol);
  const Vec3 c = m.solid.centroid;
  auto g = std::make_shared<HullGeometry>();
  g->r = r;
  for (const Vec3& v : core.vertices) {
    g->vertices.push_back(R.transpose() * (v - c));
    g->bound_radius = std::max(g->bound_radius, g->vertices.back().norm() + r);
  }
  g->faces = core.faces;
  for (const Vec3& n : core.normals) g->normals.push_back(R.transpose() * n);
  for (const PolytopeEdge& e : polytope_edges(core)) {
    g->edges.push_back(e.v);
    g->edge_half_length.push_back(0.5 * (core.vertices[e.v[0]] - core.vertices[e.v[1]]).norm());
  }
  t.mass_rel_tolerance = 1e-12;
  std::ostringstream how;
  how.precision(3);
  how << "exact: polytope, face prisms and edge wedges in closed form, vertex sectors by "
         "quadrature on their normal cones (Steiner volume agrees to "
      << std::abs(m.solid.volume / m.steiner_volume - 1) << ")";
  t.mass_method = how.str();
  t.elements.push_back(ElementDef{kElemHull, Vec3::Zero(), g->bound_radius});
  t.bound_radius = g->bound_radius;
  t.lever_arm = g->bound_radius;
  for (const Vec3& p : ref_input) t.reference_points.push_back(R.transpose() * (p - c));
  std::ostringstream d;
  d << g->vertices.size() << " vertices, " << g->faces.size() << " faces, " << g->edges.size()
    << " edges, rounding r = " << r * 1e3 << " mm";
  t.details = d.str();
  t.geometry = std::move(g);
  return t;
}

std::function<ShapeTemplate()> prepare_hull(Config& cfg) {
  const ReferenceSpec ref_spec = read_reference_spec(cfg);
  const std::string P = "shape.hull.";
  const std::string geom = cfg.choice(P + "geometry", "reference", {"reference", "points"});
  const double iso_tol = cfg.number(P + "isotropic_tolerance", 1e-3, Bounds::closed(0, 1));
  const bool match = cfg.boolean(P + "match_clump_mass", false);
  std::vector<Vec3> pts;
  double r = ref_spec.radius;
  if (geom == "points") {
    pts = cfg.vec3_list(P + "points");
    r = cfg.number(P + "rounding_radius", 0.0, Bounds::closed(0, 1e3), "m");
    if (!(r > 0))
      cfg.fail(P + "rounding_radius", fmt_number(r) + " m",
               "a positive rounding radius (the contact law needs a curvature radius)");
  } else {
    cfg.mark_known(P + "points");
    r = cfg.number(P + "rounding_radius", 0.0, Bounds::closed(0, 1e3), "m (0: the sphere radius)");
    if (r == 0.0) r = ref_spec.radius;
  }
  const std::string key = geom == "points" ? P + "points" : std::string("particle.sphere_centres");
  const std::string where = cfg.where(key), where_geom = cfg.where(P + "geometry");
  return [=]() -> ShapeTemplate {
    const ReferenceParticle ref = reference_particle(ref_spec);
    const std::vector<Vec3>& p = geom == "points" ? pts : ref.centres;
    HullPolytope core;
    try {
      core = convex_hull_polytope(p);
    } catch (const RuntimeError& e) {
      throw ConfigError(where, key, std::to_string(p.size()) + " points",
                        std::string(e.what()) +
                            " (the hull representation needs points that span a solid)");
    }
    ShapeTemplate t;
    try {
      t = hull_template(core, r, ref.density, iso_tol, ref.centres);
    } catch (const RuntimeError& e) {
      throw ConfigError(where_geom, P + "geometry", "\"" + geom + "\"", e.what());
    }
    record_reference(t, ref, match);
    return t;
  };
}

}  // namespace ss
