// Parameters of one material pair (particle-particle or particle-wall), mixed once at setup.
#pragma once

namespace ss {

struct PairParams {
  // normal
  double kn = 0;          ///< linear normal stiffness, N/m
  double e_star = 0;      ///< Hertz effective modulus E*, Pa
  // damping
  double zeta = 0;        ///< damping ratio from restitution: -ln e / sqrt(pi^2 + ln^2 e)
  double restitution = 1; ///< the restitution coefficient it came from (for output)
  // tangential
  double kt_over_kn = 0;  ///< linear tangential stiffness ratio
  double g_star = 0;      ///< Mindlin effective shear modulus G*, Pa
  double mu = 0;          ///< Coulomb friction coefficient (static)
  // rolling
  double mu_r = 0;        ///< rolling friction coefficient (dimensionless, torque mu_r R* F_n)
  double eta_r = 0;       ///< EPSD rolling damping ratio (fraction of critical)
};

/// Damping ratio for restitution e in (0, 1]: zeta = -ln e / sqrt(pi^2 + ln^2 e). Exact for a
/// linear dashpot whose contact lasts the full half-period (attraction allowed).
double damping_ratio(double restitution);

/// Restitution of the linear spring-dashpot with damping ratio zeta when the contact ends as the
/// force reaches zero (no attractive force at the end of unloading), in closed form.
double restitution_no_attraction(double zeta);

/// The damping ratio for which that dashpot gives restitution e (inverse of the above): the
/// linear law uses it, so the restitution the case states is the one a collision shows.
double damping_ratio_no_attraction(double restitution);

}  // namespace ss
