// Dynamic contact scenarios with full simulation steps, checked against closed-form mechanics:
// restitution of a binary collision (linear spring-dashpot), energy and momentum conservation of
// elastic collisions, the Hertz maximum overlap, the oblique impact of a sphere on a wall in the
// gross-sliding regime (rigid-body impulse theory), and a block on an incline (Coulomb's law of
// static and kinetic friction). No gravity unless stated.
#include "contact/law/law.h"
#include "solver/simulation.h"
#include "solver/world.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

using ss::kPi;
using ss::Quat;
using ss::Vec3;

using ss::test::OneThread;

ss::LawChoice law(const char* normal, const char* damping, const char* tangential) {
  ss::LawChoice c;
  c.normal = normal;
  c.damping = damping;
  c.tangential = tangential;
  return c;
}

// ------------------------------------------------------------------------------ binary collision

struct CollisionResult {
  double v_before = 0;   ///< relative normal velocity before (approach, > 0)
  double v_after = 0;    ///< relative normal velocity after separation (> 0)
  double ke_before = 0, ke_after = 0;
  Vec3 p_before = Vec3::Zero(), p_after = Vec3::Zero();
  double max_overlap = 0;
  double mass = 0;
  int contact_steps = 0;
};

/// Head-on collision of two equal spheres (radius r, density rho): A at rest at the origin, B
/// approaching along +x at speed v. Runs until the contact has ended and the spheres are apart.
CollisionResult collide(const ss::LawChoice& c, const ss::PairParams& p, double r, double rho,
                        double v, double dt) {
  const OneThread one;
  ss::World w;
  const auto tm = w.add_template(ss::test::sphere_template(r, rho));
  const double gap = 20 * v * dt;
  const std::uint32_t A = w.add_body(tm, Vec3::Zero(), Quat::Identity());
  const std::uint32_t B = w.add_body(tm, Vec3(-(2 * r + gap), 0, 0), Quat::Identity(),
                                     Vec3(v, 0, 0));
  w.dt = dt;
  ss::PhysicsOptions o;
  o.law = c;
  o.particle_particle = p;
  o.particle_wall = p;
  o.skin = 0.2 * r;
  ss::Simulation sim(w, o);
  CollisionResult res;
  res.mass = w.bodies.mass[A];
  res.v_before = (w.bodies.v[B] - w.bodies.v[A]).x();
  res.ke_before = w.kinetic_energy();
  res.p_before = w.bodies.mass[A] * w.bodies.v[A] + w.bodies.mass[B] * w.bodies.v[B];
  bool was_touching = false;
  for (int k = 0; k < 2000000; ++k) {
    sim.step();
    const double overlap = 2 * r - (w.bodies.x[A] - w.bodies.x[B]).norm();
    res.max_overlap = std::max(res.max_overlap, overlap);
    const bool touching = w.pp.touching_count() > 0;
    if (touching) ++res.contact_steps;
    if (touching) was_touching = true;
    if (was_touching && !touching && overlap < 0) break;
  }
  EXPECT_TRUE(was_touching);
  EXPECT_EQ(w.pp.touching_count(), 0u);
  // One more step in free flight: nothing changes the velocities any more.
  sim.step();
  res.v_after = (w.bodies.v[A] - w.bodies.v[B]).x();
  res.ke_after = w.kinetic_energy();
  res.p_after = w.bodies.mass[A] * w.bodies.v[A] + w.bodies.mass[B] * w.bodies.v[B];
  return res;
}

