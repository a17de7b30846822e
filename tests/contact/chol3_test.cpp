// The inline 3x3 Cholesky of the potential kernels (core/chol3.h) against Eigen's LLT, which it
// replaces: the same success flag, and the same solution bit for bit where no fused multiply-add
// is compiled in (to round-off otherwise), on random symmetric positive definite matrices over
// twelve decades of scale, nearly singular ones (the Hessian of a flat potential with one active
// plane plus a small sphere blend), indefinite ones and ones holding NaN.
#include "core/chol3.h"
#include "support/test_util.h"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace ss {
namespace {

using test::same_bits;

void expect_like_eigen(const Mat3& H, const Vec3& b, int& solved) {
  const Eigen::LLT<Mat3> llt(H);
  const Chol3 c(H);
  ASSERT_EQ(c.ok, llt.info() == Eigen::Success) << H;
  if (!c.ok) return;
  ++solved;
  const Vec3 xe = llt.solve(b), xc = c.solve(b);
  for (int i = 0; i < 3; ++i) {
#ifdef __FMA__
    EXPECT_NEAR(xc[i], xe[i], 1e-9 * xe.norm() + 1e-300) << H;
#else
    EXPECT_TRUE(same_bits(xc[i], xe[i]) || (std::isnan(xc[i]) && std::isnan(xe[i])))
        << "component " << i << ": " << xc[i] << " against Eigen's " << xe[i] << "\n" << H;
#endif
  }
}

TEST(Chol3, MatchesEigenOnRandomPositiveDefiniteMatrices) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), e(-6.0, 6.0);
  int solved = 0;
  for (int t = 0; t < 20000; ++t) {
    Mat3 A;
    for (int i = 0; i < 9; ++i) A(i) = u(rng);
    const double scale = std::pow(10.0, e(rng));
    const Mat3 H = scale * (A * A.transpose() + 1e-3 * Mat3::Identity());
    const Vec3 b(u(rng), u(rng), u(rng));
    expect_like_eigen(H, b, solved);
    // The solution solves the system (the factorisation is right, not only like Eigen's).
    const Chol3 c(H);
    ASSERT_TRUE(c.ok);
    EXPECT_LE((H * c.solve(b) - b).norm(), 1e-8 * b.norm()) << H;
  }
  EXPECT_EQ(solved, 20000);
}

TEST(Chol3, MatchesEigenOnNearlySingularAndIndefiniteMatrices) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int solved = 0, refused = 0;
  for (int t = 0; t < 20000; ++t) {
    Vec3 n(u(rng), u(rng), u(rng));
    n.normalize();
    Mat3 H;
    switch (t % 4) {
      case 0:  // one active plane and a tiny blend: condition number up to 1e12
        H = 2.0 * (n * n.transpose()) + 2.0 * std::pow(10.0, -12.0 * (u(rng) + 1.0) / 2.0) * Mat3::Identity();
        break;
      case 1:  // rank one or two, no blend: Eigen may accept or refuse on round-off
        H = n * n.transpose();
        if (t % 8 == 1) {
          Vec3 m(u(rng), u(rng), u(rng));
          H += m.normalized() * m.normalized().transpose();
        }
        break;
      case 2: {  // indefinite
        H = n * n.transpose() - 0.5 * Mat3::Identity() * std::abs(u(rng));
        break;
      }
      default: {  // a NaN somewhere in the lower triangle
        Mat3 A;
        for (int i = 0; i < 9; ++i) A(i) = u(rng);
        H = A * A.transpose() + Mat3::Identity();
        const int i = static_cast<int>(rng() % 3), j = static_cast<int>(rng() % 3);
        H(std::max(i, j), std::min(i, j)) = std::numeric_limits<double>::quiet_NaN();
        break;
      }
    }
    const Vec3 b(u(rng), u(rng), u(rng));
    const int before = solved;
    expect_like_eigen(H, b, solved);
    refused += solved == before;
  }
  // Both outcomes occur, so both branches of the comparison were exercised.
  EXPECT_GT(solved, 5000);
  EXPECT_GT(refused, 2000);
}

}  // namespace
}  // namespace ss
