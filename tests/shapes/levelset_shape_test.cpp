// Level-set templates: the grid against the analytic distance, the surface nodes, the mass
// properties integrated from the grid against the exact sphere and the exact TC105 union (the
// clump's values, volume 332.97 mm^3, inertia 2.869e-9 kg m^2) with the stated error, a coarse
// grid, a closed mesh (OFF), the case-file builder, and the dense sampling copy against
// OpenVDB's own trilinear sampler (values and cost).
#include "core/error.h"
#include "shapes/clump/union_mass.h"
#include "shapes/levelset/levelset_vdb.h"
#include "contact/registry.h"
#include "support/levelset_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

namespace ss {
namespace {

TEST(LevelSetShape, SphereGridNodesAndMass) {
  const double R = 2e-3, h = R / 10;
  const ShapeTemplate t = test::levelset_sphere(R, h, 1000);
  const LevelSetGeometry& g = test::lsg(t);
  // Stored values are the exact distance in the band, saturated beyond.
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int k = 0; k < 2000; ++k) {
    const Vec3 x(U(rng) * 3e-3, U(rng) * 3e-3, U(rng) * 3e-3);
    const LevelSetSample s = g.sample_body(x);
    const double exact = x.norm() - R;
    if (std::abs(exact) < 2 * h) {
      EXPECT_FALSE(s.saturated);
      EXPECT_NEAR(s.phi, exact, h * h / R);  // trilinear interpolation of a sphere's distance
    } else if (std::abs(exact) > 4 * h + 2 * h) {
      EXPECT_TRUE(s.saturated);
      EXPECT_EQ(s.phi > 0, exact > 0);
    }
  }
  ASSERT_EQ(g.nodes.size(), 1000u);
  for (const Vec3& p : g.nodes) EXPECT_NEAR(p.norm(), R, h * h / R);
  EXPECT_GE(g.bound_radius, R);
  EXPECT_LT(g.bound_radius, R + h);
  std::size_t in_clusters = 0;
  for (const NodeCluster& c : g.clusters) {
    in_clusters += c.end - c.begin;
    for (std::uint32_t i = c.begin; i < c.end; ++i)
      EXPECT_LE((g.nodes[i] - c.centre).norm(), c.radius + 1e-15);
  }
  EXPECT_EQ(in_clusters, g.nodes.size());
  const double V = 4.0 / 3.0 * kPi * R * R * R;
  EXPECT_NEAR(t.volume / V, 1.0, std::max(t.mass_rel_tolerance, 1e-9));
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(t.inertia[i] / (0.4 * t.mass * R * R), 1.0, std::max(t.mass_rel_tolerance, 1e-9));
  EXPECT_LT(t.mass_rel_tolerance, 0.05);  // 10 voxels per radius
}

// TC105 union: grid-integrated mass properties against the exact union (slice integration) at
// three voxel sizes; the actual error is below the stated one, the stated one falls as h^2.
TEST(LevelSetShape, Tc105MassPropertiesAgainstTheExactUnion) {
  Config cfg = Config::tc105();
  const ReferenceParticle ref = read_reference_particle(cfg);
  const double V = ref.solid.volume;
  const double I = ref.density * ref.solid.inertia.trace() / 3.0;  // isotropic
  EXPECT_NEAR(V * 1e9, 332.97, 0.01);
  EXPECT_NEAR(I, 2.869e-9, 0.001e-9);
  double prev = 1;
  for (double frac : {0.2, 0.04, 0.02}) {
    const ShapeTemplate t = test::levelset_tc105(frac, 200);
    const double ev = std::abs(t.volume / V - 1), ei = (t.inertia / I - Vec3::Ones()).cwiseAbs().maxCoeff();
    std::cout << "TC105 level set, voxel " << frac << " d_eq: volume error " << ev << ", inertia error "
              << ei << ", stated " << t.mass_rel_tolerance << "\n";
    EXPECT_LT(ev, t.mass_rel_tolerance);
    EXPECT_LT(ei, t.mass_rel_tolerance);
    EXPECT_LT(t.mass_rel_tolerance, prev);
    prev = t.mass_rel_tolerance;
  }
  EXPECT_LT(prev, 0.01);  // default voxel 0.02 d_eq: stated below 1 % (actual about 2e-5)
}

// The case builder with the defaults of cases/device2.toml, and a knob through --set.
TEST(LevelSetShape, BuiltFromTheCaseFile) {
  Config cfg = test::tc105_case("II");
  cfg.set_override("shape.levelset.node_count=500");
  const ShapeTemplate t = find_representation("levelset")->prepare(cfg)();
  EXPECT_EQ(t.representation, "levelset");
  ASSERT_EQ(t.elements.size(), 1u);
  EXPECT_EQ(t.elements[0].kind, kElemLevelSet);
  EXPECT_EQ(test::lsg(t).nodes.size(), 500u);
  EXPECT_NEAR(test::lsg(t).grid.h, 0.02 * std::cbrt(6 * t.reference_volume / kPi), 1e-12);
  EXPECT_NEAR(t.volume / t.reference_volume, 1.0, 1e-3);
  EXPECT_EQ(t.reference_points.size(), 4u);
  EXPECT_NE(describe_levelset(t).find("KiB"), std::string::npos);
  Config bad = test::tc105_case("II");
  bad.set_override("shape.levelset.max_overlap_fraction=0.2");  // deeper than the 4-voxel band
  EXPECT_ANY_THROW(find_representation("levelset")->prepare(bad)());
}

// A closed triangle mesh (a 6 mm cube, OFF) through meshToSignedDistanceField.
TEST(LevelSetShape, ClosedMeshCube) {
  const std::string dir = test::temp_dir("lsmesh");
  const std::string path = dir + "/cube.off";
  {
    std::ofstream f(path);
    f << "OFF\n8 12 0\n";
    for (int i = 0; i < 8; ++i)
      f << (i & 1 ? 3 : -3) << " " << (i & 2 ? 3 : -3) << " " << (i & 4 ? 3 : -3) << "\n";
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& r : q) f << "3 " << r[0] << " " << r[1] << " " << r[2] << "\n3 " << r[0] << " " << r[2] << " " << r[3] << "\n";
  }
  LevelSetSpec s;
  s.mesh_path = path;
  s.mesh_scale = 1e-3;
  s.h = 0.2e-3;
  s.band_in = s.band_out = 4 * s.h;
  s.nodes = 600;
  const ShapeTemplate t = levelset_template(s, 1000, 1e-3, {});
  EXPECT_NEAR(t.volume / 216e-9, 1.0, 0.01);
  const double I = 1000 * 216e-9 * 36e-6 / 6;  // m a^2 / 6
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(t.inertia[i] / I, 1.0, 0.02);
  // A face centre is on the zero level set, the centre 3 mm deep (saturated: beyond the band).
  const LevelSetGeometry& g = test::lsg(t);
  EXPECT_NEAR(g.grid.sample(Vec3(3e-3, 0.5e-3, 0.2e-3)).phi, 0.0, 0.05 * s.h);
  EXPECT_TRUE(g.grid.sample(Vec3::Zero()).saturated);
  EXPECT_LT(g.grid.sample(Vec3::Zero()).phi, 0);
  std::filesystem::remove_all(dir);
}

