// A contact law = one sub-model per slot, composed at compile time; the run picks one
// instantiation once (select_law) and calls it once per range of contacts per step: no virtual
// call and no allocation per contact.
#pragma once

#include "contact/contact_set.h"
#include "contact/law/params.h"
#include "contact/wall.h"
#include "core/config.h"
#include "core/types.h"

#include <string>
#include <vector>

namespace ss {

/// What the law needs of the bodies (read-only views into the world's arrays).
struct LawInput {
  const Vec3* body_x = nullptr;
  const Vec3* body_v = nullptr;
  const Vec3* body_w = nullptr;
  const double* body_mass = nullptr;
  /// Principal 1/I (rolling inertia: the largest 1/I); read only by a law with a rolling model,
  /// so a law without one may be given none (both paths keep to that).
  const Vec3* body_inv_inertia = nullptr;
  const std::uint32_t* elem_body = nullptr;
  const Wall* walls = nullptr;
  double dt = 0;
};

/// The choices of a law, as read from the case file.
struct LawChoice {
  std::string normal = "linear";       ///< linear | hertz
  std::string damping = "viscous";     ///< none | viscous
  std::string tangential = "spring";   ///< none | spring
  std::string rolling = "none";        ///< none | constant_torque | epsd
  /// History doubles per contact of this combination: the sum of the chosen sub-models' own
  /// sizes (law.cpp's model lists).
  int history_size() const;
  /// Whether the chosen rolling model makes a couple per contact (ContactSet::couple).
  bool has_couple() const;
  /// Printable description, e.g. "normal=linear damping=viscous tangential=spring".
  std::string describe() const;
};

/// Applies the law to the candidates [begin, end) of a set: reads geom/touching, writes force,
/// updates history. `wall_set`: b indexes walls (wall velocity, m* = m_a). Serial: the solver
/// hands ranges of a set to its threads (each row is independent of the others).
using LawFn = void (*)(const LawInput& in, const PairParams& p, ContactSet& s, bool wall_set,
                       std::size_t begin, std::size_t end);

/// How the law runs over a range of contacts: one contact at a time (`scalar`, every CPU), or in
/// lanes of 8 contacts with AVX-512 (`lanes`, where the CPU has it), with the same bits
/// (tests/contact/law_lanes_test.cpp). `automatic`: lanes where the CPU has them (cpu_has_lanes,
/// core/lanes.h).
enum class LawPath { automatic, scalar, lanes };
/// The path `automatic` stands for here; `lanes` where unavailable throws.
LawPath resolve_law_path(LawPath path);
/// A printable name of the path that runs (for `info` and the recorded pipeline).
const char* law_path_name(LawPath path);

/// The instantiation for a choice (throws for an unknown combination).
LawFn select_law(const LawChoice& c, LawPath path = LawPath::automatic);

// What the rest of the program asks of a law, each answered by the chosen sub-model (its hook in
// submodels.h): no other file compares model names.

/// Elastic energy stored in a contact of overlap delta: linear k_n delta^2 / 2, Hertz
/// 8/15 E* sqrt(R*) delta^(5/2) (the energy checks of a run).
double elastic_energy(const LawChoice& c, const PairParams& p, double delta, double r_eff);
/// Damping ratio of the viscous dashpot for restitution e, by the normal model's relation.
double damping_ratio_for(const LawChoice& c, double restitution);
/// Normal stiffness of a contact of effective radius r_eff carrying `force` (the time step's k).
double step_stiffness(const LawChoice& c, const PairParams& p, double r_eff, double force);
/// The stiffness of dt_cr = sqrt(M / K) given the particle pair's and the largest stiffness.
double critical_stiffness(const LawChoice& c, double k_particle, double k_max);
/// Whether the rolling model has a rotational spring (it limits the time step).
bool has_rolling_spring(const LawChoice& c);
/// That spring's stiffness for normal stiffness kn and effective radius r_eff (0 without one).
double rotational_stiffness(const LawChoice& c, const PairParams& p, double kn, double r_eff);
/// Reads what the chosen sub-models read of one material pair (`table`, e.g.
/// "contact.particle_particle") and of [contact] into p, and refuses a key that only a sub-model
/// the case did not choose reads, naming the models that read it.
void read_submodel_params(const LawChoice& c, Config& cfg, const std::string& table, PairParams& p);

/// A sub-model as the law's model lists declare it: name, history doubles, couple flag.
struct SubModelInfo {
  const char* name;
  int history;
  bool couple;
};
/// The sub-models of a slot ("normal", "damping", "tangential", "rolling").
const std::vector<SubModelInfo>& sub_models(const std::string& slot);

/// Allowed values per slot, for validation and messages.
const std::vector<std::string>& normal_models();
const std::vector<std::string>& damping_models();
const std::vector<std::string>& tangential_models();
const std::vector<std::string>& rolling_models();

}  // namespace ss
