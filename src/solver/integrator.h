// Rigid-body time integration (leapfrog, velocities and angular momenta at half steps).
//
// Translation: v += (f/m) dt, x += v dt. Rotation: L (world) += t dt, then the free rotation over
// dt: for an isotropic body q <- exp(w dt) q with w = L / I (fast path); for a general body the
// symplectic splitting of Dullweber, Leimkuhler and McLachlan (1997), rotations about the body
// axes x(dt/2) y(dt/2) z(dt) y(dt/2) x(dt/2), each exact, which keeps |L| and the energy of a
// free body bounded and reproduces the intermediate-axis instability.
#pragma once

#include "solver/world.h"

namespace ss {

/// One step of every live body; updates element positions.
void integrate_bodies(World& w);

/// Free rotation of one body over h by the DLM splitting (exposed for tests): q is the
/// orientation, Lb the angular momentum in the body frame, inv_I the inverse principal moments.
void dlm_free_rotation(Quat& q, Vec3& Lb, const Vec3& inv_I, double h);

/// Sum of contact forces and torques on each body (deterministic: fixed order per body).
void gather_contact_forces(World& w);

/// What acts on every body besides its contacts.
struct BodyStepOptions {
  Vec3 gravity = Vec3::Zero();  ///< applied at the centre of mass (zero: off)
  double global_damping = 0;    ///< Cundall's local damping coefficient (0: off)
  /// With deactivation (solver/sleep.h): per body, 1 to skip it (asleep: not integrated, its
  /// pose and elements fixed), and where each live body's speed |v| + |w| L is written (0 for the
  /// skipped and the dead). nullptr: every live body is integrated, no speeds are written.
  const std::uint8_t* asleep = nullptr;
  double* speed = nullptr;
};

/// The contact sums of every body into B.f and B.t (dead bodies' too) by one pass over the rows
/// of each set in row order. A body's gather list holds its rows in row order, particle set
/// first, so each body gets the same terms in the same order as from the gather: the same bits.
/// The rows are read once and in order instead of twice and scattered (a row's B side sits
/// among other bodies' rows), but every row writes to two bodies' sums: serial only
/// (step_bodies uses it wherever it runs on one thread).
void scatter_contact_forces(World& w);

/// The whole per-body part of a step in one pass (one parallel region): gather the contact
/// forces (run serially, at most kOmpMinBodies bodies or one thread: scatter_contact_forces
/// first), add gravity and damping, integrate, place the elements. The arithmetic is that of
/// gather_contact_forces + gravity + damping + integrate_bodies in sequence (bit-identical).
/// With `elem_ref` (the broad phase's reference positions, same size as the elements) and
/// `inv_allow2` (1 / allowance^2 per element, same size) it returns the largest of
/// |x_e - ref_e|^2 inv_allow2_e over live elements, else -1.
struct BodyStepResult {
  double max_ratio2 = -1;  ///< largest squared displacement over squared allowance (-1: none)
  double max_speed = 0;   ///< largest |v| + |w| L over live bodies (L: the template's lever arm)
  bool finite = true;     ///< false when some live body's position or velocity is not finite
};
BodyStepResult step_bodies(World& w, const BodyStepOptions& o, const std::vector<Vec3>* elem_ref,
                           const std::vector<double>* inv_allow2);

/// Bodies per unit of parallel work in step_bodies, and the count below which it runs on one
/// thread.
constexpr int kBodyChunk = 128;
constexpr long kOmpMinBodies = 512;

}  // namespace ss
