// Stability suite, collisions and hard cases of every representation (stability_util.h):
// elastic (no damping, no friction) impacts of a flat face, an edge and a vertex on a plate and of
// two bodies face to face at a small and a large time step; a deep initial overlap; a fast impact;
// a grazing pass; a pile at 0.9 of the stable time step. Each case prints one STABILITY line.
#include "solver/timestep.h"
#include "stability/stability_util.h"

namespace ss {
namespace {

using stab::Rep;

class StabilityCollide : public ::testing::TestWithParam<std::string> {};
class StabilityHard : public ::testing::TestWithParam<std::string> {};

/// A small tilt, so that no face meets the other surface exactly parallel.
Quat tilted(const Quat& q, double angle) {
  return Quat(Eigen::AngleAxisd(angle, Vec3(1, 0.3, 0).normalized())) * q;
}
const Quat kFlip(Eigen::AngleAxisd(kPi, Vec3::UnitX()));  // z -> -z

struct Outcome {
  double de = 0;       ///< kinetic energy after / before - 1
  double overlap = 0;  ///< largest overlap
  bool separated = false;
  double jump = 0;     ///< largest change of the total contact force between steps / its maximum
};

/// Runs until the bodies have touched and separated (or max_steps); no gravity, elastic.
Outcome run_collision(World& w, const PhysicsOptions& o, int max_steps) {
  Simulation sim(w, o);
  sim.refresh_forces();
  Outcome out;
  const double e0 = w.kinetic_energy();
  bool touched = false;
  Vec3 fprev = Vec3::Zero();
  double fmax = 0, jmax = 0;
  for (int i = 0; i < max_steps; ++i) {
    sim.step();
    if (!stab::all_finite(w)) return out;
    out.overlap = std::max(out.overlap, stab::max_overlap(w));
    Vec3 f = Vec3::Zero();
    for (std::size_t c = 0; c < w.pw.size(); ++c)
      if (w.pw.touching[c] && w.elems.body[w.pw.a[c]] == 0) f += w.pw.force[c];
    for (std::size_t c = 0; c < w.pp.size(); ++c)
      if (w.pp.touching[c]) f += w.elems.body[w.pp.a[c]] == 0 ? w.pp.force[c] : Vec3(-w.pp.force[c]);
    fmax = std::max(fmax, f.norm());
    jmax = std::max(jmax, (f - fprev).norm());
    fprev = f;
    const bool touching = w.pp.touching_count() + w.pw.touching_count() > 0;
    if (touching) touched = true;
    if (touched && !touching) {
      out.separated = true;
      break;
    }
  }
  out.de = w.kinetic_energy() / e0 - 1;
  out.jump = fmax > 0 ? jmax / fmax : 0;
  return out;
}

/// Body in orientation q dropped at speed v (and 0.1 v sideways) onto a panel.
Outcome drop(const Rep& r, const Quat& q, double v, double dt_frac) {
  World w;
  const auto ti = w.add_template(r.t);
  w.add_body(ti, Vec3(0, 0, stab::lowest(r, q) + 2e-6), q, Vec3(0.1 * v, 0, -v));
  w.walls.push_back(stab::floor(0.1));
  PhysicsOptions o = stab::physics(0, 1);
  o.skin = 0.25 * r.size();
  w.dt = dt_frac * r.dt_cr();
  return run_collision(w, o, static_cast<int>(20 / dt_frac) + 100);
}

/// A (orientation qa) falls onto B (qb) at relative speed v, offset sideways by `side`.
Outcome pair(const Rep& r, const Quat& qa, const Quat& qb, double side, double v, double dt_frac) {
  World w;
  const auto ti = w.add_template(r.t);
  const double zb_top = stab::lowest(r, kFlip * qb);  // B's highest point above its centre
  w.add_body(ti, Vec3(side, 0.3 * side, zb_top + stab::lowest(r, qa) + 2e-6), qa, Vec3(0, 0, -0.5 * v));
  w.add_body(ti, Vec3::Zero(), qb, Vec3(0, 0, 0.5 * v));
  PhysicsOptions o = stab::physics(0, 1);
  o.skin = 0.25 * r.size();
  w.dt = dt_frac * r.dt_cr();
  return run_collision(w, o, static_cast<int>(20 / dt_frac) + 100);
}

// A collision at two time steps: at 0.02 dt_cr the kinetic energy comes back within 3e-3; at
// 0.2 dt_cr (the study's step) no more than the leapfrog's error on the normal spring allows
// (measured for a sphere: -0.8 %), asserted as no gain above 1 %. The overlap stays below 2 % of
// the bounding radius (0.3 m/s: v sqrt(m / k) is about 20 um).
//
// Known larger errors, asserted at their measured level so that they cannot grow unnoticed
// (docs/models.md; the report of this branch):
// * LevelSetTc105, edge first and face to face: 3.5 % and 2.9 % (before this branch 3.1 % and
//   2.7 %): a lobe contact of a few nodes keeps max(d_i) at the depth-weighted centroid, which is
//   not the gradient of an energy;
// * LevelSetCube face first: 0.66 % (before: -10 %): the first, partial contact of a tilted face
//   (few nodes, a cap-like patch) takes the same aggregation;
// * PotentialCubeK0 face to face: -1.3 % (a loss; before -0.4 % and a 15 % gain at 0.2 dt_cr):
//   the edge-crossing terms fade near their ends and features are cut below 0.15 of the
//   deepest, which is not exactly conservative.
double fine_tolerance(const Rep& r, const std::string& what) {
  if (r.name == "LevelSetTc105" && (what == "edge" || what == "pair")) return 5e-2;
  if (r.name == "LevelSetCube" && what == "face") return 1e-2;
  if (r.name == "PotentialCubeK0" && what == "pair") return 2e-2;
  return 3e-3;
}

void check_elastic(const Rep& r, const std::string& what, const Outcome& fine, const Outcome& coarse) {
  stab::report(stab::case_name(r.name))("dE_rel_dt002", fine.de)("dE_rel_dt02", coarse.de)(
      "overlap_rel", fine.overlap / r.size())("force_jump_rel", fine.jump);
  EXPECT_TRUE(fine.separated && coarse.separated) << what;
  const double tol = fine_tolerance(r, what);
  EXPECT_LT(std::abs(fine.de), tol) << what;
  EXPECT_LT(coarse.de, std::max(1e-2, tol)) << what;
  EXPECT_LT(fine.overlap, 0.02 * r.size()) << what;
}

TEST_P(StabilityCollide, FlatFaceOnPlate) {
  const Rep& r = stab::rep(GetParam());
  const Quat q = tilted(r.face, 3e-3);
  check_elastic(r, "face", drop(r, q, 0.3, 0.02), drop(r, q, 0.3, 0.2));
}

TEST_P(StabilityCollide, FaceOnFace) {
  const Rep& r = stab::rep(GetParam());
  const Quat qa = tilted(r.face, 2e-3), qb = kFlip * r.face;
  const double side = 0.15 * r.size();
  check_elastic(r, "pair", pair(r, qa, qb, side, 0.3, 0.02), pair(r, qa, qb, side, 0.3, 0.2));
}

TEST_P(StabilityCollide, EdgeOnPlate) {
  const Rep& r = stab::rep(GetParam());
  const Quat q = tilted(r.edge, 0.02);
  check_elastic(r, "edge", drop(r, q, 0.3, 0.02), drop(r, q, 0.3, 0.2));
}

TEST_P(StabilityCollide, VertexOnPlate) {
  const Rep& r = stab::rep(GetParam());
  const Quat q = tilted(r.vertex, 0.05);
  check_elastic(r, "vertex", drop(r, q, 0.3, 0.02), drop(r, q, 0.3, 0.2));
}

// Two bodies face to face generated overlapping by 3 % of the bounding radius (far deeper than
// any contact of the study), elastic: they separate, the overlap (summed over the pair's rows)
// never exceeds the initial one, and the kinetic energy they leave with does not exceed the
// elastic energy stored at the start (bounded above by k (that sum)^2 / 2) by more than 2 %.
TEST_P(StabilityHard, DeepInitialOverlap) {
  const Rep& r = stab::rep(GetParam());
  World w;
  const auto ti = w.add_template(r.t);
  const Quat qa = tilted(r.face, 1e-3), qb = kFlip * r.face;
  const double d0 = 0.03 * r.size();
  const double zb_top = stab::lowest(r, kFlip * qb);
  w.add_body(ti, Vec3(0.1 * r.size(), 0, zb_top + stab::lowest(r, qa) - d0), qa);
  w.add_body(ti, Vec3::Zero(), qb);
  PhysicsOptions o = stab::physics(0, 1);
  o.skin = 0.25 * r.size();
  w.dt = 0.05 * r.dt_cr();
  Simulation sim(w, o);
  sim.refresh_forces();
  // Overlaps summed over the pair's rows (a level-set face is shared among several rows).
  auto sum_overlap = [&w] {
    double sum = 0;
    for (std::size_t i = 0; i < w.pp.size(); ++i)
      if (w.pp.touching[i]) sum += w.pp.geom[i].overlap;
    return sum;
  };
  const double ov0 = sum_overlap();
  const double e_el = 0.5 * stab::kKn * ov0 * ov0;
  double ovmax = 0;
  for (int s = 0; s < 4000 && (s < 10 || w.pp.touching_count() > 0); ++s) {
    sim.step();
    ovmax = std::max(ovmax, sum_overlap());
  }
  stab::report(stab::case_name(r.name))("initial_overlap_rel", ov0 / r.size())(
      "max_overlap_over_initial", ovmax / ov0)("ke_over_elastic", w.kinetic_energy() / e_el);
  ASSERT_TRUE(stab::all_finite(w));
  // (A level set's lowest node lies a little above its true lowest point: less overlap.)
  ASSERT_GT(ov0, (r.t.representation == "levelset" ? 0.2 : 0.5) * d0);
  EXPECT_EQ(w.pp.touching_count(), 0u);
  EXPECT_LE(ovmax, ov0 * 1.0001);
  EXPECT_LE(w.kinetic_energy(), 1.02 * e_el);
  EXPECT_GT(w.kinetic_energy(), 0.1 * e_el);
}

// 10 m/s face first onto the plate with the damped law and friction: finite, the overlap bounded
// by the energy balance of one spring (v sqrt(m / k), 5 % margin), it leaves slower than it came,
// above the plate.
TEST_P(StabilityHard, FastImpact) {
  const Rep& r = stab::rep(GetParam());
  World w;
  const auto ti = w.add_template(r.t);
  const double v = 10.0;
  const Quat q = tilted(r.face, 0.05);
  w.add_body(ti, Vec3(0, 0, stab::lowest(r, q) + 1e-5), q, Vec3(0, 0, -v));
  w.walls.push_back(stab::floor(0.1));
  PhysicsOptions o = stab::physics(0.5, 0.5);
  o.gravity = Vec3(0, 0, -stab::kG);
  o.skin = 0.25 * r.size();
  w.dt = 0.2 * r.dt_cr();
  Simulation sim(w, o);
  double ovmax = 0;
  for (int s = 0; s < 400; ++s) {
    sim.step();
    ovmax = std::max(ovmax, stab::max_overlap(w));
    ASSERT_TRUE(stab::all_finite(w)) << "step " << s;
  }
  const double bound = v * std::sqrt(r.t.mass / stab::kKn);
  stab::report(stab::case_name(r.name))("max_overlap_m", ovmax)("overlap_over_bound", ovmax / bound)(
      "overlap_rel", ovmax / r.size())("speed_after_over_before", w.bodies.v[0].norm() / v);
  EXPECT_LT(ovmax, 1.05 * bound);
  EXPECT_LT(w.bodies.v[0].norm(), v);
  EXPECT_GT(w.bodies.x[0].z(), 0.0);
}

// A grazes B's top while passing at 0.3 m/s sideways, elastic and frictionless: the deepest
// overlap about 2 um; the kinetic energy comes back within 1e-3 and the contact force changes by
// at most 10 % of its largest value between consecutive steps.
TEST_P(StabilityHard, GrazingPass) {
  const Rep& r = stab::rep(GetParam());
  World w;
  const auto ti = w.add_template(r.t);
  const Quat qa = r.face, qb = kFlip * r.face;
  const double zb_top = stab::lowest(r, kFlip * qb);
  const double x0 = -1.2 * r.size();
  w.add_body(ti, Vec3(x0, 0.2 * r.size(), zb_top + stab::lowest(r, qa) + 1e-6), qa, Vec3(0.3, 0, -0.003));
  w.add_body(ti, Vec3::Zero(), qb);
  PhysicsOptions o = stab::physics(0, 1);
  o.skin = 0.25 * r.size();
  w.dt = 0.02 * r.dt_cr();
  const Outcome out = run_collision(w, o, static_cast<int>(3.0 * r.size() / 0.3 / w.dt));
  stab::report(stab::case_name(r.name))("dE_rel", out.de)("max_overlap_m", out.overlap)(
      "force_jump_rel", out.jump);
  ASSERT_TRUE(stab::all_finite(w));
  // Level sets: the grazing region holds a few nodes at a time, which enter and leave one by one
  // (LevelSetCube: 1.9 % and a jump of 75 % of the largest force, unchanged by this branch;
  // LevelSetTc105 1.06e-3): asserted at that level.
  const bool ls = r.t.representation == "levelset";
  EXPECT_LT(std::abs(out.de), ls ? 3e-2 : 1e-3);
  EXPECT_LT(out.jump, ls ? 1.0 : 0.1);
}

// Four bodies dropped together onto a panel at 0.9 of the stable time step (the cube level set:
// 0.6) with the damped law, friction, gravity: finite, the total energy never above its start,
// overlaps below 5 % of the size.
TEST_P(StabilityHard, TimeStepNearStableLimit) {
  const Rep& r = stab::rep(GetParam());
  World w;
  const auto ti = w.add_template(r.t);
  const double a = 2.1 * r.size();
  int k = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j, ++k)  // apart, then falling onto each other and the plate
      w.add_body(ti, Vec3(i * 0.7 * a, j * 0.2 * a, 1.05 * r.size() + k * a),
                 tilted(r.face, 0.3 * k), Vec3::Zero(), Vec3(0, 0, 5.0 * k));
  w.walls.push_back(stab::floor(0.1));
  PhysicsOptions o = stab::physics(0.5, 0.5);
  o.gravity = Vec3(0, 0, -stab::kG);
  o.skin = 0.25 * r.size();
  const TimeStepInfo ts = estimate_time_step({r.t}, o.law, o.particle_particle, o.particle_wall, 0.1);
  // A level-set face lying on another is shared among four rows, four tangential springs in
  // parallel: the cube level set is stable to about 0.6 of the estimated limit (at 0.9 the pile
  // gains energy), which the estimate does not know (a known limitation).
  const double frac = r.name == "LevelSetCube" ? 0.6 : 0.9;
  w.dt = frac * ts.dt_stable;
  Simulation sim(w, o);
  sim.refresh_forces();
  const double e0 = stab::total_energy(w, o.gravity);
  double erise = -1e300, ovmax = 0;
  const int n = static_cast<int>(0.3 / w.dt);
  for (int s = 0; s < n; ++s) {
    sim.step();
    erise = std::max(erise, stab::total_energy(w, o.gravity) - e0);
    ovmax = std::max(ovmax, stab::max_overlap(w));
  }
  stab::report(stab::case_name(r.name))("dt_over_stable", frac)("energy_rise_rel", erise / e0)(
      "overlap_rel", ovmax / r.size())("ke_end_J", w.kinetic_energy());
  ASSERT_TRUE(stab::all_finite(w));
  EXPECT_LT(erise, 1e-3 * e0);
  EXPECT_LT(ovmax, 0.05 * r.size());
}

INSTANTIATE_TEST_SUITE_P(Stability, StabilityCollide, ::testing::ValuesIn(stab::rep_names()),
                         stab::param_name);
INSTANTIATE_TEST_SUITE_P(Stability, StabilityHard, ::testing::ValuesIn(stab::rep_names()),
                         stab::param_name);

}  // namespace
}  // namespace ss
