#include "shapes/reference_particle.h"

#include "shapes/clump/union_mass.h"

#include <Eigen/Eigenvalues>

namespace ss {

std::vector<Vec3> ReferenceParticle::body_centres() const {
  std::vector<Vec3> out;
  out.reserve(centres.size());
  for (const Vec3& c : centres) out.push_back(body_to_input.transpose() * (c - solid.centroid));
  return out;
}

ReferenceParticle read_reference_particle(Config& cfg) {
  ReferenceParticle p;
  p.centres = cfg.vec3_list("particle.sphere_centres");
  const double r = cfg.number("particle.sphere_radius", Bounds::positive(), "m");
  p.radii.assign(p.centres.size(), r);
  p.density = cfg.number("particle.density", Bounds::positive(), "kg/m^3");
  const MassProperties mp = union_of_spheres_mass(p.centres, p.radii, p.density, 1e-7);
  p.solid.volume = mp.volume;
  p.solid.centroid = mp.centroid;
  p.solid.inertia = mp.inertia / p.density;
  p.rel_tolerance = mp.rel_tolerance;
  Eigen::SelfAdjointEigenSolver<Mat3> es(p.solid.inertia);
  p.body_to_input = es.eigenvectors();
  if (p.body_to_input.determinant() < 0) p.body_to_input.col(2) = -p.body_to_input.col(2);
  return p;
}

}  // namespace ss
