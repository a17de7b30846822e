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
};

/// Damping ratio for restitution e in (0, 1]: zeta = -ln e / sqrt(pi^2 + ln^2 e).
double damping_ratio(double restitution);

}  // namespace ss
