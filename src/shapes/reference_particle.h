// The reference particle of a study: for TC105, four equal spheres on a regular tetrahedron
// (data/tc105.toml [particle]). Every representation carries its reference sphere centres, so that
// all are measured the same way (AOR apex, round-robin export).
#pragma once

#include "core/config.h"
#include "shapes/shape.h"

#include <vector>

namespace ss {

struct ReferenceParticle {
  std::vector<Vec3> centres;   ///< sphere centres, input frame
  std::vector<double> radii;   ///< sphere radii
  double density = 0;          ///< kg/m^3
  SolidProperties solid;       ///< exact union of the spheres (volume, centroid, inertia / density)
  double rel_tolerance = 0;    ///< stated accuracy of `solid`
  Mat3 body_to_input = Mat3::Identity();  ///< principal axes of the union
  /// Sphere centres in the union's principal (body) frame.
  std::vector<Vec3> body_centres() const;
};

/// The keys of [particle], read and checked (nothing computed).
struct ReferenceSpec {
  std::vector<Vec3> centres;
  double radius = 0;
  double density = 0;
};

/// Reads and checks [particle] (sphere_radius, sphere_centres, density).
ReferenceSpec read_reference_spec(Config& cfg);
/// The reference particle of a spec: the union's mass properties (computed once per spec in a
/// process and then reused; thread-safe).
ReferenceParticle reference_particle(const ReferenceSpec& spec);
/// Both in one.
ReferenceParticle read_reference_particle(Config& cfg);

/// Records the reference particle in t (reference_volume, reference_radius) and, with
/// match_mass, scales t's density so that its mass is the reference particle's (group 6's
/// adjustment; the inertia scales with it), saying so in t.mass_method.
void record_reference(ShapeTemplate& t, const ReferenceParticle& ref, bool match_mass);

}  // namespace ss
