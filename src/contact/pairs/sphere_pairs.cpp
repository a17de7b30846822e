// Batch kernels of the sphere element: sphere-sphere and sphere against each wall kind.
#include "contact/pairs/sphere_batch.h"

#include "contact/pair_table.h"
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/slots.h"
#include "contact/pairs/sphere_wall.h"
#include "core/lanes.h"

#include <algorithm>

namespace ss {

namespace {

// A sphere set's arrays as plain pointers, taken once per range: a store to `touching` (bytes,
// which may alias anything) would otherwise make the compiler reload every vector's data pointer
// per candidate.
struct SphereRows {
  const std::uint32_t *A, *B;
  const Vec3* pos;
  const double* rad;
  ContactGeom* geom;
  std::uint8_t* touching;
  SphereRows(const NarrowInput& in, ContactSet& s)
      : A(s.a.data()), B(s.b.data()), pos(in.elem_pos), rad(in.elem_radius), geom(s.geom.data()),
        touching(s.touching.data()) {}
};

// Which candidates of rows [b0, b1) overlap (no data-dependent branch; most do not): their flags,
// and their rows listed; returns how many.
inline std::size_t overlapping(const SphereRows& r, std::size_t b0, std::size_t b1, std::uint32_t* list) {
  std::size_t m = 0;
  for (std::size_t i = b0; i < b1; ++i) {
    const std::uint32_t a = r.A[i], b = r.B[i];
    const Vec3 d = r.pos[a] - r.pos[b];
    const double sum = r.rad[a] + r.rad[b];
    const bool t = d.squaredNorm() < sum * sum;
    r.touching[i] = t;
    list[m] = static_cast<std::uint32_t>(i);
    m += t;
  }
  return m;
}

}  // namespace

namespace pairs {

void batch_sphere_sphere_one(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const SphereRows r(in, s);
  // In blocks: first which candidates overlap, then the geometry of those that do, by the same
  // function as always (identical results).
  constexpr std::size_t kBlock = 256;
  std::uint32_t list[kBlock];
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t m = overlapping(r, b0, std::min(end, b0 + kBlock), list);
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = list[q];
      const std::uint32_t a = r.A[i], b = r.B[i];
      r.touching[i] = pairs::sphere_sphere(r.pos[a], r.rad[a], r.pos[b], r.rad[b], r.geom[i]);
    }
  }
}

#if SS_LANES
// The same in lanes: the overlapping pairs' centres and radii gathered into one array per
// quantity, sphere_sphere's arithmetic over them 8 at a time (both sides of its one choice, the
// direction of coincident centres, computed and one picked), the results written back. Every
// operation is sphere_sphere's in its order (Eigen's (x + y) + z for the squared norm), so the
// bits are the same (tests/contact/sphere_lanes_test.cpp). Every listed pair overlaps: the first
// pass found it so by that same arithmetic and set its flag.
SS_LANES_TARGET void batch_sphere_sphere_lanes(const NarrowInput& in, ContactSet& s, std::size_t begin,
                                               std::size_t end) {
  const SphereRows r(in, s);
  constexpr std::size_t kBlock = 256;
  std::uint32_t list[kBlock];
  // Lanes: a - b, b, the radii; then the normal, the point, the overlap and R*.
  alignas(64) double dx[kBlock], dy[kBlock], dz[kBlock], bx[kBlock], by[kBlock], bz[kBlock];
  alignas(64) double ra[kBlock], rb[kBlock], ov[kBlock], re[kBlock];
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t m = overlapping(r, b0, std::min(end, b0 + kBlock), list);
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = list[q];
      const Vec3& ca = r.pos[r.A[i]];
      const Vec3& cb = r.pos[r.B[i]];
      const Vec3 d = ca - cb;
      dx[q] = d.x();
      dy[q] = d.y();
      dz[q] = d.z();
      bx[q] = cb.x();
      by[q] = cb.y();
      bz[q] = cb.z();
      ra[q] = r.rad[r.A[i]];
      rb[q] = r.rad[r.B[i]];
    }
    // In whole groups of 8 (pad_lanes): no pair takes a scalar remainder loop.
    const std::size_t m8 = pad_lanes(m, dx, dy, dz, bx, by, bz, ra, rb);
    for (std::size_t q0 = 0; q0 < m8; q0 += 8)
