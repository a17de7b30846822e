// How a contact sub-model reads its own parameters from a case: keys of a material-pair table
// (contact.particle_particle, contact.particle_wall) and law-wide keys of [contact]. Each
// sub-model's `read` asks for what it uses (src/contact/law/submodels.h); the same reader in probe
// mode reads nothing and only records the keys a model would ask for, so a key that belongs to a
// sub-model the case did not choose is refused with the model that reads it (law.cpp).
#pragma once

#include "core/config.h"

#include <string>
#include <vector>

namespace ss {

class ModelReader {
 public:
  /// Reads from cfg; `pair_table` is the material pair's table ("contact.particle_particle").
  ModelReader(Config& cfg, std::string pair_table) : cfg_(&cfg), pair_(std::move(pair_table)) {}
  /// Probe: records the keys asked for, returns 0 for every value.
  explicit ModelReader(std::string pair_table) : pair_(std::move(pair_table)) {}

  /// A required number of the pair table.
  double pair_number(const std::string& key, Bounds b, const std::string& unit = "") {
    const std::string k = pair_ + "." + key;
    keys_.push_back(k);
    return cfg_ ? cfg_->number(k, b, unit) : 0.0;
  }
  /// A number of [contact] with a default.
  double law_number(const std::string& key, double def, Bounds b, const std::string& unit = "") {
    const std::string k = "contact." + key;
    keys_.push_back(k);
    return cfg_ ? cfg_->number(k, def, b, unit) : def;
  }
  /// Full keys asked for so far.
  const std::vector<std::string>& keys() const { return keys_; }

 private:
  Config* cfg_ = nullptr;
  std::string pair_;
  std::vector<std::string> keys_;
};

}  // namespace ss
