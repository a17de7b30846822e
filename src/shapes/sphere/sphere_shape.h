// Single sphere per particle (group 14's approach): by default the sphere of the reference
// particle's volume (TC105: r = 4.2995 mm), so mass and weight match.
#pragma once

#include <functional>

#include "core/config.h"
#include "shapes/shape.h"

namespace ss {

/// Builds the sphere template from [shape.sphere] (radius 0 = equal volume to the reference).
ShapeTemplate build_sphere(Config& cfg);
/// Reads and checks the same keys without building; returns the builder (registry.h).
std::function<ShapeTemplate()> prepare_sphere(Config& cfg);

}  // namespace ss
