#include "shapes/sphere/sphere_shape.h"

#include "shapes/reference_particle.h"

#include <cmath>

namespace ss {

ShapeTemplate build_sphere(Config& cfg) { return prepare_sphere(cfg)(); }

std::function<ShapeTemplate()> prepare_sphere(Config& cfg) {
  const ReferenceSpec ref_spec = read_reference_spec(cfg);
  const double r_given =
      cfg.number("shape.sphere.radius", 0.0, Bounds::closed(0, 1e3), "m (0: equal volume)");
  if (r_given > 0 && r_given < 1e-9)
    cfg.fail("shape.sphere.radius", std::to_string(r_given), "0 (equal volume) or at least 1e-9 m");
  return [=] {
  const ReferenceParticle ref = reference_particle(ref_spec);
  const double r = r_given > 0 ? r_given : std::cbrt(3.0 * ref.solid.volume / (4.0 * kPi));
  ShapeTemplate t;
  t.representation = "sphere";
  t.density = ref.density;
  t.volume = 4.0 / 3.0 * kPi * r * r * r;
  t.mass = t.density * t.volume;
  t.inertia.setConstant(0.4 * t.mass * r * r);
  t.isotropic = true;
  t.mass_method = "analytic sphere";
  t.elements.push_back(ElementDef{kElemSphere, Vec3::Zero(), r});
  t.bound_radius = r;
  t.lever_arm = r;
  // The carried tetrahedron: only a convention for a sphere, so the AOR from body centres is
  // stored as well.
  t.reference_points = ref.body_centres();
  t.reference_radius = ref.radii.front();
  return t;
  };
}

}  // namespace ss
