// The certificate a pair of potentials proven apart keeps (pairs::PairApartCert) and the bound it
// gives after the bodies moved (pairs::pair_apart_bound): the bound must never exceed the
// certificate the solve would compute at the new poses, whatever the motion, and must say "kept"
// only where the solve's first test proves the pair apart again. Independently of the bound's
// arithmetic: the certificate at the new poses is computed from the posed potentials' values and
// gradients, and the solve is run.
#include "contact/pairs/potential_contact.h"
#include "core/config.h"
#include "shapes/potential/potential_shape.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>

namespace ss {
namespace {

Quat random_rotation(std::mt19937_64& g) {
  std::normal_distribution<double> n(0, 1);
  return Quat(n(g), n(g), n(g), n(g)).normalized();
}

Quat small_turn(std::mt19937_64& g, double angle) {
  std::uniform_real_distribution<double> U(-1, 1);
  return Quat(Eigen::AngleAxisd(angle * U(g), Vec3(U(g), U(g), U(g)).normalized()));
}

// The solve's certificate at (x, w): (1 - w) f_A + w f_B - |(1 - w) g_A + w g_B|^2 / (2 m).
double certificate(const pairs::WorldPotential& A, const pairs::WorldPotential& B, const Vec3& x,
                   double w, double m) {
  Vec3 ga, gb;
  const double fa = A.eval(x, &ga), fb = B.eval(x, &gb);
  return (1 - w) * fa + w * fb - ((1 - w) * ga + w * gb).squaredNorm() / (2 * m);
}

// A: the TC105 potential (4 planes); B: a rounded cube (6 planes) of another blend, so that the
// two sides' blends, Hessian bounds and sizes differ (a bound that mixed them up would fail).
TEST(PotentialCertificate, TheBoundNeverExceedsTheCertificateAndKeptPairsStayApart) {
  Config cfg = test::tc105_case("II");
  const ShapeTemplate t = build_potential(cfg);
  const PotentialGeometry& ga = t.geometry.as<PotentialGeometry>();
  const double La = ga.bound_radius;
  const double cd = 0.4 * La, cr = 0.2 * La;
  const PotentialGeometry gb = test::geometry(test::cube_spec(cd, cr, 0.05), 1.01 * (std::sqrt(3.0) * cd + cr));
  ASSERT_GT(ga.k, 0.0);  // the certificate needs a strongly convex blend
  ASSERT_GT(ga.hessian_bound, 0.0);
  ASSERT_GT(gb.hessian_bound, 0.0);
  ASSERT_NE(ga.k, gb.k);
  ASSERT_NE(ga.hessian_bound, gb.hessian_bound);
  const double L = std::max(La, gb.bound_radius), reach = La + gb.bound_radius;
  std::mt19937_64 g(17);
  std::uniform_real_distribution<double> U(0, 1);
  int certified = 0, tried = 0, kept = 0, not_kept = 0;
  for (int c = 0; c < 400; ++c) {
    // Two bodies whose bounding spheres overlap, somewhere away from the origin.
    const Vec3 xa = Vec3(0.1, -0.2, 0.3) + Vec3(U(g), U(g), U(g)) * L;
    const Vec3 dir = Vec3(U(g) - 0.5, U(g) - 0.5, U(g) - 0.5).normalized();
    const Vec3 xb = xa + dir * (reach * (0.6 + 0.38 * U(g)));
    const Mat3 Ra = random_rotation(g).toRotationMatrix(), Rb = random_rotation(g).toRotationMatrix();
    const pairs::WorldPotential A = pairs::posed_potential(ga, xa, Ra), B = pairs::posed_potential(gb, xb, Rb);
    // Solved once cold, then from its own warm start: a pair apart is proven so at the first test.
    pairs::PairWarm warm;
    pairs::PotentialStats st;
    ContactGeom cg;
    if (pairs::potential_pair(A, B, cg, warm, st)) continue;
    st = {};
    if (pairs::potential_pair(A, B, cg, warm, st) || !warm.certified) continue;
    ++certified;
    EXPECT_EQ(st.iterations, 1u);  // the first test
    pairs::PairApartCert cert;
    cert.yA = Ra.transpose() * (warm.x - xa);
    cert.gA = Ra.transpose() * warm.gA;
    cert.yB = Rb.transpose() * (warm.x - xb);
    cert.gB = Rb.transpose() * warm.gB;
    cert.fA = warm.fA;
    cert.fB = warm.fB;
    const double w = warm.w, m = 2.0 * ((1.0 - w) * ga.k + w * gb.k);
    // The bound at the poses it was taken at: the certificate itself, less the margin.
    const double at0 = pairs::pair_apart_bound(cert, warm.x, cert.yB, w, L, m, ga.hessian_bound,
                                               gb.hessian_bound, xa, Ra, Rb);
    EXPECT_LE(at0, 2 * m * (certificate(A, B, warm.x, w, m) - 1e-12 * L * L));
    // Moves of every size, each body on its own: translations up to s L, turns up to s radians;
    // and the worst case of the bound's first-order term (k = 4): A moved straight towards the
    // point (its value there falls at the rate |grad f_A|), B not at all.
    for (const double s : {1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3}) {
      for (int k = 0; k < 5; ++k) {
        ++tried;
        const bool worst = k == 4;
        const Vec3 xa2 = worst ? Vec3(xa + warm.gA.normalized() * (s * L))
                               : Vec3(xa + Vec3(U(g) - 0.5, U(g) - 0.5, U(g) - 0.5) * (2 * s * L));
        const Vec3 xb2 = worst ? xb : Vec3(xb + Vec3(U(g) - 0.5, U(g) - 0.5, U(g) - 0.5) * (2 * s * L));
        const Mat3 Ra2 = worst ? Ra : (small_turn(g, s) * Quat(Ra)).normalized().toRotationMatrix();
        const Mat3 Rb2 = worst ? Rb : (small_turn(g, s) * Quat(Rb)).normalized().toRotationMatrix();
        const pairs::WorldPotential A2 = pairs::posed_potential(ga, xa2, Ra2);
        const pairs::WorldPotential B2 = pairs::posed_potential(gb, xb2, Rb2);
        // The warm start's point follows B, as the kernel keeps it.
        const Vec3 x2 = xb2 + Rb2 * cert.yB;
        const Vec3 yB2 = Rb2.transpose() * (x2 - xb2);
        const double bound = pairs::pair_apart_bound(cert, x2, yB2, w, L, m, ga.hessian_bound,
                                                     gb.hessian_bound, xa2, Ra2, Rb2);
        const double real = 2 * m * (certificate(A2, B2, x2, w, m) - 1e-12 * L * L);
        ASSERT_LE(bound, real) << "case " << c << ", move " << s;
        // (The kernel tests the bounding spheres first, and a pair whose spheres are apart is
        // not solved: only the others are asked to the solve.)
        const bool spheres_apart = (xa2 - xb2).norm() >= reach;
        if (bound > 0 && !spheres_apart) {
          ++kept;
          // The solve from that warm start proves the pair apart at its first test.
          pairs::PairWarm w2;
          w2.x = x2;
          w2.w = w;
          pairs::PotentialStats st2;
          ContactGeom g2;
          EXPECT_FALSE(pairs::potential_pair(A2, B2, g2, w2, st2));
          EXPECT_EQ(st2.iterations, 1u);
          EXPECT_TRUE(w2.certified);
        } else if (!spheres_apart) {
          ++not_kept;
        }
      }
    }
  }
  std::cout << certified << " certified pairs, " << tried << " moves: " << kept << " kept, " << not_kept
            << " not\n";
  EXPECT_GT(certified, 100);
  EXPECT_GT(kept, tried / 4);
  EXPECT_GT(not_kept, tried / 10);
}

}  // namespace
}  // namespace ss
