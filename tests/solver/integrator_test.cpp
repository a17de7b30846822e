// Rigid-body integration of free bodies (no contacts, no gravity unless stated), against the
// mechanics of the torque-free rigid body: conservation of the world angular momentum
// L = R diag(I) R^T w and of the energy 1/2 w . L (computed here from q and w, not read from the
// integrator's own L), the intermediate-axis instability, the analytic precession of an
// axisymmetric body, the exact discrete trajectory of the leapfrog under a constant force, and the
// time reversibility of the DLM splitting.
#include "shapes/clump/clump_shape.h"
#include "shapes/potential/potential_shape.h"
#include "solver/integrator.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace {

using ss::Mat3;
using ss::Quat;
using ss::Vec3;

using ss::test::OneThread;

/// A template with one sphere element and given principal moments, anisotropic path.
ss::ShapeTemplate rigid_template(const Vec3& inertia) {
  ss::ShapeTemplate t;
  t.representation = "test";
  t.mass = 1e-5;
  t.inertia = inertia;
  t.isotropic = false;
  t.elements.push_back({ss::kElemSphere, Vec3::Zero(), 1e-3});
  t.bound_radius = t.lever_arm = 1e-3;
  return t;
}

/// World angular momentum from the orientation and the world angular velocity only:
/// L = R diag(I) R^T w.
Vec3 angular_momentum(const Quat& q, const Vec3& w, const Vec3& I) {
  const Mat3 R = q.toRotationMatrix();
  return R * I.cwiseProduct(R.transpose() * w);
}

/// Body-frame angular velocity R^T w.
Vec3 body_omega(const ss::World& w, std::uint32_t b) {
  return w.bodies.q[b].toRotationMatrix().transpose() * w.bodies.w[b];
}

const Quat kQ0 = Quat(Eigen::AngleAxisd(0.9, Vec3(1, -2, 3).normalized()));

// Torque-free asymmetric body spun about a general axis: |w| dt = 1e-3, 1e5 steps (16 turns).
// L (world) and the kinetic energy must stay at their initial values within 1e-6 relative.
TEST(Integrator, AsymmetricFreeBodyConservesAngularMomentumAndEnergy) {
  const OneThread one;
  const Vec3 I = Vec3(1, 2, 3) * 1e-9;
  ss::World w;
  const auto tm = w.add_template(rigid_template(I));
  const Vec3 w0 = Vec3(0.4, 0.7, -0.5) * 2.0;  // world, rad/s
  const std::uint32_t b = w.add_body(tm, Vec3::Zero(), kQ0, Vec3::Zero(), w0);
  w.dt = 1e-3 / w0.norm();
  const Vec3 L0 = angular_momentum(w.bodies.q[b], w.bodies.w[b], I);
  const double E0 = 0.5 * w.bodies.w[b].dot(L0);
  // Sanity of the initial state: L = R I R^T w0 by construction.
  ASSERT_LE((L0 - angular_momentum(kQ0, w0, I)).norm(), 1e-14 * L0.norm());
  double max_dl = 0, max_de = 0, min_w1 = 1e9, max_w1 = -1e9;
  for (int k = 0; k < 100000; ++k) {
    ss::integrate_bodies(w);
    const Vec3 L = angular_momentum(w.bodies.q[b], w.bodies.w[b], I);
    max_dl = std::max(max_dl, (L - L0).norm() / L0.norm());
    max_de = std::max(max_de, std::abs(0.5 * w.bodies.w[b].dot(L) - E0) / E0);
    const double w1 = body_omega(w, b).x();
    min_w1 = std::min(min_w1, w1);
    max_w1 = std::max(max_w1, w1);
  }
  EXPECT_LT(max_dl, 1e-6);
  EXPECT_LT(max_de, 1e-6);
  // The motion is not trivial: the body-frame angular velocity wanders a lot.
  EXPECT_GT(max_w1 - min_w1, 0.1 * w0.norm());
  EXPECT_NEAR(w.bodies.q[b].norm(), 1.0, 1e-14);
}

