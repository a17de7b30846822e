// The representations a case can name with --shape. Each is one descriptor, one line in
// src/contact/register_all.cpp: its name, how it builds its template from its own case table, and
// the registration of its element kind's pair kernels (with their counters). Nothing else names a
// representation: the case reads the list, the pair table calls the registrations.
#pragma once

#include "contact/pair_table.h"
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
  /// the chosen one, once per case (its trials share the template).
  TemplateBuilder (*prepare)(Config& cfg);
  /// Registers the kernels of the element kind the representation's bodies are made of (a kind
  /// several representations share, the sphere, names the same function: it runs once).
  void (*register_pairs)(PairTable& t);
};

/// All registered representations (src/contact/register_all.cpp).
const std::vector<Representation>& representations();
/// The representation called `name`, or nullptr.
const Representation* find_representation(const std::string& name);
/// Names, for messages.
std::vector<std::string> representation_names();

}  // namespace ss