/// Restitution of the linear spring-dashpot m x'' = -k x - c x' when the force is not allowed to
/// become attractive (the contact ends where k x + c x' = 0, before x = 0). With damping ratio z
/// and x = v0/wd exp(-z w t) sin(wd t), wd = w sqrt(1 - z^2), the force vanishes at
/// wd t* = pi - atan2(2 z sqrt(1 - z^2), 1 - 2 z^2), where x' = -v0 exp(-z w t*) exactly, so
/// e = exp(-z / sqrt(1 - z^2) (pi - atan2(2 z sqrt(1 - z^2), 1 - 2 z^2)))
/// (Schwager and Poeschel, Phys. Rev. E 2007). Without the clamp it would be
/// exp(-pi z / sqrt(1 - z^2)), which is the e that damping_ratio() inverts.
double clamped_dashpot_restitution(double z) {
  const double s = std::sqrt(1 - z * z);
  return std::exp(-z / s * (kPi - std::atan2(2 * z * s, 1 - 2 * z * z)));
}

constexpr double kR = 1e-3, kRho = 2500;

/// Contact time of the linear oscillator of two equal spheres of stiffness kn, damping ratio z.
double linear_contact_time(double kn, double z) {
  const double m = kRho * 4.0 / 3.0 * kPi * kR * kR * kR, m_eff = 0.5 * m;
  return kPi / (std::sqrt(kn / m_eff) * std::sqrt(1 - z * z));
}

// The damping ratio zeta = -ln e / sqrt(pi^2 + ln^2 e) is the one of a linear dashpot whose
// contact lasts a full half-period: then v_after / v_before = exp(-pi zeta / sqrt(1-zeta^2)) = e.
TEST(LawScenarios, DampingRatioInvertsTheDashpotRestitution) {
  for (double e : {0.2, 0.5, 0.809, 0.99}) {
    const double z = ss::damping_ratio(e);
    EXPECT_NEAR(std::exp(-kPi * z / std::sqrt(1 - z * z)), e, 1e-14 * e) << e;
  }
  EXPECT_EQ(ss::damping_ratio(1.0), 0.0);
}

// With no attractive force the contact ends early and the classic zeta gives a larger e
// (Schwager and Poeschel: 0.550 for 0.5); damping_ratio_no_attraction inverts the closed form
// of the clamped dashpot written above, independently, and needs more damping than the classic.
TEST(LawScenarios, DampingRatioNoAttractionInvertsTheClampedDashpot) {
  for (double e : {0.2, 0.5, 0.809, 0.99}) {
    const double z = ss::damping_ratio_no_attraction(e);
    EXPECT_NEAR(clamped_dashpot_restitution(z), e, 1e-12) << e;
    EXPECT_GT(z, ss::damping_ratio(e)) << e;
    EXPECT_NEAR(ss::restitution_no_attraction(z), e, 1e-12) << e;
  }
  EXPECT_NEAR(clamped_dashpot_restitution(ss::damping_ratio(0.5)), 0.5503, 1e-4);
  EXPECT_EQ(ss::damping_ratio_no_attraction(1.0), 0.0);
}

class ViscousCollision : public ::testing::TestWithParam<double> {};

// Binary head-on collision, linear normal spring with viscous damping from restitution e:
// the measured coefficient of restitution (relative normal velocity after / before) must be the
// requested e within 1 %.
TEST_P(ViscousCollision, MeasuredRestitutionIsTheRequestedOne) {
  const double e = GetParam(), kn = 1e4;
  const ss::PairParams p = ss::test::params(kn, 0.0, e);
  const double dt = linear_contact_time(kn, p.zeta) / 2000;
  const CollisionResult res = collide(law("linear", "viscous", "none"), p, kR, kRho, 0.5, dt);
  const double e_meas = res.v_after / res.v_before;
  EXPECT_NEAR(e_meas, e, 0.01 * e) << "requested e = " << e << ", measured " << e_meas
                                   << "; the dashpot without attraction gives "
                                   << clamped_dashpot_restitution(p.zeta);
}

