// One registration call per element kind. Adding a representation with a new element kind means
// one more line here; the solver does not change.
#include "contact/pair_table.h"

namespace ss {

const PairTable& pair_table() {
  static const PairTable table = [] {
    PairTable t;
    register_sphere_pairs(t);
    register_potential_pairs(t);
    register_levelset_pairs(t);
    register_hull_pairs(t);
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
