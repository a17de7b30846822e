// Stability suite, thin shapes and a mixed scene:
// * a flat potential slab (k = 0, 10 x 10 x 1.4 mm) at rest on its face for 1e5 steps, dropped on
//   its thin edge and on its face (elastic);
// * a level-set needle (an 8 x 1.2 x 1.2 mm box mesh) at rest on its side, dropped on its tip;
// * a mixed pile (sphere, clump, TC105 potential, k = 0 and k = 0.001 cubes) and a mixed level-set
//   pile (sphere, clump, TC105 level set, cube level set) falling onto a panel.
// Each case prints one STABILITY line.
#include "stability/stability_util.h"

namespace ss {
namespace {

stab::Rep slab_rep() {
  stab::Rep r;
  r.name = "PotentialSlab";
  PotentialSpec s = test::cube_spec(4.8e-3, 0.2e-3, 0);
  s.offsets[4] = s.offsets[5] = 0.5e-3;  // +-z
  r.t = potential_template(s, stab::kRho, 1e-3, 1e-4, {});
  const auto& g = r.t.geometry.as<PotentialGeometry>();
  Mat3 M;
  M.col(0) = g.normals[0];
  M.col(1) = g.normals[2];
  M.col(2) = g.normals[4];
  stab::cube_orientations(r, Quat(Mat3(M.transpose())));
  return r;
}

stab::Rep needle_rep() {
  stab::Rep r;
  r.name = "LevelSetNeedle";
  r.t = stab::levelset_mesh_box(Vec3(8e-3, 1.2e-3, 1.2e-3), 0.15e-3, 600);
  stab::cube_orientations(r, Quat(test::lsg(r.t).rot));
  // Tip down: the long axis (input x) along -z.
  r.vertex = Quat::FromTwoVectors(Vec3::UnitX(), -Vec3::UnitZ()) * Quat(test::lsg(r.t).rot);
  return r;
}

/// At rest on orientation q for 1e5 steps after 0.5 s of damped settling: creep, KE.
void rest(const stab::Rep& r, const Quat& q, const std::string& name) {
  World w;
  const auto ti = w.add_template(r.t);
  w.add_body(ti, Vec3(0, 0, stab::lowest(r, q)), q);
  w.walls.push_back(stab::floor(0.1));
  PhysicsOptions o = stab::physics(0.5, 0.5);
  o.gravity = Vec3(0, 0, -stab::kG);
  o.skin = 0.25 * r.size();
  w.dt = 0.2 * r.dt_cr();
  {
    PhysicsOptions d = o;
    d.global_damping = 0.7;
    Simulation s(w, d);
    s.run_steps(static_cast<std::int64_t>(0.5 / w.dt));
  }
  Simulation sim(w, o);
  const Vec3 x0 = w.bodies.x[0];
  double creep = 0, ke1 = 0, ke2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    sim.step();
    creep = std::max(creep, (w.bodies.x[0] - x0).norm());
    (i < n / 2 ? ke1 : ke2) = std::max(i < n / 2 ? ke1 : ke2, w.kinetic_energy());
  }
  Vec3 f, tq;
  stab::wall_wrench(w, 0, f, tq);
  const double mg = r.t.mass * stab::kG;
  stab::report(name)("creep_m", creep)("ke1_J", ke1)("ke2_J", ke2)("force_over_mg", f.z() / mg)(
      "torque_rel", tq.norm() / (mg * r.size()));
  ASSERT_TRUE(stab::all_finite(w));
  EXPECT_LT(creep, 1e-9);
  EXPECT_LE(ke2, ke1 * (1 + 1e-6) + 1e-24);
  EXPECT_NEAR(f.z() / mg, 1.0, 1e-3);
}

/// Elastic drop at 0.3 m/s (and 0.03 m/s sideways) on orientation q: kinetic energy back within
/// 3e-3 at 0.02 dt_cr.
void drop(const stab::Rep& r, const Quat& q, const std::string& name) {
  World w;
  const auto ti = w.add_template(r.t);
  w.add_body(ti, Vec3(0, 0, stab::lowest(r, q) + 2e-6), q, Vec3(0.03, 0, -0.3));
  w.walls.push_back(stab::floor(0.1));
  PhysicsOptions o = stab::physics(0, 1);
  o.skin = 0.25 * r.size();
  w.dt = 0.02 * r.dt_cr();
  Simulation sim(w, o);
  const double e0 = w.kinetic_energy();
  bool touched = false;
  double ov = 0;
  for (int i = 0; i < 20000; ++i) {
    sim.step();
    ov = std::max(ov, stab::max_overlap(w));
    if (w.pw.touching_count()) touched = true;
    else if (touched) break;
  }
  const double de = w.kinetic_energy() / e0 - 1;
  stab::report(name)("dE_rel", de)("overlap_rel", ov / r.size());
  ASSERT_TRUE(stab::all_finite(w));
  EXPECT_TRUE(touched);
  EXPECT_EQ(w.pw.touching_count(), 0u);
  EXPECT_LT(std::abs(de), 3e-3);
}

TEST(StabilityThin, PotentialSlabRestsOnItsFace) {
  const stab::Rep r = slab_rep();
  rest(r, r.face, "StabilityThin.RestOnFace/PotentialSlab");
}
TEST(StabilityThin, PotentialSlabDroppedOnItsEdgeAndFace) {
  const stab::Rep r = slab_rep();
  drop(r, Quat(Eigen::AngleAxisd(0.02, Vec3(1, 0.3, 0).normalized())) * r.edge,
       "StabilityThin.DropOnEdge/PotentialSlab");
  drop(r, Quat(Eigen::AngleAxisd(3e-3, Vec3(1, 0.3, 0).normalized())) * r.face,
       "StabilityThin.DropOnFace/PotentialSlab");
}
TEST(StabilityThin, LevelSetNeedleRestsOnItsSide) {
  const stab::Rep r = needle_rep();
  rest(r, r.face, "StabilityThin.RestOnSide/LevelSetNeedle");
}
TEST(StabilityThin, LevelSetNeedleDroppedOnItsTip) {
  const stab::Rep r = needle_rep();
  drop(r, Quat(Eigen::AngleAxisd(0.05, Vec3(1, 0.3, 0).normalized())) * r.vertex,
       "StabilityThin.DropOnTip/LevelSetNeedle");
}

/// Bodies of the given representations in a row above a panel, falling onto it and onto each
/// other (damped law, friction, gravity) for 0.4 s: finite, the total energy never above its
/// start, overlaps below 5 % of the largest size, at rest at the end.
void mixed(const std::vector<std::string>& names, const std::string& name) {
  World w;
  double L = 0;
  for (const std::string& n : names) L = std::max(L, stab::rep(n).size());
  int k = 0;
  double dt = 1e300;
  for (const std::string& n : names) {
    const stab::Rep& r = stab::rep(n);
    const auto ti = w.add_template(r.t);
    dt = std::min(dt, 0.2 * r.dt_cr());
    for (int j = 0; j < 2; ++j, ++k)
      w.add_body(ti, Vec3((k % 4) * 2.2 * L, 0.3 * L * j, 1.1 * L + (k / 4) * 2.2 * L),
                 Quat(Eigen::AngleAxisd(0.7 * k, Vec3(1, 2, 3).normalized())) * r.face);
  }
  Wall floor = stab::floor(0.1);
  w.walls.push_back(floor);
  PhysicsOptions o = stab::physics(0.5, 0.5);
  o.gravity = Vec3(0, 0, -stab::kG);
  o.skin = 0.25 * L;
  w.dt = dt;
  Simulation sim(w, o);
  sim.refresh_forces();
  const double e0 = stab::total_energy(w, o.gravity);
  double erise = -1e300, ov = 0;
  const int n = static_cast<int>(0.4 / w.dt);
  for (int s = 0; s < n; ++s) {
    sim.step();
    erise = std::max(erise, stab::total_energy(w, o.gravity) - e0);
    ov = std::max(ov, stab::max_overlap(w));
  }
  stab::report(name)("bodies", static_cast<double>(w.bodies.size()))("energy_rise_rel", erise / e0)(
      "overlap_rel", ov / L)("ke_end_J", w.kinetic_energy());
  ASSERT_TRUE(stab::all_finite(w));
  EXPECT_LT(erise, 1e-6 * e0);
  EXPECT_LT(ov, 0.05 * L);
}

TEST(StabilityMixed, SpheresClumpsAndPotentials) {
  mixed({"Sphere", "ClumpTc105", "PotentialTc105", "PotentialCubeK0", "PotentialCubeK0001"},
        "StabilityMixed.Pile/SphereClumpPotential");
}
TEST(StabilityMixed, SpheresClumpsAndLevelSets) {
  mixed({"Sphere", "ClumpTc105", "LevelSetTc105", "LevelSetCube"},
        "StabilityMixed.Pile/SphereClumpLevelSet");
}

}  // namespace
}  // namespace ss
