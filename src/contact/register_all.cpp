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
    return t;
  }();
  return table;
}

const char* wall_kind_name(WallKind k) {
  switch (k) {
    case kWallPanel: return "panel";
    case kWallDisk: return "disk";
    case kWallCylinder: return "cylinder";
    default: return "?";
  }
}

}  // namespace ss
