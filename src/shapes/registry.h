// The representations a case can name with --shape. Each registers here once.
#pragma once

#include "core/config.h"
#include "shapes/shape.h"

#include <functional>
#include <string>
#include <vector>

namespace ss {

/// Builds a template from what `prepare` read (the expensive part: hulls, grids, cubature).
using TemplateBuilder = std::function<ShapeTemplate()>;

struct Representation {
  const char* name;     ///< value of --shape / run.shape
  const char* summary;  ///< one line for --help and `info`
  /// Reads and checks every key the representation uses (its table shape.<name>, [particle]),
  /// building nothing: a bad key or value is a ConfigError here. The case reads every
  /// representation's table this way, so that a typo in any of them is caught, and builds only
  /// the chosen one.
  TemplateBuilder (*prepare)(Config& cfg);
};

/// All registered representations (src/shapes/register_all.cpp).
const std::vector<Representation>& representations();
/// The representation called `name`, or nullptr.
const Representation* find_representation(const std::string& name);
/// Names, for messages.
std::vector<std::string> representation_names();

}  // namespace ss
