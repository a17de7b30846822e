// The state of a simulation: bodies and their elements as flat arrays, walls, contact sets.
// Hot data is split from cold: the step touches only these arrays.
#pragma once

#include "contact/contact_set.h"
#include "contact/wall.h"
#include "core/types.h"
#include "shapes/shape.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ss {

/// Rigid bodies, one entry per particle (structure of arrays).
struct BodyArrays {
  std::vector<Vec3> x;       ///< centre of mass, world
  std::vector<Quat> q;       ///< orientation, body (principal) frame -> world
  /// q's rotation matrix, made once per pose where q changes (integrator, add_body,
  /// update_elements, checkpoint reads) so the kernels need not make it per candidate. A body
  /// that is one sphere at its centre (keeps_rotation() false) has none: NaN.
  std::vector<Mat3> R;
  std::vector<Vec3> v;       ///< velocity (half step in the leapfrog)
  std::vector<Vec3> L;       ///< angular momentum, world (half step)
  std::vector<Vec3> w;       ///< angular velocity, world (derived from L and q)
  std::vector<Vec3> f;       ///< force accumulated this step
  std::vector<Vec3> t;       ///< torque accumulated this step (about the centre of mass)
  std::vector<double> mass;
  std::vector<double> inv_mass;
  std::vector<Vec3> inv_inertia;  ///< 1 / principal moments
  std::vector<std::uint8_t> isotropic;
  std::vector<std::uint8_t> alive;
  std::vector<std::uint16_t> tmpl;
  std::vector<std::uint32_t> elem_begin, elem_count;
  std::size_t size() const { return x.size(); }
};

/// Whether body i's rotation matrix is kept in BodyArrays::R: every body but an isotropic one
/// made of a single sphere element at its centre, which nothing needs it for.
inline bool keeps_rotation(const BodyArrays& B, const std::vector<Vec3>& elem_local,
                           const std::vector<ElemKind>& elem_kind, std::size_t i) {
  const std::uint32_t e0 = B.elem_begin[i];
  return !(B.isotropic[i] && B.elem_count[i] == 1 && elem_local[e0].isZero(0.0) &&
           elem_kind[e0] == kElemSphere);
}

/// Collision elements (clump members, single spheres), one entry per element.
struct ElementArrays {
  std::vector<Vec3> pos;          ///< world position of the element centre
  std::vector<Vec3> local;        ///< body-frame position
  std::vector<double> radius;     ///< sphere / bounding radius
  std::vector<std::uint32_t> body;
  std::vector<std::uint8_t> kind;   ///< ElemKind
  std::vector<std::uint8_t> alive;  ///< copy of the owner's flag, for the broad phase
  std::size_t size() const { return pos.size(); }
};

struct World {
  std::vector<ShapeTemplate> templates;
  BodyArrays bodies;
  ElementArrays elems;
  std::vector<Wall> walls;
  ContactSet pp;  ///< element-element contacts (candidates with history)
  ContactSet pw;  ///< element-wall contacts (b = wall index)
  double time = 0;
  double dt = 0;
  std::int64_t step = 0;
  std::int64_t sunk = 0;  ///< bodies removed by sinks
  /// Counts pose edits made outside the integrator (add_body, update_elements, kill_body), so a
  /// cache of element displacements taken by the integrator knows when it is stale.
  std::uint64_t pose_epoch = 0;

  /// Adds a template; returns its index.
  std::uint16_t add_template(ShapeTemplate t);
  /// Adds a body of template `tmpl` at pose (x, q) with velocity v and angular velocity w.
  std::uint32_t add_body(std::uint16_t tmpl, const Vec3& x, const Quat& q,
                         const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero());
  /// Removes a body from the simulation (it stays in the arrays, flagged dead).
  void kill_body(std::uint32_t b);
  /// Sets world positions of the elements of body b from its pose (and its rotation matrix R).
  void update_elements(std::uint32_t b);
  /// Number of live bodies.
  std::size_t alive_count() const;
  /// World positions of a body's reference points (appended to out).
  void reference_points(std::uint32_t b, std::vector<Vec3>& out) const;
  /// Reference points of every live body (appended), with the body each belongs to.
  void live_reference_points(std::vector<Vec3>& pts, std::vector<int>& body) const;
  /// Translational + rotational kinetic energy of live bodies.
  double kinetic_energy() const;
  /// Sets the angular momentum from a world angular velocity (and updates w).
  void set_angular_velocity(std::uint32_t b, const Vec3& w);
};

}  // namespace ss
