// Critical and stable time steps.
//
// dt_cr = sqrt(M / K_n) is the paper's reference (M particle mass, K_n normal stiffness); the
// round robin reports dt / dt_cr. The stable step of our leapfrog is estimated from the stiffest
// contact and the smallest effective mass m_eff = 1 / (1/m + L^2 / I_min) (L: largest lever
// arm): a contact of stiffness k between two bodies of m_eff oscillates at
// omega = sqrt(2 k / m_eff), and the leapfrog is stable for omega dt < 2, i.e.
// dt < sqrt(2 m_eff / k); we take dt_stable = sqrt(m_eff / k), a factor sqrt(2) of margin for
// several simultaneous contacts. Equations: docs/models.md.
#pragma once

#include "contact/law/law.h"
#include "contact/law/params.h"
#include "shapes/shape.h"

#include <string>
#include <vector>

namespace ss {

struct TimeStepInfo {
  double mass = 0;        ///< smallest particle mass M, kg
  double m_eff = 0;       ///< smallest effective mass, kg
  double k_max = 0;       ///< stiffest contact stiffness used, N/m
  double dt_cr = 0;       ///< sqrt(M / K_n), the paper's reference
  double dt_stable = 0;   ///< our stability limit
  double dt_rolling = 0;  ///< limit from the rolling stiffness alone (EPSD), 0 when off
  std::string how;        ///< how k_max was obtained
};

/// `reference_force`: the force at which a Hertz contact's tangent stiffness is evaluated.
TimeStepInfo estimate_time_step(const std::vector<ShapeTemplate>& templates, const LawChoice& law,
                                const PairParams& pp, const PairParams& pw,
                                double reference_force);

}  // namespace ss
