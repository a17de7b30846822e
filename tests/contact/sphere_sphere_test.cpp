// Sphere-sphere contact: the narrow-phase kernel (geometry) and the force it produces through the
// contact law (linear normal spring, tangential spring with Coulomb cap). Every expected value is
// computed here by hand from the definitions: overlap delta = ra + rb - |ca - cb|, normal from B
// to A, contact point in the middle of the overlap, R* = ra rb / (ra + rb), F_n = k_n delta,
// tangential spring xi += v_t dt with F_t = -k_t xi capped at mu F_n, torque = arm x F.
#include "contact/contact_set.h"
#include "contact/law/law.h"
#include "contact/pairs/sphere_sphere.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using ss::ContactGeom;
using ss::Mat3;
using ss::Quat;
using ss::Vec3;
using ss::pairs::sphere_sphere;

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

// ------------------------------------------------------------------------------ geometry

// Spheres in contact exactly when |ca - cb| < ra + rb: at distance ra + rb (exactly
// representable here: 1.5 + 0.5 = 2) they only touch and there is no contact; a hair closer
// there is, with overlap ra + rb - d.
TEST(SphereSphere, TouchingIsNoContactSlightlyCloserIs) {
  ContactGeom g;
  const double ra = 1.5, rb = 0.5;
  EXPECT_FALSE(sphere_sphere(Vec3(2.0, 0, 0), ra, Vec3::Zero(), rb, g));
  EXPECT_FALSE(sphere_sphere(Vec3(0, 0, 2.0 * (1 + 1e-12)), ra, Vec3::Zero(), rb, g));
  const double d = 2.0 * (1 - 1e-9);
  ASSERT_TRUE(sphere_sphere(Vec3(0, d, 0), ra, Vec3::Zero(), rb, g));
  EXPECT_NEAR(g.overlap, 2.0 - d, 1e-15);
  EXPECT_GT(g.overlap, 0.0);
  expect_vec_near(g.normal, Vec3::UnitY(), 1e-15);
}

// Unequal radii along a general direction: delta = ra + rb - d, n = (ca - cb)/d, the point is
// the middle of the segment between the two surface points cb + rb n and ca - ra n, i.e.
// cb + n (rb - delta / 2), and R* = ra rb / (ra + rb).
TEST(SphereSphere, UnequalRadiiOverlapNormalPointAndEffectiveRadius) {
  const double ra = 2e-3, rb = 1e-3;
  const Vec3 cb(0.1, -0.2, 0.3);
  const Vec3 n = Vec3(2, -3, 6) / 7.0;  // unit: 4 + 9 + 36 = 49
  const double d = 2.5e-3;
  const Vec3 ca = cb + d * n;
  ContactGeom g;
  ASSERT_TRUE(sphere_sphere(ca, ra, cb, rb, g));
  EXPECT_NEAR(g.overlap, 0.5e-3, 1e-15);
  expect_vec_near(g.normal, n, 1e-12);
  EXPECT_NEAR(g.normal.norm(), 1.0, 1e-15);
  const Vec3 surf_b = cb + rb * n, surf_a = ca - ra * n;
  expect_vec_near(g.point, 0.5 * (surf_a + surf_b), 1e-15);
  expect_vec_near(g.point, cb + 0.75e-3 * n, 1e-15);
  EXPECT_NEAR(g.r_eff, 2.0e-3 / 3.0, 1e-18);
}

// Exchanging A and B flips the normal (it points from B to A) and keeps overlap, point and R*.
TEST(SphereSphere, SwappingAAndBFlipsTheNormalAndKeepsThePoint) {
  const Vec3 ca(0.3e-3, 0.1e-3, -0.2e-3), cb(1.9e-3, -0.4e-3, 0.5e-3);
  const double ra = 1.2e-3, rb = 0.7e-3;
  ContactGeom ab, ba;
  ASSERT_TRUE(sphere_sphere(ca, ra, cb, rb, ab));
  ASSERT_TRUE(sphere_sphere(cb, rb, ca, ra, ba));
  expect_vec_near(ba.normal, -ab.normal, 1e-15);
  expect_vec_near(ba.point, ab.point, 1e-18);
  EXPECT_NEAR(ba.overlap, ab.overlap, 1e-18);
  EXPECT_NEAR(ba.r_eff, ab.r_eff, 1e-18);
  // And the point agrees with the hand-computed middle of the overlap.
  const double d = (ca - cb).norm();
  const Vec3 n = (ca - cb) / d;
  EXPECT_NEAR(ab.overlap, ra + rb - d, 1e-15);
  expect_vec_near(ab.point, 0.5 * ((cb + rb * n) + (ca - ra * n)), 1e-15);
}