/// Largest and smallest body-frame angular velocity component k over n steps, starting from a
/// spin w0 about body axis k with a perturbation eps w0 on the two other axes.
std::pair<double, double> spin_about_axis(int k, int n) {
  const OneThread one;
  const Vec3 I = Vec3(1, 2, 3) * 1e-9;
  ss::World w;
  const auto tm = w.add_template(rigid_template(I));
  const double w0 = 10.0, eps = 1e-3;
  Vec3 wb = Vec3::Constant(eps * w0);
  wb[k] = w0;
  const std::uint32_t b =
      w.add_body(tm, Vec3::Zero(), kQ0, Vec3::Zero(), kQ0.toRotationMatrix() * wb);
  w.dt = 1e-3 / w0;
  double lo = 1e9, hi = -1e9;
  for (int s = 0; s < n; ++s) {
    ss::integrate_bodies(w);
    const double c = body_omega(w, b)[k];
    lo = std::min(lo, c);
    hi = std::max(hi, c);
  }
  return {lo, hi};
}

// Intermediate-axis theorem (Dzhanibekov effect): rotation about the middle principal axis is
// unstable; a 1e-3 perturbation grows at rate w0 sqrt((I2-I1)(I3-I2)/(I1 I3)) = w0/sqrt 3, so
// within w0 t = 30 the body flips and the body-frame component about that axis changes sign.
// About the smallest and the largest axes the motion is stable: the component stays ~ w0.
TEST(Integrator, IntermediateAxisInstability) {
  const OneThread one;
  const int n = 30000;  // w0 t = 30
  const auto mid = spin_about_axis(1, n);
  EXPECT_LT(mid.first, -0.5 * 10.0);  // flipped
  const auto small = spin_about_axis(0, n);
  EXPECT_GT(small.first, 0.999 * 10.0);
  const auto large = spin_about_axis(2, n);
  EXPECT_GT(large.first, 0.999 * 10.0);
}

// Torque-free axisymmetric body (I1 = I2 != I3): Euler's equations give w3 constant and
// (w1 + i w2)(t) = (w1 + i w2)(0) exp(i Omega t), Omega = (I3 - I1)/I1 w3. The unwrapped phase
// after t must be Omega t within 1e-3 of the total angle.
TEST(Integrator, AxisymmetricBodyPrecessesAtTheEulerRate) {
  const OneThread one;
  const Vec3 I = Vec3(2, 2, 3) * 1e-9;
  ss::World w;
  const auto tm = w.add_template(rigid_template(I));
  const Vec3 wb(9.0, 0.0, 30.0);
  const std::uint32_t b =
      w.add_body(tm, Vec3::Zero(), kQ0, Vec3::Zero(), kQ0.toRotationMatrix() * wb);
  w.dt = 1e-3 / wb.norm();
  const double omega = (I[2] - I[0]) / I[0] * wb.z();  // 15 rad/s
  const int n = static_cast<int>(std::round(30.0 / omega / w.dt));  // Omega t = 30 rad
  double phase = 0;
  Vec3 prev = body_omega(w, b);
  for (int k = 0; k < n; ++k) {
    ss::integrate_bodies(w);
    const Vec3 cur = body_omega(w, b);
    phase += std::atan2(prev.x() * cur.y() - prev.y() * cur.x(),
                        prev.x() * cur.x() + prev.y() * cur.y());
    prev = cur;
  }
  const double expected = omega * n * w.dt;
  EXPECT_NEAR(phase, expected, 1e-3 * expected);
  EXPECT_NEAR(prev.z(), wb.z(), 1e-3 * wb.z());
  EXPECT_NEAR(std::hypot(prev.x(), prev.y()), wb.x(), 1e-3 * wb.x());
}