#pragma omp simd
    for (int j = 0; j < 8; ++j) {
      const std::size_t q = q0 + static_cast<std::size_t>(j);
      const double sum = ra[q] + rb[q];
      const double d2 = (dx[q] * dx[q] + dy[q] * dy[q]) + dz[q] * dz[q];
      const double dist = std::sqrt(d2);
      // Coincident centres: any direction is as good; take +z so the result is defined.
      const bool apart = dist > 1e-300;
      const double nx = apart ? dx[q] / dist : 0.0, ny = apart ? dy[q] / dist : 0.0,
                   nz = apart ? dz[q] / dist : 1.0;
      const double overlap = sum - dist;
      const double lever = rb[q] - 0.5 * overlap;
      ov[q] = overlap;
      re[q] = ra[q] * rb[q] / sum;
      bx[q] += nx * lever;
      by[q] += ny * lever;
      bz[q] += nz * lever;
      dx[q] = nx;
      dy[q] = ny;
      dz[q] = nz;
    }
    for (std::size_t q = 0; q < m; ++q) {
      ContactGeom& g = r.geom[list[q]];
      g.normal = Vec3(dx[q], dy[q], dz[q]);
      g.overlap = ov[q];
      g.point = Vec3(bx[q], by[q], bz[q]);
      g.r_eff = re[q];
    }
  }
}
#endif

}  // namespace pairs

namespace {

template <bool (*K)(const Vec3&, double, const Wall&, ContactGeom&)>
void batch_sphere_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const std::uint32_t* const A = s.a.data();
  const std::uint32_t* const B = s.b.data();
  const Vec3* const pos = in.elem_pos;
  const double* const rad = in.elem_radius;
  const Wall* const walls = in.walls;
  ContactGeom* const geom = s.geom.data();
  std::uint8_t* const touching = s.touching.data();
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = A[i];
    touching[i] = K(pos[a], rad[a], walls[B[i]], geom[i]);
  }
}

/// Sphere against a mesh wall: up to kMeshSlots contacts (a sphere in a valley or a corner meets
/// several faces), each in its own sub-contact slot.
constexpr int kMeshSlots = 4;

void batch_sphere_mesh(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  pairs::check_slot_batch<kMeshSlots>(s, begin, end, "sphere-mesh");
  for (std::size_t i = begin; i < end; i += kMeshSlots) {
    const std::uint32_t a = s.a[i];
    const Wall& w = in.walls[s.b[i]];
    ContactGeom c[kMeshSlots];
    const int n = mesh_sphere_contacts(*w.mesh, in.elem_pos[a] - w.origin, in.elem_radius[a], c, kMeshSlots);
    for (int k = 0; k < n; ++k) c[k].point += w.origin;
    // Slots follow the points in the body frame of the sphere's body.
    const std::uint32_t body = in.elem_body[a];
    pairs::assign_slots<kMeshSlots>(c, n, s, i, in.body_x[body], in.body_q[body].toRotationMatrix(),
                                    0.5 * in.elem_radius[a]);
  }
}

}  // namespace

void register_sphere_pairs(PairTable& t) {
  t.add_element_kind(kElemSphere, "sphere");
  // The vector kernel where the CPU has it (same bits, core/lanes.h).
  t.pp[kElemSphere][kElemSphere] =
#if SS_LANES
      cpu_has_lanes() ? &pairs::batch_sphere_sphere_lanes :
#endif
                      &pairs::batch_sphere_sphere_one;
  t.pp_name[kElemSphere][kElemSphere] = "sphere-sphere";
  t.pw[kElemSphere][kWallPanel] = &batch_sphere_wall<&pairs::sphere_panel>;
  t.pw_name[kElemSphere][kWallPanel] = "sphere-panel";
  t.pw[kElemSphere][kWallDisk] = &batch_sphere_wall<&pairs::sphere_disk>;
  t.pw_name[kElemSphere][kWallDisk] = "sphere-disk";
  t.pw[kElemSphere][kWallCylinder] = &batch_sphere_wall<&pairs::sphere_cylinder>;
  t.pw_name[kElemSphere][kWallCylinder] = "sphere-cylinder";
  t.pw[kElemSphere][kWallMesh] = &batch_sphere_mesh;
  t.pw_name[kElemSphere][kWallMesh] = "sphere-mesh";
  t.pw_slots[kElemSphere][kWallMesh] = kMeshSlots;
  t.pw_state[kElemSphere][kWallMesh] = pairs::kSlotState;
  t.pw_chunk[kElemSphere][kWallMesh] = 16 * kMeshSlots;
}

}  // namespace ss