// Objectivity: a rigid motion x -> R x + t of both spheres keeps the overlap and R*, rotates the
// normal (n -> R n) and moves the point with the bodies (p -> R p + t).
TEST(SphereSphere, RigidMotionKeepsOverlapAndRotatesNormal) {
  const Vec3 ca(0.4e-3, -0.3e-3, 0.2e-3), cb(-0.5e-3, 0.6e-3, -0.1e-3);
  const double ra = 0.9e-3, rb = 0.6e-3;
  const Mat3 R = Eigen::AngleAxisd(1.234, Vec3(1, 2, -2).normalized()).toRotationMatrix();
  const Vec3 t(0.05, -0.02, 0.3);
  ContactGeom g0, g1;
  ASSERT_TRUE(sphere_sphere(ca, ra, cb, rb, g0));
  ASSERT_TRUE(sphere_sphere(R * ca + t, ra, R * cb + t, rb, g1));
  EXPECT_NEAR(g1.overlap, g0.overlap, 1e-15);
  EXPECT_NEAR(g1.r_eff, g0.r_eff, 1e-18);
  expect_vec_near(g1.normal, R * g0.normal, 1e-12);
  expect_vec_near(g1.point, R * g0.point + t, 1e-15);
}

// Coincident centres have no defined direction; the kernel must still return a finite unit
// normal, the full overlap ra + rb, and a finite point.
TEST(SphereSphere, CoincidentCentresGiveAFiniteResult) {
  const Vec3 c(1e-3, 2e-3, 3e-3);
  ContactGeom g;
  ASSERT_TRUE(sphere_sphere(c, 1e-3, c, 2e-3, g));
  EXPECT_TRUE(g.normal.allFinite());
  EXPECT_NEAR(g.normal.norm(), 1.0, 1e-15);
  EXPECT_NEAR(g.overlap, 3e-3, 1e-18);
  EXPECT_TRUE(g.point.allFinite());
  EXPECT_LE((g.point - c).norm(), 2e-3);
}

// ------------------------------------------------------------------------------ law, directly

/// A one-candidate contact set between element 0 (body 0) and element 1 (body 1), with the
/// body state needed by the law. Bodies sit at xa, xb; velocities and spins are given.
struct TwoBodyLaw {
  std::vector<Vec3> x, v, w;
  std::vector<double> m;
  std::vector<std::uint32_t> elem_body{0, 1};
  ss::ContactSet s;
  ss::LawFn law;
  double dt = 1e-6;

  TwoBodyLaw(const ss::LawChoice& c, const Vec3& xa, const Vec3& xb)
      : x{xa, xb}, v(2, Vec3::Zero()), w(2, Vec3::Zero()), m{1e-3, 2e-3}, law(ss::select_law(c)) {
    s.stride = c.history_size();
    s.a = {0};
    s.b = {1};
    s.resize(1);
  }
  void set_geom(const ContactGeom& g) {
    s.geom[0] = g;
    s.touching[0] = 1;
  }
  Vec3 apply(const ss::PairParams& p) {
    ss::LawInput in{.body_x = x.data(), .body_v = v.data(), .body_w = w.data(), .body_mass = m.data(),
                    .elem_body = elem_body.data(), .walls = nullptr, .dt = dt};
    law(in, p, s, false, 0, s.size());
    return s.force[0];
  }
  Vec3 xi() const { return Vec3(s.hist[0], s.hist[1], s.hist[2]); }
};

ss::LawChoice linear_spring_undamped() {
  ss::LawChoice c;
  c.normal = "linear";
  c.damping = "none";
  c.tangential = "spring";
  return c;
}