// The same collision against the analytic restitution of the dashpot as implemented (no
// attractive force at the end of unloading): this checks the integration of the contact, 0.2 %.
TEST_P(ViscousCollision, MeasuredRestitutionMatchesTheClampedDashpot) {
  const double e = GetParam(), kn = 1e4;
  const ss::PairParams p = ss::test::params(kn, 0.0, e);
  const double dt = linear_contact_time(kn, p.zeta) / 2000;
  const CollisionResult res = collide(law("linear", "viscous", "none"), p, kR, kRho, 0.5, dt);
  const double e_clamp = clamped_dashpot_restitution(p.zeta);
  EXPECT_NEAR(res.v_after / res.v_before, e_clamp, 2e-3 * e_clamp);
  // Momentum is conserved whatever the damping.
  EXPECT_LE((res.p_after - res.p_before).norm(), 1e-12 * res.p_before.norm());
}

INSTANTIATE_TEST_SUITE_P(Restitution, ViscousCollision, ::testing::Values(0.809, 0.5));

// Undamped linear contact: elastic collision, e = 1 within 1e-3; kinetic energy before and after
// equal within 1e-4 relative; total momentum conserved to 1e-12 relative (the pair forces are
// exactly opposite). The contact lasts pi sqrt(m*/k).
TEST(LawScenarios, UndampedLinearCollisionIsElastic) {
  const double kn = 1e4;
  const ss::PairParams p = ss::test::params(kn, 0.0, 1.0);
  const double tc = linear_contact_time(kn, 0.0), dt = tc / 2000;
  const CollisionResult res = collide(law("linear", "none", "none"), p, kR, kRho, 0.5, dt);
  EXPECT_NEAR(res.v_after / res.v_before, 1.0, 1e-3);
  EXPECT_NEAR(res.ke_after, res.ke_before, 1e-4 * res.ke_before);
  EXPECT_LE((res.p_after - res.p_before).norm(), 1e-12 * res.p_before.norm());
  EXPECT_NEAR(res.contact_steps * dt, tc, 0.01 * tc);
  // Maximum overlap of the linear spring: v sqrt(m*/k).
  const double m_eff = 0.5 * res.mass;
  EXPECT_NEAR(res.max_overlap, 0.5 * std::sqrt(m_eff / kn), 0.005 * 0.5 * std::sqrt(m_eff / kn));
}

// Hertz, undamped: F = 4/3 E* sqrt(R*) delta^(3/2) is conservative, so the collision is elastic
// (energy within 1e-3), and the largest overlap is where all the relative kinetic energy is
// stored: 1/2 m* v^2 = 8/15 E* sqrt(R*) delta^(5/2), delta_max = (15 m* v^2/(16 E* sqrt R*))^(2/5).
TEST(LawScenarios, HertzCollisionConservesEnergyAndReachesTheHertzOverlap) {
  ss::PairParams p;
  p.e_star = 1e8;
  p.restitution = 1.0;
  const double v = 0.5;
  const double m = kRho * 4.0 / 3.0 * kPi * kR * kR * kR, m_eff = 0.5 * m, r_eff = 0.5 * kR;
  // Hertz contact time 2.87 (m*^2 / (R* E*^2 v))^(1/5); 2000 steps per contact.
  const double tc = 2.87 * std::pow(m_eff * m_eff / (r_eff * p.e_star * p.e_star * v), 0.2);
  const CollisionResult res = collide(law("hertz", "none", "none"), p, kR, kRho, v, tc / 2000);
  const double delta_max =
      std::pow(15 * m_eff * v * v / (16 * p.e_star * std::sqrt(r_eff)), 0.4);
  EXPECT_NEAR(res.max_overlap, delta_max, 0.02 * delta_max);
  EXPECT_NEAR(res.ke_after, res.ke_before, 1e-3 * res.ke_before);
  EXPECT_NEAR(res.v_after / res.v_before, 1.0, 1e-3);
  EXPECT_NEAR(res.contact_steps * tc / 2000, tc, 0.02 * tc);
}

// ------------------------------------------------------------------------------ oblique impact

class ObliqueImpact : public ::testing::TestWithParam<double> {};

