// Batch kernels of the sphere element: sphere-sphere and sphere against each wall kind.
#include "contact/pair_table.h"
#include "contact/pairs/sphere_sphere.h"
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

}  // namespace

void register_sphere_pairs(PairTable& t) {
  t.elem_name[kElemSphere] = "sphere";
  t.pp[kElemSphere][kElemSphere] = &batch_sphere_sphere;
  t.pp_name[kElemSphere][kElemSphere] = "sphere-sphere";
  t.pw[kElemSphere][kWallPanel] = &batch_sphere_wall<&pairs::sphere_panel>;
  t.pw_name[kElemSphere][kWallPanel] = "sphere-panel";
  t.pw[kElemSphere][kWallDisk] = &batch_sphere_wall<&pairs::sphere_disk>;
  t.pw_name[kElemSphere][kWallDisk] = "sphere-disk";
  t.pw[kElemSphere][kWallCylinder] = &batch_sphere_wall<&pairs::sphere_cylinder>;
  t.pw_name[kElemSphere][kWallCylinder] = "sphere-cylinder";
}

}  // namespace ss
