#include "solver/timestep.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ss {

namespace {
// Tangent stiffness of a Hertz contact carrying force F: delta = (3F / (4 E* sqrt R))^(2/3),
// S = 2 E* sqrt(R delta).
double hertz_tangent(double e_star, double r, double f) {
  const double delta = std::pow(3.0 * f / (4.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  return 2.0 * e_star * std::sqrt(r * delta);
}
}  // namespace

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
  std::ostringstream how;
  if (law.normal == "linear") {
    ts.k_max = std::max(pp.kn, pw.kn);
    how << "linear k_n = " << ts.k_max << " N/m";
  } else {
    // Largest radius gives the stiffest contact at a given force; walls have R* = r.
    const double k1 = hertz_tangent(pp.e_star, 0.5 * rmax, reference_force);
    const double k2 = hertz_tangent(pw.e_star, rmax, reference_force);
    ts.k_max = std::max(k1, k2);
    how << "Hertz tangent stiffness at F = " << reference_force << " N: " << ts.k_max << " N/m";
  }
  ts.how = how.str();
  const double kn_ref = law.normal == "linear" ? pp.kn : ts.k_max;
  ts.dt_cr = std::sqrt(ts.mass / kn_ref);
  ts.dt_stable = std::sqrt(ts.m_eff / ts.k_max);
  if (law.rolling == "epsd") {
    // Rotational spring k_r = 2.25 k mu_r^2 R*^2 acting on the pair's rolling inertia (at least
    // I_min / 2 for two equal bodies): dt <= sqrt(i_r / k_r) with the same margin.
    double imin = 1e300;
    for (const auto& t : templates) imin = std::min(imin, t.inertia.minCoeff());
    const double kr_pp = 2.25 * ts.k_max * pp.mu_r * pp.mu_r * 0.25 * rmax * rmax;
    const double kr_pw = 2.25 * ts.k_max * pw.mu_r * pw.mu_r * rmax * rmax;
    const double dt_pp = kr_pp > 0 ? std::sqrt(0.5 * imin / kr_pp) : 1e300;
    const double dt_pw = kr_pw > 0 ? std::sqrt(imin / kr_pw) : 1e300;
    ts.dt_rolling = std::min(dt_pp, dt_pw);
    if (ts.dt_rolling < ts.dt_stable) {
      ts.dt_stable = ts.dt_rolling;
      ts.how += "; limited by the EPSD rolling stiffness";
    }
  }
  return ts;
}

}  // namespace ss