// First step of a contact: F_n = k_n delta along n, and the tangential spring, which starts at
// zero, has stretched by v_t dt: F_t = -k_t v_t dt (below the Coulomb cap), k_t = (k_t/k_n) k_n.
// The velocity of A relative to B at the point includes the spins: v_A + w_A x (p - x_A) - ...
TEST(SphereSphere, LawFirstStepNormalSpringAndTangentialSpring) {
  const double ra = 1e-3, rb = 1e-3, gap = 2e-3 - 1e-5;  // delta = 1e-5
  TwoBodyLaw t(linear_spring_undamped(), Vec3(gap, 0, 0), Vec3::Zero());
  ContactGeom g;
  ASSERT_TRUE(sphere_sphere(t.x[0], ra, t.x[1], rb, g));
  t.set_geom(g);
  // Tangential velocity of A relative to B at the point: translation (0, 0.01, 0) plus a spin
  // of B about x, which contributes nothing, and a spin of A about z: w x (p - x_A) with
  // p - x_A = -(ra - delta/2) e_x gives -(ra - delta/2) w_z e_y.
  t.v[0] = Vec3(0, 0.01, 0);
  t.w[0] = Vec3(0, 0, 3.0);
  t.w[1] = Vec3(7.0, 0, 0);
  const double arm = ra - 0.5e-5;
  const double vt = 0.01 - arm * 3.0;
  const ss::PairParams p = ss::test::params(1e4, 0.5, 1.0, 0.8);
  const Vec3 f = t.apply(p);
  EXPECT_NEAR(f.x(), 1e4 * 1e-5, 1e-12);             // k_n delta = 0.1 N
  EXPECT_NEAR(f.y(), -0.8e4 * vt * t.dt, 1e-15);     // -k_t v_t dt
  EXPECT_NEAR(f.z(), 0.0, 1e-15);
  expect_vec_near(t.xi(), Vec3(0, vt * t.dt, 0), 1e-18);
  // The law with no friction slot leaves only the normal force.
  ss::LawChoice c = linear_spring_undamped();
  c.tangential = "none";
  TwoBodyLaw t2(c, t.x[0], t.x[1]);
  t2.set_geom(g);
  t2.v = t.v;
  t2.w = t.w;
  expect_vec_near(t2.apply(p), Vec3(0.1, 0, 0), 1e-12);
}

// Coulomb: once k_t |xi| exceeds mu F_n the force is capped at mu F_n, opposite to the slip, and
// the spring is reset to the cap, xi = -F_t / k_t (so that it stays at the cap while sliding).
TEST(SphereSphere, LawCoulombCapResetsTheSpring) {
  TwoBodyLaw t(linear_spring_undamped(), Vec3(0, 0, 2e-3 - 2e-5), Vec3::Zero());
  ContactGeom g;
  ASSERT_TRUE(sphere_sphere(t.x[0], 1e-3, t.x[1], 1e-3, g));
  t.set_geom(g);
  const ss::PairParams p = ss::test::params(1e4, 0.3, 1.0, 0.8);
  const double fn = 1e4 * 2e-5, cap = 0.3 * fn, kt = 0.8e4;
  // v_t dt = 0.5 m/s * 1e-6 s: k_t v_t dt = 4e-3 N < cap = 0.06 N: sticks for now.
  const Vec3 slip_dir = Vec3(3, -4, 0) / 5.0;
  t.v[0] = 0.5 * slip_dir;
  Vec3 f = t.apply(p);
  EXPECT_NEAR((f - fn * g.normal).norm(), kt * 0.5 * t.dt, 1e-15);
  // Keep slipping: after k steps the spring has 0.5 k dt; it reaches the cap when
  // k > cap / (kt 0.5 dt) = 15. Step 30 times: the force is at the cap, opposite to the slip.
  for (int k = 1; k < 30; ++k) f = t.apply(p);
  const Vec3 ft = f - f.dot(g.normal) * g.normal;
  EXPECT_NEAR(f.dot(g.normal), fn, 1e-12);
  EXPECT_NEAR(ft.norm(), cap, 1e-12);
  expect_vec_near(ft / ft.norm(), -slip_dir, 1e-12);
  EXPECT_LE(ft.norm(), p.mu * f.dot(g.normal) * (1 + 1e-12));
  expect_vec_near(t.xi(), -ft / kt, 1e-15);
  EXPECT_NEAR(t.xi().norm(), cap / kt, 1e-15);
  // Reversing the slip unloads the spring from the cap: one step back gives k_t (|xi| - v dt).
  t.v[0] = -0.5 * slip_dir;
  f = t.apply(p);
  const Vec3 ft2 = f - f.dot(g.normal) * g.normal;
  EXPECT_NEAR(ft2.norm(), cap - kt * 0.5 * t.dt, 1e-12);
  // Separation ends the contact and clears the history.
  t.s.touching[0] = 0;
  f = t.apply(p);
  EXPECT_EQ(f, Vec3::Zero());
  EXPECT_EQ(t.xi(), Vec3::Zero());
}

