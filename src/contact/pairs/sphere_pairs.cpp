// Batch kernels of the sphere element: sphere-sphere and sphere against each wall kind.
#include "contact/pair_table.h"
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/slots.h"
#include "contact/pairs/sphere_wall.h"

#include <algorithm>

namespace ss {

namespace {

// The array pointers are taken into locals first: a store to `touching` (bytes, which may alias
// anything) would otherwise make the compiler reload every vector's data pointer per candidate.
void batch_sphere_sphere(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const std::uint32_t* const A = s.a.data();
  const std::uint32_t* const B = s.b.data();
  const Vec3* const pos = in.elem_pos;
  const double* const rad = in.elem_radius;
  ContactGeom* const geom = s.geom.data();
  std::uint8_t* const touching = s.touching.data();
  // In blocks: first which candidates overlap (no data-dependent branch; most do not), then the
  // geometry of those that do, by the same function as always (identical results).
  constexpr std::size_t kBlock = 256;
  std::uint32_t list[kBlock];
  for (std::size_t b0 = begin; b0 < end; b0 += kBlock) {
    const std::size_t b1 = std::min(end, b0 + kBlock);
    std::size_t m = 0;
    for (std::size_t i = b0; i < b1; ++i) {
      const std::uint32_t a = A[i], b = B[i];
      const Vec3 d = pos[a] - pos[b];
      const double sum = rad[a] + rad[b];
      const bool t = d.squaredNorm() < sum * sum;
      touching[i] = t;
      list[m] = static_cast<std::uint32_t>(i);
      m += t;
    }
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = list[q];
      const std::uint32_t a = A[i], b = B[i];
      touching[i] = pairs::sphere_sphere(pos[a], rad[a], pos[b], rad[b], geom[i]);
    }
  }
}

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
  t.pp[kElemSphere][kElemSphere] = &batch_sphere_sphere;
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