// The dense copy gives openvdb::tools::BoxSampler's values; measured cost of both per sample
// (printed; the dense copy was chosen for the kernels on this measurement).
TEST(LevelSetShape, DenseSamplingMatchesOpenVdb) {
  const ShapeTemplate t = test::levelset_tc105(0.02, 200);
  const LevelSetGeometry& g = test::lsg(t);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Vec3> pts;
  const std::size_t n = 200000;
  for (std::size_t k = 0; k < n; ++k)
    pts.push_back(g.off + g.bound_radius * Vec3(U(rng), U(rng), U(rng)));  // grid frame
  std::vector<double> ref;
  const auto t0 = std::chrono::steady_clock::now();
  vdb_sample(g.vdb_grid.get(), pts, ref);
  const auto t1 = std::chrono::steady_clock::now();
  double sum = 0, maxdiff = 0;
  std::size_t compared = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const LevelSetSample s = g.grid.sample(pts[k], false);
    sum += s.phi;
    if (!s.saturated) {
      maxdiff = std::max(maxdiff, std::abs(s.phi - ref[k]));
      ++compared;
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  const double ns_vdb = std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
  const double ns_dense = std::chrono::duration<double, std::nano>(t2 - t1).count() / n;
  std::cout << "trilinear sample: OpenVDB BoxSampler " << ns_vdb << " ns, dense copy " << ns_dense
            << " ns (" << compared << " in-band samples compared, max difference " << maxdiff
            << " m; checksum " << sum << ")\n";
  EXPECT_GT(compared, n / 20);
  EXPECT_LT(maxdiff, 1e-9);
}

}  // namespace
}  // namespace ss
