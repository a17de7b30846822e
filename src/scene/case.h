// A case, resolved: every value read and checked, the particle template built, the contact law
// and time step chosen. Nothing is simulated here (`shapestudy info` stops after this).
#pragma once

#include "core/config.h"
#include "shapes/shape.h"
#include "solver/simulation.h"
#include "solver/timestep.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ss {

/// What the command line adds on top of a case file.
struct CaseOverrides {
  std::string case_path;             ///< empty: the built-in case of the device
  std::string case_text;             ///< a case as TOML text instead of a file (e.g. a checkpoint's)
  std::string case_text_source;      ///< what case_text is, for messages
  std::string shape;                 ///< --shape
  std::string device;                ///< --device (I or II)
  std::int64_t seed = -1;            ///< --seed
  std::int64_t particles = -1;       ///< --particles
  bool no_scale = false;             ///< --no-scale
  std::vector<std::string> sets;     ///< --set key=value
  bool force = false;                ///< --force: accept dt above the stable step
};

struct RestCriterion {
  double speed = 0;           ///< m/s
  double check_interval = 0;  ///< s
};

struct CaseSetup {
  Config cfg;
  std::string device;         ///< "I" or "II"
  std::string shape;
  std::string label;
  std::uint64_t seed = 1;
  std::int64_t particles = 0;
  std::int64_t particles_full = 0;
  double scale = 1;           ///< device length factor
  ShapeTemplate tmpl;
  PhysicsOptions phys;
  TimeStepInfo ts;
  double dt = 0;
  RestCriterion rest;
  double settle_min_time = 0, settle_max_time = 0;
  double series_interval = 0;
  double checkpoint_interval = 0;
  double max_overlap_fraction = 0.25;
  double frame_interval = 0;    ///< simulated s between frames (0: none)
  bool frame_contacts = true;   ///< frames hold the touching contacts  ///< overlap / contact radius beyond which a run is unstable
  std::string case_source;    ///< file or built-in name
};

/// Loads the case (file or built-in), applies overrides, reads and checks every value, and
/// refuses unknown keys. The device-specific keys are read by the device (see devices.h), which
/// is done here too so that every error shows before anything runs.
CaseSetup resolve_case(const CaseOverrides& o);

/// Loads the raw configuration only (file or built-in, overrides applied).
Config load_case_config(const CaseOverrides& o);

}  // namespace ss
