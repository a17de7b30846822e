// Rigid-body time integration (leapfrog, velocities and angular momenta at half steps).
//
// Translation: v += (f/m) dt, x += v dt. Rotation: L (world) += t dt, then the free rotation over
// dt: for an isotropic body q <- exp(w dt) q with w = L / I (fast path); for a general body the
// symplectic splitting of Dullweber, Leimkuhler and McLachlan (1997), rotations about the body
// axes x(dt/2) y(dt/2) z(dt) y(dt/2) x(dt/2), each exact, which keeps |L| and the energy of a
// free body bounded and reproduces the intermediate-axis instability.
#pragma once

#include "solver/world.h"

#include <cstdint>
#include <vector>

namespace ss {

/// One step of every live body; updates element positions.
void integrate_bodies(World& w);

/// The rotation increment exp(phi) of an isotropic body (phi = w dt) as the integrator makes it,
/// as a unit quaternion (exposed for tests): cos and sin of |phi| / 2 by their series below an
/// angle of 1/128, by libm above.
Quat rotation_exp(const Vec3& phi);

/// Free rotation of one body over h by the DLM splitting (exposed for tests): q is the
/// orientation, Lb the angular momentum in the body frame, inv_I the inverse principal moments.
void dlm_free_rotation(Quat& q, Vec3& Lb, const Vec3& inv_I, double h);

/// Sum of contact forces and torques on each body (deterministic: fixed order per body).
void gather_contact_forces(World& w);

/// How a parallel step divides its work between threads: part k owns the bodies
/// [lo[k], lo[k+1]) (contiguous, balanced by their rows), the contact rows whose element a
/// belongs to them (the contact pass cuts its chunks where a part ends: part_chunk_end), and sums into
/// its bodies every touching row that involves one of them, in row order: each body gets the
/// same terms in the same order as from the serial pass over the rows (the same bits), and a
/// thread reads mostly the rows and bodies it wrote itself, in its own cache. A team of threads
/// that took chunks and bodies as they came instead moved most rows from one core's cache to the
/// other's every step, and ran slower than one thread (docs/architecture.md, "Threads").
struct BodyPartition {
  int parts = 0;
  std::vector<std::uint32_t> lo;      ///< parts + 1 body boundaries
  std::vector<std::uint16_t> owner;   ///< per body, its part
  /// Per part (CSR), the rows of each set that involve one of its bodies, in row order.
  std::vector<std::uint32_t> pp_off, pp_rows, pw_off, pw_rows;
  /// The particle rows whose two bodies lie in different parts, in row order. Their lines move
  /// between the cores every step: the contact pass of a's part reads b's body, which b's part
  /// integrated, and b's part sums the row that a's part wrote. Each part asks for its side of
  /// them ahead (prefetch_part_contacts, and in its sums), so the transfers overlap instead of
  /// stalling one after another.
  std::vector<std::uint32_t> cross_rows;
  std::uint64_t pp_version = 0, pw_version = 0;  ///< ContactSet::version planned from
  std::size_t bodies = 0, pp_size = 0, pw_size = 0;
  /// Planned for these rows, these bodies and this many parts.
  bool fits(const World& w, int n_parts) const;
};
/// The parts a step of `w` runs in: one per OpenMP thread, or 1 on one thread or with at most
/// kOmpMinBodies bodies (a serial body pass). The one rule for the contact and the body pass.
int body_parts(const World& w);
/// Plans `P` for `n_parts` parts (>= 1) from the current rows.
void plan_body_partition(const World& w, int n_parts, BodyPartition& P);
/// The end of a contact chunk that starts at row `begin` of `S` and may run to `end`: the first row
/// in (begin, end) whose element a's body lies in another part than row begin's, else `end`. Rows
/// are ordered by element a, so by part, lowest first (bisection): no part runs another's rows.
std::size_t part_chunk_end(const World& w, const BodyPartition& P, const ContactSet& S,
                           std::size_t begin, std::size_t end);
/// Part k's contact pass asks ahead for what it reads and writes of the rows that cross into
/// another part: the other body's state and the row's results (a hint only: no value changes).
void prefetch_part_contacts(const World& w, const BodyPartition& P, std::size_t k);

/// What acts on every body besides its contacts.
struct BodyStepOptions {
  Vec3 gravity = Vec3::Zero();  ///< applied at the centre of mass (zero: off)
  double global_damping = 0;    ///< Cundall's local damping coefficient (0: off)
  /// With deactivation (solver/sleep.h): per body, 1 to skip it (asleep: not integrated, its
  /// pose and elements fixed), and where each live body's speed |v| + |w| L is written (0 for the
  /// skipped and the dead). nullptr: every live body is integrated, no speeds are written.
  const std::uint8_t* asleep = nullptr;
  double* speed = nullptr;
  /// The partition of a parallel pass (Simulation keeps one per row version); when it does not
  /// fit the current rows and thread count, step_bodies plans one of its own.
  const BodyPartition* partition = nullptr;
  /// Where each thread adds the seconds it worked in the pass (sums and integration): at
  /// thread_busy_s[thread number x thread_busy_stride] (a stride of a cache line keeps the
  /// threads' writes apart); nullptr: not timed.
  double* thread_busy_s = nullptr;
  std::size_t thread_busy_stride = 1;
  /// Chunks whose live bodies are all awake and isotropic, and at least half alive, run their
  /// translation and orientation 8 at a time where the CPU has AVX-512 (core/lanes.h), with the
  /// same bits (a dead body's lanes are computed and not stored); false: one at a time.
  bool lanes = true;
};

/// The contact sums of every body into B.f and B.t (dead bodies' too) by one pass over the rows
/// of each set in row order. A body's gather list holds its rows in row order, particle set
/// first, so each body gets the same terms in the same order as from the gather: the same bits.
/// The rows are read once and in order instead of twice and scattered (a row's B side sits
/// among other bodies' rows), but every row writes to two bodies' sums: serial only
/// (step_bodies uses it wherever it runs on one thread).
void scatter_contact_forces(World& w);

/// The same sums as the parallel body pass makes them, its parts one after another: part k clears
/// its bodies' sums and adds the rows of its lists that involve them, in row order (exposed for
/// tests: the same bits as scatter_contact_forces for any partition that fits).
void scatter_contact_forces_by_parts(World& w, const BodyPartition& P);

/// The whole per-body part of a step in one pass (one parallel region): the contact sums (on
/// one thread, or at most kOmpMinBodies bodies, scatter_contact_forces; on more, each part of the
/// BodyPartition sums its own bodies' rows), then gravity and damping, integration and the
/// elements. The arithmetic is that of gather_contact_forces + gravity + damping +
/// integrate_bodies in sequence (bit-identical, whatever the thread count).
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

/// Bodies per unit of parallel work in step_bodies, and the count up to which it runs on one
/// thread (and the contact pass without parts). 128 bodies are about 10 us of body pass, against
/// a few microseconds for a parallel region on this project's machine; with parts, settled
/// Device II piles on two threads: 300 potentials 0.18 against 0.21 ms per step with the
/// threshold at 512, 500 potentials 0.25 against 0.35, 500 clumps 0.090 against 0.131
/// (docs/results.md, "Threads that share the work by parts").
constexpr int kBodyChunk = 128;
constexpr long kOmpMinBodies = 128;

}  // namespace ss
