// The one list of representations. Adding one: a folder in src/shapes/<name>/ (its geometry,
// its element kind, its prepare function), its kernels in src/contact/pairs/ with a register
// function, one line below, and tests. The solver does not change.
#include "contact/pair_table.h"
#include "contact/registry.h"
#include "shapes/clump/clump_shape.h"
#include "shapes/hull/hull_shape.h"
#include "shapes/levelset/levelset_shape.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/sphere/sphere_shape.h"

#include <algorithm>
#include <stdexcept>

namespace ss {

// The kernels' registrations (src/contact/pairs/*_pairs.cpp).
void register_sphere_pairs(PairTable& t);
void register_potential_pairs(PairTable& t);
void register_levelset_pairs(PairTable& t);
void register_hull_pairs(PairTable& t);

const std::vector<Representation>& representations() {
  static const std::vector<Representation> reps = {
      {"clump", "rigid union of spheres (TC105: the four given spheres)", &prepare_clump,
       &register_sphere_pairs},
      {"sphere", "one sphere per particle, equal volume by default (pair with rolling resistance)",
       &prepare_sphere, &register_sphere_pairs},
      {"potential", "rounded convex potential particle (Houlsby 2009): rounded hull of the spheres",
       &prepare_potential, &register_potential_pairs},
      {"levelset",
       "level set on an OpenVDB grid with surface nodes (Kawamoto 2016): the union of the spheres",
       &prepare_levelset, &register_levelset_pairs},
      {"hull", "exact convex hull of the particle, contacts through libccd: the hull of the spheres",
       &prepare_hull, &register_hull_pairs},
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

void PairTable::add_element_kind(ElemKind k, const char* name) {
  if (k >= kMaxElemKinds)
    throw std::logic_error(std::string("element kind ") + name + " = " + std::to_string(k) +
                           " is beyond the pair table (kMaxElemKinds = " + std::to_string(kMaxElemKinds) + ")");
  if (elem_name[k] && std::string(elem_name[k]) != name)
    throw std::logic_error(std::string("element kinds ") + elem_name[k] + " and " + name +
                           " share the value " + std::to_string(k) + ": give the new one the next free value");
  elem_name[k] = name;
}

const PairTable& pair_table() {
  static const PairTable table = [] {
    PairTable t;
    std::vector<void (*)(PairTable&)> done;
    for (const auto& r : representations()) {
      if (!r.register_pairs || std::find(done.begin(), done.end(), r.register_pairs) != done.end()) continue;
      r.register_pairs(t);
      done.push_back(r.register_pairs);
    }
    return t;
  }();
  return table;
}

void reset_kernel_counters() {
  for (const auto& c : pair_table().counters)
    if (c.reset) c.reset();
}

std::vector<std::pair<std::string, std::int64_t>> read_kernel_counters(std::string* warnings) {
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (const auto& c : pair_table().counters) {
    if (!c.read) continue;
    const auto v = c.read();
    for (std::size_t i = 0; i < c.names.size() && i < v.size(); ++i) {
      out.emplace_back(std::string(c.family) + "_" + c.names[i], static_cast<std::int64_t>(v[i]));
      if (warnings && c.warn_if_nonzero[i] && v[i] > 0)
        *warnings += std::string(c.family) + " kernels: " + std::to_string(v[i]) + " " + c.names[i] + "\n";
    }
  }
  return out;
}

const char* wall_kind_name(WallKind k) {
  switch (k) {
    case kWallPanel: return "panel";
    case kWallDisk: return "disk";
    case kWallCylinder: return "cylinder";
    case kWallMesh: return "mesh";
    default: return "?";
  }
}

}  // namespace ss