// The TC105 clump (a regular tetrahedron of spheres: isotropic inertia, equal moments in the
// template) integrated by the isotropic fast path (exact rotation about w) and by the DLM path
// from the same spin: the two must give the same orientation. The splitting error of DLM on an
// isotropic body is O((w dt)^2) per radian turned: with |w| dt = 1e-4 and 1e4 steps (1 rad),
// ~1e-8, so 1e-6 is a real bound.
TEST(Integrator, IsotropicFastPathAgreesWithTheGeneralPath) {
  const OneThread one;
  ss::Config cfg = ss::test::tc105_case();
  ss::ShapeTemplate t = ss::build_clump(cfg);
  ASSERT_TRUE(t.isotropic);
  ASSERT_EQ(t.inertia.minCoeff(), t.inertia.maxCoeff());
  ss::ShapeTemplate tg = t;
  tg.isotropic = false;
  ss::World w;
  const auto ti = w.add_template(t), tgi = w.add_template(tg);
  const Vec3 w0(3.0, -4.0, 12.0);  // |w| = 13 rad/s
  const std::uint32_t a = w.add_body(ti, Vec3::Zero(), kQ0, Vec3::Zero(), w0);
  const std::uint32_t b = w.add_body(tgi, Vec3(0.1, 0, 0), kQ0, Vec3::Zero(), w0);
  ASSERT_TRUE(w.bodies.isotropic[a]);
  ASSERT_FALSE(w.bodies.isotropic[b]);
  w.dt = 1e-4 / w0.norm();
  for (int k = 0; k < 10000; ++k) ss::integrate_bodies(w);
  const Quat qa = w.bodies.q[a], qb = w.bodies.q[b];
  EXPECT_LT(qa.angularDistance(qb), 1e-6);
  // Both are the exact rotation of an isotropic body: about the fixed axis w0 by |w0| t.
  const Quat exact = Quat(Eigen::AngleAxisd(w0.norm() * 10000 * w.dt, w0.normalized())) * kQ0;
  EXPECT_LT(qa.angularDistance(exact), 1e-9);
  EXPECT_LT(qb.angularDistance(exact), 1e-6);
  EXPECT_LT((w.bodies.w[a] - w0).norm(), 1e-12 * w0.norm());
  EXPECT_LT((w.bodies.w[b] - w0).norm(), 1e-6 * w0.norm());
}

// Leapfrog under a constant force: v_k = v0 + k a dt, x_{k+1} = x_k + v_{k+1} dt, so after N
// steps (t = N dt) x_N = x0 + v0 t + a dt^2 N (N + 1) / 2 = x0 + v0 t + a t^2 / 2 + a t dt / 2:
// the continuous result plus the half-step offset a t dt / 2. Compared to 1e-12.
TEST(Integrator, ConstantForceGivesTheExactDiscreteLeapfrogTrajectory) {
  const OneThread one;
  ss::World w;
  const auto tm = w.add_template(ss::test::sphere_template(1e-3, 2500));
  const Vec3 x0(0.01, -0.02, 0.03), v0(0.3, 0.1, -0.2), f(2e-5, -1e-5, 5e-5);
  const std::uint32_t b = w.add_body(tm, x0, kQ0, v0);
  const double m = w.bodies.mass[b];
  const Vec3 a = f / m;
  w.bodies.f[b] = f;
  w.dt = 1e-4;
  const int n = 1000;
  for (int k = 0; k < n; ++k) ss::integrate_bodies(w);
  const double t = n * w.dt;
  const Vec3 x_exact = x0 + v0 * t + 0.5 * a * t * t + 0.5 * a * t * w.dt;
  const double scale = x0.norm() + (v0 * t).norm() + (0.5 * a * t * t).norm();
  EXPECT_LT((w.bodies.x[b] - x_exact).norm(), 1e-12 * scale);
  EXPECT_LT((w.bodies.v[b] - (v0 + a * t)).norm(), 1e-12 * (v0 + a * t).norm());
  // The offset is real: the continuous formula misses by a t dt / 2.
  EXPECT_GT((w.bodies.x[b] - (x0 + v0 * t + 0.5 * a * t * t)).norm(), 0.4 * (a * t * w.dt).norm());
  // No torque: the orientation has not moved.
  EXPECT_LT(w.bodies.q[b].angularDistance(kQ0), 1e-15);
}

