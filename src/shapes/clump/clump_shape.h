// Multi-sphere clump: a rigid union of spheres. Mass properties are those of the union (overlaps
// counted once), not the sum of the members: summing the four TC105 spheres gives 50 % too much
// mass and 21 % too much inertia.
#pragma once

#include <functional>

#include "core/config.h"
#include "shapes/shape.h"

namespace ss {

/// Builds the clump template from [shape.clump] (and [particle] for the reference spheres).
ShapeTemplate build_clump(Config& cfg);
/// Reads and checks the same keys without building; returns the builder (registry.h).
std::function<ShapeTemplate()> prepare_clump(Config& cfg);

}  // namespace ss
