// One line per representation. Adding one: a folder in src/shapes/, its builder, a line here,
// its pair kernels registered in src/contact/register_all.cpp, and tests.
#include "shapes/clump/clump_shape.h"
#include "shapes/hull/hull_shape.h"
#include "shapes/levelset/levelset_shape.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/registry.h"
#include "shapes/sphere/sphere_shape.h"

namespace ss {

const std::vector<Representation>& representations() {
  static const std::vector<Representation> reps = {
      {"clump", "rigid union of spheres (TC105: the four given spheres)", &prepare_clump},
      {"sphere", "one sphere per particle, equal volume by default (pair with rolling resistance)",
       &prepare_sphere},
      {"potential", "rounded convex potential particle (Houlsby 2009): rounded hull of the spheres",
       &prepare_potential},
      {"levelset",
       "level set on an OpenVDB grid with surface nodes (Kawamoto 2016): the union of the spheres",
       &prepare_levelset},
      {"hull", "exact convex hull of the particle, contacts through libccd: the hull of the spheres",
       &prepare_hull},
  };
  return reps;
}

const Representation* find_representation(const std::string& name) {
  for (const auto& r : representations())
    if (name == r.name) return &r;
  return nullptr;
}

std::vector<std::string> representation_names() {
  std::vector<std::string> out;
  for (const auto& r : representations()) out.emplace_back(r.name);
  return out;
}

}  // namespace ss