// The same through a whole Simulation step with gravity: a = g.
TEST(Integrator, GravityInASimulationGivesTheDiscreteLeapfrogTrajectory) {
  const OneThread one;
  ss::World w;
  const auto tm = w.add_template(ss::test::sphere_template(1e-3, 2500));
  const Vec3 x0(0.0, 0.0, 1.0), v0(0.5, 0.0, 0.0), g(0, 0, -9.81);
  const std::uint32_t b = w.add_body(tm, x0, Quat::Identity(), v0);
  w.dt = 1e-5;
  ss::PhysicsOptions o;
  o.law.damping = "none";
  o.gravity = g;
  o.skin = 1e-4;
  ss::Simulation sim(w, o);
  const int n = 2000;
  sim.run_steps(n);
  const double t = n * w.dt;
  const Vec3 x_exact = x0 + v0 * t + 0.5 * g * t * t + 0.5 * g * t * w.dt;
  EXPECT_LT((w.bodies.x[b] - x_exact).norm(), 1e-12 * x0.norm());
  EXPECT_LT((w.bodies.v[b] - (v0 + g * t)).norm(), 1e-12 * (v0 + g * t).norm());
  EXPECT_NEAR(w.time, t, 1e-15);
}

// DLM is a palindromic composition of exact flows, each reversed by L -> -L, so it is
// time-reversible: Phi_h(q, -Lb') = (q0, -Lb0) where (q, Lb') = Phi_h(q0, Lb0). Large step
// (|w| h = 0.3) so the test is not trivially near the identity.
TEST(Integrator, DlmSplittingIsTimeReversible) {
  const OneThread one;
  const Vec3 inv_I = Vec3(1.0, 0.5, 1.0 / 3.0) * 1e9;
  const Quat q0 = kQ0;
  const Vec3 Lb0 = Vec3(0.7, -1.1, 0.4) * 1e-9;
  const double h = 0.3 / inv_I.cwiseProduct(Lb0).norm();
  Quat q = q0;
  Vec3 Lb = Lb0;
  ss::dlm_free_rotation(q, Lb, inv_I, h);
  ASSERT_GT(q.angularDistance(q0), 0.2);  // it did rotate
  // |Lb| is kept by each rotation, and the world L = R Lb too.
  EXPECT_NEAR(Lb.norm(), Lb0.norm(), 1e-14 * Lb0.norm());
  EXPECT_LT((q.toRotationMatrix() * Lb - q0.toRotationMatrix() * Lb0).norm(), 1e-14 * Lb0.norm());
  Lb = -Lb;
  ss::dlm_free_rotation(q, Lb, inv_I, h);
  EXPECT_LT(q.angularDistance(q0), 1e-12);
  EXPECT_LT((Lb + Lb0).norm(), 1e-12 * Lb0.norm());
}