// A sphere hits a panel obliquely with no spin, tangential speed v_t well above the
// gross-sliding threshold 7/2 mu (1 + e) v_n: it slides during the whole contact, so the
// tangential impulse is mu times the normal one, m (1 + e) v_n (rigid-body impulse theory):
//   v_t' = v_t - mu (1 + e) v_n,   omega' = 5 mu (1 + e) v_n / (2 r)  (I = 2/5 m r^2),
// with the spin about e_n x e_t... here e_y for motion along +x on a floor of normal +z.
TEST_P(ObliqueImpact, GrossSlidingReboundFollowsImpulseTheory) {
  const double e = GetParam(), mu = 0.3, vn = 0.5, vt = 3.0, kn = 1e5, r = kR;
  ASSERT_GT(vt, 2.5 * 3.5 * mu * (1 + e) * vn);  // gross sliding with margin
  const OneThread one;
  ss::World w;
  ss::Wall floor;
  floor.kind = ss::kWallPanel;
  floor.origin = Vec3::Zero();
  floor.normal = Vec3::UnitZ();
  floor.u = Vec3::UnitX();
  floor.v = Vec3::UnitY();
  floor.half_u = floor.half_v = 0.1;
  w.walls.push_back(floor);
  const auto tm = w.add_template(ss::test::sphere_template(r, kRho));
  const double m = w.templates[tm].mass;
  const double tc = kPi * std::sqrt(m / kn);
  w.dt = tc / 1000;
  const std::uint32_t b =
      w.add_body(tm, Vec3(-0.01, 0, r + 20 * vn * w.dt), Quat::Identity(), Vec3(vt, 0, -vn));
  ss::PhysicsOptions o;
  o.law = law("linear", e < 1 ? "viscous" : "none", "spring");
  o.particle_wall = ss::test::params(kn, mu, e);
  o.particle_particle = o.particle_wall;
  o.skin = 0.2 * r;
  ss::Simulation sim(w, o);
  bool was = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const bool t = w.pw.touching_count() > 0;
    was = was || t;
    if (was && !t) break;
  }
  ASSERT_TRUE(was);
  ASSERT_EQ(w.pw.touching_count(), 0u);
  const double dv = mu * (1 + o.particle_wall.restitution) * vn;  // the pair's e
  const Vec3 vel = w.bodies.v[b], om = w.bodies.w[b];
  EXPECT_NEAR(vel.x(), vt - dv, 0.02 * (vt - dv));
  EXPECT_NEAR(vt - vel.x(), dv, 0.02 * dv);  // the change itself, the sharper check
  EXPECT_NEAR(om.y(), 2.5 * dv / r, 0.02 * 2.5 * dv / r);
  EXPECT_NEAR(vel.y(), 0.0, 1e-12);
  EXPECT_NEAR(om.x(), 0.0, 1e-9);
  EXPECT_NEAR(om.z(), 0.0, 1e-9);
  // The contact point still slips forward at the end: v_t' - omega' r > 0 (gross sliding).
  EXPECT_GT(vel.x() - om.y() * r, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Restitution, ObliqueImpact, ::testing::Values(1.0, 0.809));

// ------------------------------------------------------------------------------ incline

struct InclineResult {
  double max_disp = 0;  ///< largest displacement of the centre of mass during the tilted phase
  double accel = 0;     ///< fitted acceleration along the slope
  double r = 0;
};

