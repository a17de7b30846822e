// The geometry of one contact, as the narrow phase hands it to the contact law.
// Convention: the normal n points from B to A, so a positive normal force pushes A along +n.
#pragma once

#include "core/types.h"

namespace ss {

struct ContactGeom {
  Vec3 normal = Vec3::UnitZ();  ///< unit, from B to A
  Vec3 point = Vec3::Zero();    ///< contact point, world frame (middle of the overlap)
  double overlap = 0;           ///< > 0 when touching
  double r_eff = 0;             ///< effective radius of curvature R* (Hertz, rolling)
};

}  // namespace ss