// The rotation increment exp(phi) is as close to the true rotation as libm's sin and cos make
// it, on both sides of the angle (1/128) below which it takes cos and sin of |phi| / 2 from their
// series: cos within one unit in the last place of the long double value, the vector part s phi
// (two roundings, each up to half a unit of a relative size that spans a factor 2) within two,
// over angles from 1e-14 to 1 about random axes, in both ranges.
// Dropping the series' (a / 2)^4 term makes it 1e-11 off at the switch.
TEST(Integrator, RotationIncrementIsExactToTheLastPlace) {
  std::mt19937_64 g(3);
  std::normal_distribution<double> n(0, 1);
  auto ulps = [](double x, long double ref) {
    const double r = static_cast<double>(ref);
    const double ulp = std::nextafter(std::fabs(r), INFINITY) - std::fabs(r);
    return static_cast<double>(std::fabs(static_cast<long double>(x) - ref) / ulp);
  };
  double worst_c[2] = {0, 0}, worst_v[2] = {0, 0};  // [series, libm]
  int count[2] = {0, 0};
  for (int k = 0; k < 4000; ++k) {
    const double a = std::pow(10.0, -14.0 + 14.0 * (k / 3999.0));
    const Vec3 phi = a * Vec3(n(g), n(g), n(g)).normalized();
    const int r = a < 1.0 / 128 ? 0 : 1;
    ++count[r];
    const Quat q = ss::rotation_exp(phi);
    const long double al = std::sqrt(static_cast<long double>(phi.x()) * phi.x() +
                                     static_cast<long double>(phi.y()) * phi.y() +
                                     static_cast<long double>(phi.z()) * phi.z());
    const long double s = std::sin(al / 2) / al;
    worst_c[r] = std::max(worst_c[r], ulps(q.w(), std::cos(al / 2)));
    for (int i = 0; i < 3; ++i) worst_v[r] = std::max(worst_v[r], ulps(q.vec()[i], s * phi[i]));
    ASSERT_LT(std::fabs(q.norm() - 1.0), 3e-16) << "angle " << a;
  }
  EXPECT_GT(count[0], 1000);
  EXPECT_GT(count[1], 100);
  for (int r = 0; r < 2; ++r) {
    std::printf("%s: worst cos %.3f, worst vector part %.3f units in the last place\n",
                r == 0 ? "series" : "libm", worst_c[r], worst_v[r]);
    EXPECT_LE(worst_c[r], 1.0) << r;
    EXPECT_LE(worst_v[r], 2.0) << r;
  }
  // At no angle at all: the identity.
  const Quat id = ss::rotation_exp(Vec3::Zero());
  EXPECT_EQ(id.w(), 1.0);
  EXPECT_EQ(id.vec(), Vec3::Zero());
}

// The rotation matrix kept per body (BodyArrays::R) is q's, bit for bit, after add_body, every
// step and update_elements, for each kind of body the integrator treats apart: a point sphere
// (none kept: NaN), a clump (isotropic, elements off the centre), a potential cube (isotropic, one
// non-sphere element at the centre: its kernels need the matrix though its element does not) and
// an anisotropic body.
TEST(Integrator, KeptRotationMatricesAreTheOrientations) {
  const OneThread one;
  ss::World w;
  const auto ts = w.add_template(ss::test::sphere_template(1e-3, 1000));
  const auto tc = w.add_template(ss::test::clump_template({Vec3(-5e-4, 0, 0), Vec3(5e-4, 0, 0)},
                                                          {6e-4, 6e-4}, 1000));
  const auto tp = w.add_template(
      ss::potential_template(ss::test::cube_spec(2e-3, 0.5e-3, 0.05), 1000.0, 1e-3, 1e-6, {}));
  const auto ta = w.add_template(rigid_template(Vec3(1, 2, 3) * 1e-9));
  std::vector<std::uint32_t> b;
  for (auto t : {ts, tc, tp, ta})
    b.push_back(w.add_body(t, Vec3(0.01 * static_cast<double>(b.size()), 0, 0), kQ0, Vec3::Zero(), Vec3(30, -20, 50)));
  ASSERT_FALSE(ss::keeps_rotation(w.bodies, w.elems.local, w.elems.kind, b[0]));
  ASSERT_TRUE(w.bodies.isotropic[b[2]]);  // the cube takes the isotropic one-element path
  auto check = [&](const char* when) {
    EXPECT_TRUE(w.bodies.R[b[0]].array().isNaN().all()) << when;
    for (std::size_t k = 1; k < b.size(); ++k)
      EXPECT_TRUE(w.bodies.R[b[k]] == w.bodies.q[b[k]].toRotationMatrix()) << when << ", body " << k;
  };
  check("after add_body");
  w.dt = 1e-5;
  for (int s = 0; s < 200; ++s) ss::step_bodies(w, {}, nullptr, nullptr);
  EXPECT_GT(w.bodies.q[b[2]].angularDistance(kQ0), 0.05);  // they did turn
  check("after 200 steps");
  for (auto i : b) {
    w.bodies.q[i] = Quat(Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized()));
    w.update_elements(i);
  }
  check("after update_elements");
}

}  // namespace
