#include "solver/timestep.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ss {

TimeStepInfo estimate_time_step(const std::vector<ShapeTemplate>& templates, const LawChoice& law,
                                const PairParams& pp, const PairParams& pw,
                                double reference_force) {
  TimeStepInfo ts;
  ts.mass = 1e300;
  ts.m_eff = 1e300;
  double rmax = 0;
  for (const auto& t : templates) {
    ts.mass = std::min(ts.mass, t.mass);
    ts.m_eff = std::min(ts.m_eff, t.effective_mass());
    for (const auto& e : t.elements) rmax = std::max(rmax, e.radius);
  }
  // The stiffest contact at the reference force: the largest radius gives the stiffest Hertz
  // contact at a given force; walls have R* = r. The normal model answers (law.h).
  const double k_pp = step_stiffness(law, pp, 0.5 * rmax, reference_force);
  const double k_pw = step_stiffness(law, pw, rmax, reference_force);
  ts.k_max = std::max(k_pp, k_pw);
  std::ostringstream how;
  how << "contact.normal = " << law.normal << ": the stiffest contact at F = " << reference_force
      << " N has k = " << ts.k_max << " N/m";
  ts.how = how.str();
  ts.dt_cr = std::sqrt(ts.mass / critical_stiffness(law, pp.kn, ts.k_max));
  ts.dt_stable = std::sqrt(ts.m_eff / ts.k_max);
  if (has_rolling_spring(law)) {
    // Rotational spring k_r (EPSD: 2.25 k mu_r^2 R*^2) acting on the pair's rolling inertia (at
    // least I_min / 2 for two equal bodies): dt <= sqrt(i_r / k_r) with the same margin.
    double imin = 1e300;
    for (const auto& t : templates) imin = std::min(imin, t.inertia.minCoeff());
    const double kr_pp = rotational_stiffness(law, pp, ts.k_max, 0.5 * rmax);
    const double kr_pw = rotational_stiffness(law, pw, ts.k_max, rmax);
    const double dt_pp = kr_pp > 0 ? std::sqrt(0.5 * imin / kr_pp) : 1e300;
    const double dt_pw = kr_pw > 0 ? std::sqrt(imin / kr_pw) : 1e300;
    ts.dt_rolling = std::min(dt_pp, dt_pw);
    if (ts.dt_rolling < ts.dt_stable) {
      ts.dt_stable = ts.dt_rolling;
      ts.how += "; limited by the rolling stiffness (contact.rolling = " + law.rolling + ")";
    }
  }
  return ts;
}

}  // namespace ss
