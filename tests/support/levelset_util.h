// Level-set helpers shared by the tests: a sphere and the TC105 particle as level sets.
#pragma once

#include "contact/pairs/levelset_contact.h"
#include "core/config.h"
#include "shapes/levelset/levelset_shape.h"
#include "shapes/reference_particle.h"

#include <cmath>

namespace ss::test {

/// A sphere of radius R as a level set: voxel h, `nodes` surface nodes (0: spacing about h),
/// bands in voxels.
inline ShapeTemplate levelset_sphere(double R, double h, int nodes = 0, double band_in = 4,
                                     double band_out = 4, double rho = 1000) {
  LevelSetSpec s;
  s.centres = {Vec3::Zero()};
  s.radii = {R};
  s.h = h;
  s.band_in = band_in * h;
  s.band_out = band_out * h;
  s.nodes = nodes > 0 ? nodes : static_cast<int>(4 * kPi * R * R / (h * h));
  return levelset_template(s, rho, 1e-3, {});
}

/// The TC105 reference particle (union of the four spheres) as a level set with voxel
/// `frac` d_eq; nodes 0: spacing about h.
inline ShapeTemplate levelset_tc105(double frac, int nodes = 0, double band = 4) {
  Config cfg = Config::tc105();
  const ReferenceParticle ref = read_reference_particle(cfg);
  LevelSetSpec s;
  s.centres = ref.centres;
  s.radii = ref.radii;
  const double d_eq = std::cbrt(6 * ref.solid.volume / kPi);
  s.h = frac * d_eq;
  s.band_in = s.band_out = band * s.h;
  s.nodes = nodes > 0 ? nodes : static_cast<int>(1.1 * kPi * d_eq * d_eq / (s.h * s.h));
  return levelset_template(s, ref.density, 1e-3, ref.centres);
}

inline const LevelSetGeometry& lsg(const ShapeTemplate& t) {
  return t.geometry.as<LevelSetGeometry>();
}

}  // namespace ss::test
