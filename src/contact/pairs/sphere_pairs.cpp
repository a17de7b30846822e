// Batch kernels of the sphere element: sphere-sphere and sphere against each wall kind.
#include "contact/pair_table.h"
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/sphere_wall.h"

namespace ss {

namespace {

void batch_sphere_sphere(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    s.touching[i] = pairs::sphere_sphere(in.elem_pos[a], in.elem_radius[a], in.elem_pos[b],
                                         in.elem_radius[b], s.geom[i]);
  }
}

template <bool (*K)(const Vec3&, double, const Wall&, ContactGeom&)>
void batch_sphere_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = s.a[i];
    s.touching[i] = K(in.elem_pos[a], in.elem_radius[a], in.walls[s.b[i]], s.geom[i]);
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