/// A flat clump of three spheres (radius r, centres on an equilateral triangle of side 6 r)
/// resting on a horizontal panel, with friction mu. The incline of angle theta is made by
/// tilting gravity: first it settles under the normal component g cos(theta) only, then the
/// tangential component g sin(theta) along +x is switched on and it runs 0.3 s.
InclineResult incline(double theta, double mu) {
  const OneThread one;
  const double r = kR, g = 9.81, kn = 100;
  InclineResult out;
  out.r = r;
  ss::World w;
  ss::Wall floor;
  floor.kind = ss::kWallPanel;
  floor.origin = Vec3::Zero();
  floor.normal = Vec3::UnitZ();
  floor.u = Vec3::UnitX();
  floor.v = Vec3::UnitY();
  floor.half_u = floor.half_v = 0.2;
  w.walls.push_back(floor);
  const double s = 6 * r, h = s * std::sqrt(3.0) / 2;
  const std::vector<Vec3> centres = {Vec3(0, 0, 0), Vec3(s, 0, 0), Vec3(0.5 * s, h, 0)};
  const auto tm = w.add_template(ss::test::clump_template(centres, {r, r, r}, kRho));
  const ss::ShapeTemplate& t = w.templates[tm];
  // Orient the body so that the triangle lies in the plane z = const.
  const Vec3 nb = (t.elements[1].local - t.elements[0].local)
                      .cross(t.elements[2].local - t.elements[0].local)
                      .normalized();
  const Quat q = Quat::FromTwoVectors(nb, Vec3::UnitZ());
  const double m = t.mass;
  const double delta0 = m * g * std::cos(theta) / (3 * kn);  // static overlap per sphere
  const std::uint32_t b = w.add_body(tm, Vec3(0, 0, r - delta0), q);
  for (std::uint32_t k = 0; k < 3; ++k)
    EXPECT_NEAR(w.elems.pos[w.bodies.elem_begin[b] + k].z(), r - delta0, 1e-12);
  w.dt = 1e-5;  // sqrt(k_n / m_sphere) dt = 0.03
  ss::PhysicsOptions o;
  o.law = law("linear", "viscous", "spring");
  o.particle_wall = ss::test::params(kn, mu, 0.5);
  o.particle_particle = o.particle_wall;
  o.skin = 0.2 * r;
  {
    o.gravity = Vec3(0, 0, -g * std::cos(theta));
    ss::Simulation settle(w, o);
    settle.run_steps(5000);  // 0.05 s: the normal oscillation has decayed
  }
  EXPECT_EQ(w.pw.touching_count(), 3u);
  o.gravity = Vec3(g * std::sin(theta), 0, -g * std::cos(theta));
  ss::Simulation sim(w, o);
  const Vec3 x0 = w.bodies.x[b];
  const int n = 30000;  // 0.3 s
  double v1 = 0, t1 = 0;
  for (int k = 1; k <= n; ++k) {
    sim.step();
    out.max_disp = std::max(out.max_disp, (w.bodies.x[b] - x0).norm());
    if (k == n / 3) {
      v1 = w.bodies.v[b].x();
      t1 = k * w.dt;
    }
  }
  out.accel = (w.bodies.v[b].x() - v1) / (n * w.dt - t1);
  EXPECT_EQ(w.pw.touching_count(), 3u);  // it neither tipped nor lifted off
  return out;
}

// Coulomb: below the friction angle atan(mu) the block stays (only the elastic creep of the
// tangential springs, far below 1 % of r); above it, it slides with a = g (sin th - mu cos th).
TEST(LawScenarios, InclineBelowTheFrictionAngleTheBlockStays) {
  const double mu = 0.5, theta = std::atan(mu) - ss::deg2rad(3);
  const InclineResult res = incline(theta, mu);
  EXPECT_LT(res.max_disp, 0.01 * res.r);
}

TEST(LawScenarios, InclineAboveTheFrictionAngleTheBlockSlides) {
  const double mu = 0.5, theta = std::atan(mu) + ss::deg2rad(3), g = 9.81;
  const InclineResult res = incline(theta, mu);
  const double a = g * (std::sin(theta) - mu * std::cos(theta));
  EXPECT_NEAR(res.accel, a, 0.05 * a);
  EXPECT_GT(res.max_disp, 10 * res.r);  // it really went: ~2.6 cm = 26 r
}

}  // namespace