// Re-projection of the spring: xi lying in the old tangent plane (normal e_x) is rotated into the
// plane of a normal turned by theta about z, with its length kept: xi = a e_y becomes
// a (-sin theta, cos theta, 0); then v_t dt is added (v_t along z, in the new plane too).
TEST(SphereSphere, LawSpringIsReprojectedOntoTheRotatedTangentPlane) {
  const double theta = 0.3, a = 2e-7, d = 2e-3 - 1e-5;
  const Vec3 n(std::cos(theta), std::sin(theta), 0);
  TwoBodyLaw t(linear_spring_undamped(), d * n, Vec3::Zero());
  ContactGeom g;
  ASSERT_TRUE(sphere_sphere(t.x[0], 1e-3, t.x[1], 1e-3, g));
  expect_vec_near(g.normal, n, 1e-14);
  t.set_geom(g);
  t.s.hist = {0, a, 0};  // a spring laid down while the normal was e_x
  const double vz = 0.05;
  t.v[0] = Vec3(0, 0, vz);
  const ss::PairParams p = ss::test::params(1e4, 0.5, 1.0, 0.8);
  const Vec3 f = t.apply(p);
  const Vec3 expect_xi = a * Vec3(-std::sin(theta), std::cos(theta), 0) + Vec3(0, 0, vz * t.dt);
  expect_vec_near(t.xi(), expect_xi, 1e-20);
  EXPECT_NEAR(t.xi().dot(g.normal), 0.0, 1e-20);
  EXPECT_NEAR(t.xi().norm(), std::hypot(a, vz * t.dt), 1e-20);
  expect_vec_near(f - f.dot(g.normal) * g.normal, -0.8e4 * expect_xi, 1e-15);
}

// ------------------------------------------------------------------------------ law, one step

// Two sphere bodies overlapping, one full simulation step: the force gathered on A is
// F = k_n delta n - k_t v_t dt, on B exactly -F (Newton's third law), and the torque on each
// body is (p - x_body) x (force on it). Linear normal, no damping, spring tangential.
TEST(SphereSphere, OneStepForceTorqueAndThirdLaw) {
  ss::World w;
  const double r = 1e-3, rho = 2500, delta = 1e-5;
  const auto tm = w.add_template(ss::test::sphere_template(r, rho));
  const Vec3 n = Vec3(1, 2, 2) / 3.0;
  const Vec3 xb(0.01, 0.02, 0.03), xa = xb + (2 * r - delta) * n;
  // Relative velocity: A moves tangentially (e perpendicular to n), B spins about n (no
  // effect at a point on the axis) plus about a tangential axis.
  const Vec3 e1 = Vec3(2, -1, 0) / std::sqrt(5.0);  // perpendicular to n
  const Vec3 e2 = n.cross(e1);
  const std::uint32_t A = w.add_body(tm, xa, Quat::Identity(), 0.02 * e1, Vec3::Zero());
  const std::uint32_t B = w.add_body(tm, xb, Quat::Identity(), Vec3::Zero(), 5.0 * n + 2.0 * e1);
  w.dt = 1e-7;
  ss::PhysicsOptions o;
  o.law = linear_spring_undamped();
  o.particle_particle = ss::test::params(1e3, 0.5, 1.0, 0.8);
  o.particle_wall = o.particle_particle;
  o.skin = 1e-4;
  ss::Simulation sim(w, o);
  sim.step();

  const Vec3 p = xb + (r - 0.5 * delta) * n;  // middle of the overlap
  // Velocity of A relative to B at p: 0.02 e1 - (5 n + 2 e1) x (p - xb) = 0.02 e1 - 2 e1 x n arm.
  const double arm_b = r - 0.5 * delta;
  const Vec3 vrel = 0.02 * e1 - (2.0 * e1).cross(arm_b * n);
  ASSERT_NEAR(vrel.dot(n), 0.0, 1e-15);
  EXPECT_NEAR(vrel.dot(e2), 2.0 * arm_b, 1e-15);  // e1 x n = -e2
  const Vec3 f_expect = 1e3 * delta * n - 0.8e3 * vrel * w.dt;
  ASSERT_EQ(w.pp.size(), 1u);
  expect_vec_near(w.pp.geom[0].point, p, 1e-15);
  expect_vec_near(w.bodies.f[A], f_expect, 1e-14);
  EXPECT_EQ(w.bodies.f[B], -w.bodies.f[A]);  // exactly
  expect_vec_near(w.bodies.t[A], (p - xa).cross(f_expect), 1e-16);
  expect_vec_near(w.bodies.t[B], (p - xb).cross(-f_expect), 1e-16);
  // Here p - xa = -(p - xb): the torques are equal (the pair's moment about p is zero).
  expect_vec_near(w.bodies.t[A], w.bodies.t[B], 1e-16);
  // Hand value of the torque on B: (arm_b n) x (-F) = -arm_b n x F_t.
  expect_vec_near(w.bodies.t[B], -arm_b * n.cross(-0.8e3 * vrel * w.dt), 1e-16);
  // The step moved both bodies by the same impulse in opposite directions: total momentum is
  // the initial one.
  const Vec3 p0 = w.bodies.mass[A] * 0.02 * e1;
  expect_vec_near(w.bodies.mass[A] * w.bodies.v[A] + w.bodies.mass[B] * w.bodies.v[B], p0, 1e-18);
}

}  // namespace
