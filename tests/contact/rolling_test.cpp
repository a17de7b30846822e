// Rolling resistance sub-models (Ai et al. 2011): constant torque (type A) and EPSD (type C),
// checked against the analytic motion of a single sphere on a plate.
#include "core/error.h"
#include "scene/case.h"
#include "solver/simulation.h"
#include "solver/timestep.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ss {
namespace {

constexpr double kR = 4.2995e-3, kRho = 1111.0, kKn = 6.0e4, kG = 9.81;

struct OnePlate {
  World w;
  std::unique_ptr<Simulation> sim;
  double m = 0, I = 0;
  OnePlate(const std::string& rolling, const std::string& tangential, double mu_r, double eta_r,
           const Vec3& g = Vec3(0, 0, -kG), double mu = 0.5) {
    const auto t = w.add_template(test::sphere_template(kR, kRho));
    m = w.templates[t].mass;
    I = w.templates[t].inertia.x();
    w.walls.push_back(test::floor_panel(0.1));
    // At the static overlap m g / k_n, so the sphere starts at rest on the plate.
    w.add_body(t, Vec3(0, 0, kR - m * kG / kKn), Quat::Identity());
    w.dt = 1e-5;
    PhysicsOptions p;
    p.law.tangential = tangential;
    p.law.rolling = rolling;
    p.particle_wall = test::params(kKn, mu, 0.5);
    p.particle_wall.mu_r = mu_r;
    p.particle_wall.eta_r = eta_r;
    p.particle_particle = p.particle_wall;
    p.gravity = g;
    p.skin = 0.2 * kR;
    sim = std::make_unique<Simulation>(w, p);
  }
  double wx() const { return w.bodies.w[0].x(); }
};

// A sphere spinning about a horizontal axis on a frictionless plate: the rolling torque
// mu_r R* m g decelerates it at 5 mu_r g / (2 r) (I = 2/5 m r^2) until it stops, without reversal.
TEST(RollingConstantTorque, SpinDownOnPlate) {
  const double mu_r = 0.05, w0 = 20.0;
  OnePlate s("constant_torque", "none", mu_r, 0.0);
  s.sim->run_steps(2000);  // let the normal contact settle
  s.w.set_angular_velocity(0, Vec3(w0, 0, 0));
  const double alpha = 5.0 * mu_r * kG / (2.0 * kR);
  const double t_stop = w0 / alpha;
  const double t0 = s.w.time;
  double w_min = 1e9;
  while (s.w.time - t0 < 1.5 * t_stop) {
    s.sim->step();
    const double t = s.w.time - t0;
    if (t < 0.9 * t_stop && std::fmod(t, 0.1 * t_stop) < s.w.dt) {
      EXPECT_NEAR(s.wx(), w0 - alpha * t, 0.01 * w0) << "t = " << t;
    }
    w_min = std::min(w_min, s.wx());
  }
  EXPECT_GE(w_min, -1e-9);           // no reversal
  EXPECT_NEAR(s.wx(), 0.0, 1e-9);    // stopped
}

// EPSD below the limit: the rolling spring k_r = 2.25 k_n mu_r^2 R*^2 on the sphere's inertia
// oscillates with period 2 pi sqrt(I / k_r) (frictionless plate, no rolling damping).
TEST(RollingEpsd, SmallOscillationPeriod) {
  const double mu_r = 0.2;
  OnePlate s("epsd", "none", mu_r, 0.0);
  s.sim->run_steps(2000);
  const double kr = 2.25 * kKn * mu_r * mu_r * kR * kR;
  const double omega = std::sqrt(kr / s.I);
  // Amplitude well below the limit: theta_max k_r < 0.2 mu_r r m g.
  const double w0 = 0.2 * mu_r * kR * s.m * kG / kr * omega;
  s.w.set_angular_velocity(0, Vec3(w0, 0, 0));
  std::vector<double> crossings;
  double prev = s.wx();
  const double t0 = s.w.time;
  while (crossings.size() < 5 && s.w.time - t0 < 1.0) {
    s.sim->step();
    const double now = s.wx();
    if ((prev > 0) != (now > 0)) crossings.push_back(s.w.time);
    prev = now;
  }
  ASSERT_EQ(crossings.size(), 5u);
  const double period = (crossings[4] - crossings[0]) / 2.0;
  EXPECT_NEAR(period, 2 * kPi / omega, 0.01 * 2 * kPi / omega);
}

// EPSD at full mobilisation: the couple stays at mu_r R* F_n while the sphere keeps spinning.
TEST(RollingEpsd, TorqueCappedAtLimit) {
  const double mu_r = 0.1;
  OnePlate s("epsd", "none", mu_r, 0.3);
  s.sim->run_steps(2000);
  s.w.set_angular_velocity(0, Vec3(50.0, 0, 0));
  s.sim->run_steps(200);  // spring fully loaded within a few steps
  ASSERT_TRUE(s.w.pw.has_couple);
  const double fn = s.w.pw.force[0].z();
  EXPECT_NEAR(fn, s.m * kG, 0.02 * s.m * kG);
  EXPECT_NEAR(s.w.pw.couple[0].norm(), mu_r * kR * fn, 1e-6 * mu_r * kR * fn);
  EXPECT_LT(s.w.pw.couple[0].x(), 0.0);  // against the rotation
  EXPECT_GT(s.wx(), 0.0);
}

// A sphere on a slope: with rolling friction mu_r it stays when tan(theta) < mu_r and rolls when
// tan(theta) > mu_r (the gravity torque about the contact, m g sin(theta) r, against the rolling
// limit mu_r r m g cos(theta)). Sliding friction is high enough to prevent sliding.
void slope_case(double tan_theta, double mu_r, bool expect_roll) {
  const double th = std::atan(tan_theta);
  const Vec3 g(kG * std::sin(th), 0, -kG * std::cos(th));  // tilted gravity = tilted plate
  OnePlate s("epsd", "spring", mu_r, 0.3, g, 0.8);
  const Vec3 x0 = s.w.bodies.x[0];
  s.sim->run_steps(50000);  // 0.5 s
  const double dx = s.w.bodies.x[0].x() - x0.x();
  if (expect_roll) {
    // Rolling under a torque excess: a = (g sin th - mu_r g cos th) / (1 + I/(m r^2)) gives
    // 1/2 a t^2 at t = 0.5 s; allow the start-up of the spring.
    const double a = kG * (std::sin(th) - mu_r * std::cos(th)) / 1.4;
    EXPECT_GT(dx, 0.5 * 0.5 * a * 0.25);
  } else {
    EXPECT_LT(std::abs(dx), 0.01 * kR);
  }
}

TEST(RollingEpsd, StaysOnFlatterSlope) { slope_case(0.08, 0.1, false); }
TEST(RollingEpsd, RollsOnSteeperSlope) { slope_case(0.13, 0.1, true); }
TEST(RollingConstantTorque, StaysOnFlatterSlope) {
  const double th = std::atan(0.08);
  OnePlate s("constant_torque", "spring", 0.1, 0.0, Vec3(kG * std::sin(th), 0, -kG * std::cos(th)), 0.8);
  const Vec3 x0 = s.w.bodies.x[0];
  s.sim->run_steps(50000);
  EXPECT_LT(std::abs(s.w.bodies.x[0].x() - x0.x()), 0.01 * kR);
}

// Only a law with rolling resistance has per-contact rolling state.
TEST(Rolling, StateOnlyWhenActive) {
  OnePlate off("none", "spring", 0.0, 0.0);
  EXPECT_FALSE(off.w.pw.has_couple);
  EXPECT_EQ(off.w.pw.stride, 3);
  OnePlate ct("constant_torque", "spring", 0.1, 0.0);
  EXPECT_TRUE(ct.w.pw.has_couple);
  EXPECT_EQ(ct.w.pw.stride, 3);
  OnePlate ep("epsd", "spring", 0.1, 0.3);
  EXPECT_EQ(ep.w.pw.stride, 6);
  bool listed = false;
  for (const auto& st : ep.sim->stages()) listed = listed || st.find("rolling=epsd") != std::string::npos;
  EXPECT_TRUE(listed);
}

// The time step accounts for the rolling stiffness when it is the stiffer constraint.
TEST(Rolling, TimeStepIncludesRollingStiffness) {
  LawChoice lc;
  lc.rolling = "epsd";
  PairParams p = test::params(kKn, 0.5, 0.5);
  p.mu_r = 0.0;
  const ShapeTemplate t = test::sphere_template(kR, kRho);
  const TimeStepInfo a = estimate_time_step({t}, lc, p, p, 0.1);
  EXPECT_GT(a.dt_rolling, a.dt_stable * 0.999);  // mu_r = 0: no rolling limit
  p.mu_r = 3.0;  // absurdly large: the rolling spring becomes the stiffest
  const TimeStepInfo b = estimate_time_step({t}, lc, p, p, 0.1);
  const double kr = 2.25 * kKn * 9.0 * kR * kR;
  EXPECT_NEAR(b.dt_stable, std::min(std::sqrt(t.inertia.x() / kr), std::sqrt(0.5 * t.inertia.x() / (0.25 * kr))), 1e-12);
  EXPECT_LT(b.dt_stable, a.dt_stable);
}

// Case-file errors for rolling parameters.
TEST(Rolling, ConfigErrors) {
  auto msg = [](std::vector<std::string> sets) {
    CaseOverrides o;
    o.shape = "sphere";
    o.particles = 300;
    o.sets = std::move(sets);
    try {
      (void)resolve_case(o);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string m = msg({"contact.rolling=\"epsd\"", "contact.particle_particle.rolling_friction=-0.1",
                       "contact.particle_wall.rolling_friction=0.1"});
  EXPECT_NE(m.find("contact.particle_particle.rolling_friction"), std::string::npos) << m;
  EXPECT_NE(m.find("-0.1"), std::string::npos) << m;
  m = msg({"contact.rolling=\"viscous\""});
  EXPECT_NE(m.find("contact.rolling"), std::string::npos) << m;
  EXPECT_NE(m.find("epsd"), std::string::npos) << m;
  m = msg({"contact.particle_wall.rolling_friction=0.1"});  // rolling is none
  EXPECT_NE(m.find("contact.rolling is \"none\""), std::string::npos) << m;
  m = msg({"contact.rolling=\"epsd\"", "contact.particle_particle.rolling_friction=0.1"});
  EXPECT_NE(m.find("contact.particle_wall.rolling_friction"), std::string::npos) << m;  // required
  EXPECT_NE(m.find("required"), std::string::npos) << m;
  // A key only another sub-model reads names the models that read it.
  m = msg({"contact.particle_wall.rolling_friction=0.1"});
  EXPECT_NE(m.find("only contact.rolling = \"constant_torque\" or \"epsd\" reads it"), std::string::npos) << m;
  m = msg({"contact.rolling=\"constant_torque\"", "contact.particle_particle.rolling_friction=0.1",
           "contact.particle_wall.rolling_friction=0.1", "contact.rolling_damping=0.3"});
  EXPECT_NE(m.find("contact.rolling_damping"), std::string::npos) << m;
  EXPECT_NE(m.find("contact.rolling is \"constant_torque\": only contact.rolling = \"epsd\" reads it"),
            std::string::npos) << m;
  // With the model that reads them, both are taken.
  m = msg({"contact.rolling=\"epsd\"", "contact.particle_particle.rolling_friction=0.1",
           "contact.particle_wall.rolling_friction=0.2", "contact.rolling_damping=0.5"});
  EXPECT_EQ(m, "no error");
}

// The sub-models read their own parameters: EPSD's rolling friction and damping reach both pairs.
TEST(Rolling, SubModelsReadTheirOwnParameters) {
  CaseOverrides o;
  o.shape = "sphere";
  o.particles = 300;
  o.sets = {"contact.rolling=\"epsd\"", "contact.particle_particle.rolling_friction=0.1",
            "contact.particle_wall.rolling_friction=0.2", "contact.rolling_damping=0.5"};
  const CaseSetup c = resolve_case(o);
  EXPECT_DOUBLE_EQ(c.phys.particle_particle.mu_r, 0.1);
  EXPECT_DOUBLE_EQ(c.phys.particle_wall.mu_r, 0.2);
  EXPECT_DOUBLE_EQ(c.phys.particle_particle.eta_r, 0.5);
  EXPECT_DOUBLE_EQ(c.phys.particle_wall.eta_r, 0.5);
  o.sets = {"contact.rolling=\"constant_torque\"", "contact.particle_particle.rolling_friction=0.1",
            "contact.particle_wall.rolling_friction=0.2"};
  const CaseSetup d = resolve_case(o);
  EXPECT_DOUBLE_EQ(d.phys.particle_wall.mu_r, 0.2);
  EXPECT_EQ(d.phys.particle_wall.eta_r, 0.0);  // constant torque has no damping
  o.sets = {};
  const CaseSetup e = resolve_case(o);
  EXPECT_EQ(e.phys.particle_particle.mu_r, 0.0);
}

}  // namespace
}  // namespace ss
