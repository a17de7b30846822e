#include "shapes/reference_particle.h"

#include "shapes/clump/union_mass.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <mutex>
#include <string>
#include <utility>

namespace ss {

std::vector<Vec3> ReferenceParticle::body_centres() const {
  std::vector<Vec3> out;
  out.reserve(centres.size());
  for (const Vec3& c : centres) out.push_back(body_to_input.transpose() * (c - solid.centroid));
  return out;
}

ReferenceSpec read_reference_spec(Config& cfg) {
  ReferenceSpec s;
  s.centres = cfg.vec3_list("particle.sphere_centres");
  // Physical ranges (a grain of 1 nm to a boulder of 1 km; the densest element is 22.6 t/m^3):
  // beyond them the mass properties under- or overflow.
  s.radius = cfg.number("particle.sphere_radius", Bounds::closed(1e-9, 1e3), "m");
  s.density = cfg.number("particle.density", Bounds::closed(1e-3, 1e5), "kg/m^3");
  double span = 0;
  for (const Vec3& a : s.centres)
    for (const Vec3& b : s.centres) span = std::max(span, (a - b).norm());
  if (span > 1e3 * s.radius)
    cfg.fail("particle.sphere_centres", "", "the centres span " + std::to_string(span) +
             " m, more than 1000 sphere radii: check the units (metres)");
  return s;
}

ReferenceParticle read_reference_particle(Config& cfg) {
  return reference_particle(read_reference_spec(cfg));
}

ReferenceParticle reference_particle(const ReferenceSpec& spec) {
  static std::mutex m;
  static std::vector<std::pair<ReferenceSpec, ReferenceParticle>> cache;
  std::lock_guard<std::mutex> lock(m);
  for (const auto& [k, v] : cache)
    if (k.radius == spec.radius && k.density == spec.density && k.centres == spec.centres) return v;
  ReferenceParticle p;
  p.centres = spec.centres;
  p.radii.assign(p.centres.size(), spec.radius);
  p.density = spec.density;
  const MassProperties mp = union_of_spheres_mass(p.centres, p.radii, p.density, 1e-7);
  p.solid.volume = mp.volume;
  p.solid.centroid = mp.centroid;
  p.solid.inertia = mp.inertia / p.density;
  p.rel_tolerance = mp.rel_tolerance;
  Eigen::SelfAdjointEigenSolver<Mat3> es(p.solid.inertia);
  p.body_to_input = es.eigenvectors();
  if (p.body_to_input.determinant() < 0) p.body_to_input.col(2) = -p.body_to_input.col(2);
  if (cache.size() > 16) cache.erase(cache.begin());
  cache.emplace_back(spec, p);
  return p;
}

void record_reference(ShapeTemplate& t, const ReferenceParticle& ref, bool match_mass) {
  t.reference_volume = ref.solid.volume;
  t.reference_radius = ref.radii.front();
  if (!match_mass) return;
  const double f = ref.solid.volume / t.volume;
  t.density *= f;
  t.mass *= f;
  t.inertia *= f;
  t.mass_method += "; density scaled by V_clump / V = " + std::to_string(f) + " (match_clump_mass)";
}

}  // namespace ss
