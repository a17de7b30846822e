// The representations a case can name with --shape. Each registers here once.
#pragma once

#include "core/config.h"
#include "shapes/shape.h"

#include <string>
#include <vector>

namespace ss {

struct Representation {
  const char* name;     ///< value of --shape / run.shape
  const char* summary;  ///< one line for --help and `info`
  ShapeTemplate (*build)(Config& cfg);
};

/// All registered representations (src/shapes/register_all.cpp).
const std::vector<Representation>& representations();
/// The representation called `name`, or nullptr.
const Representation* find_representation(const std::string& name);
/// Names, for messages.
std::vector<std::string> representation_names();

}  // namespace ss
