#include "shapes/clump/clump_shape.h"

#include "shapes/clump/union_mass.h"
#include "shapes/reference_particle.h"

namespace ss {

ShapeTemplate build_clump(Config& cfg) { return prepare_clump(cfg)(); }

std::function<ShapeTemplate()> prepare_clump(Config& cfg) {
  const ReferenceSpec ref_spec = read_reference_spec(cfg);
  const std::string members = cfg.choice("shape.clump.members", "reference", {"reference", "custom"});
  const std::string method = cfg.choice("shape.clump.mass_properties", "union", {"union", "sum"});
  const double iso_tol = cfg.number("shape.clump.isotropic_tolerance", 1e-3, Bounds::closed(0, 1));

  std::vector<Vec3> centres = ref_spec.centres;
  std::vector<double> radii(centres.size(), ref_spec.radius);
  if (members == "custom") {
    centres = cfg.vec3_list("shape.clump.centres");
    radii = cfg.number_list("shape.clump.radii", Bounds::positive());
    if (radii.size() == 1) radii.assign(centres.size(), radii[0]);
    if (radii.size() != centres.size())
      cfg.fail("shape.clump.radii", std::to_string(radii.size()) + " radii",
               "give one radius, or one per centre (" + std::to_string(centres.size()) + ")");
  } else {
    cfg.mark_known("shape.clump.centres");
    cfg.mark_known("shape.clump.radii");
  }
  return [=] {
  const ReferenceParticle ref = reference_particle(ref_spec);
  SolidProperties s;
  double tol = 0;
  if (method == "union") {
    const MassProperties mp = union_of_spheres_mass(centres, radii, ref.density, 1e-7);
    s.volume = mp.volume;
    s.centroid = mp.centroid;
    s.inertia = mp.inertia / ref.density;
    tol = mp.rel_tolerance;
  } else {
    // Sum of the members as if they did not overlap: the trap of several codes, kept so that its
    // effect can be studied. Inertia by the parallel-axis theorem.
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const double v = 4.0 / 3.0 * kPi * radii[i] * radii[i] * radii[i];
      s.volume += v;
      s.centroid += v * centres[i];
    }
    s.centroid /= s.volume;
    for (std::size_t i = 0; i < centres.size(); ++i) {
      const double v = 4.0 / 3.0 * kPi * radii[i] * radii[i] * radii[i];
      const Vec3 d = centres[i] - s.centroid;
      s.inertia += v * (0.4 * radii[i] * radii[i] * Mat3::Identity() +
                        (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
    }
  }

  ShapeTemplate t;
  t.representation = "clump";
  const Mat3 R = set_principal_frame(t, s, ref.density, iso_tol);
  t.mass_rel_tolerance = tol;
  t.mass_method = method == "union" ? "exact union of the member spheres (slice integration)"
                                    : "sum of member spheres, overlaps counted twice";
  for (std::size_t i = 0; i < centres.size(); ++i) {
    ElementDef e;
    e.kind = kElemSphere;
    e.local = R.transpose() * (centres[i] - s.centroid);
    e.radius = radii[i];
    t.elements.push_back(e);
    t.bound_radius = std::max(t.bound_radius, e.local.norm() + e.radius);
  }
  t.lever_arm = t.bound_radius;
  // Reference points: the reference particle's centres carried in this body frame. For the
  // reference clump they coincide with the members.
  for (const Vec3& c : ref.centres) t.reference_points.push_back(R.transpose() * (c - s.centroid));
  t.reference_radius = ref.radii.front();
  return t;
  };
}

}  // namespace ss
