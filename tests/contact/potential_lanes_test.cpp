// The potential pair's paths, one pair at a time (potential_pair) and up to 8 at once
// (potential_pairs: the warm-started KKT Newton and most contacts' geometry in AVX-512 lanes,
// with B posed, or given unposed and posed by the lanes), give the same bits: touching flag,
// normal, overlap, point, R*, warm start and every counter. The pairs are TC105 potentials
// (4 planes), rounded cubes (6 planes, k = 0.3), rounded 12-plane and 20-plane bodies and spheres
// posed as potentials, mixed in one group, along random walks from apart to deep overlap with
// the warm starts a run carries (lanes that converge, are proved apart, fail to the nested solve
// and run out of iterations), in groups of every size from 1 to 8.
#include "contact/pairs/potential_contact.h"
#include "core/config.h"
#include "core/lanes.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace ss {
namespace {

using pairs::PairWarm;
using pairs::PotentialStats;
using pairs::WorldPotential;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

Vec3 random_unit(std::mt19937_64& g) {
  std::normal_distribution<double> n(0, 1);
  return Vec3(n(g), n(g), n(g)).normalized();
}

/// A rounded body of `planes` random planes (normals spread over the sphere) at distance d.
PotentialGeometry random_body(std::mt19937_64& g, int planes, double d, double r, double k) {
  PotentialSpec s;
  for (int i = 0; i < planes; ++i) {
    s.normals.push_back(random_unit(g));
    s.offsets.push_back(d);
  }
  // Six axis planes a little further out keep the body bounded whatever the random normals.
  for (int a = 0; a < 3; ++a)
    for (double sg : {1.0, -1.0}) {
      Vec3 n = Vec3::Zero();
      n[a] = sg;
      s.normals.push_back(n);
      s.offsets.push_back(1.3 * d);
    }
  s.r = r;
  s.k = k;
  s.R = 1.3 * d + r;
  return test::geometry(s, 1.01 * (std::sqrt(3.0) * 1.3 * d + r));
}

struct Shape {
  PotentialGeometry geom;
  bool sphere = false;
  double radius = 0;
  WorldPotential pose(const Vec3& x, const Mat3& R) const {
    return sphere ? pairs::sphere_potential(x, radius) : pairs::posed_potential(geom, x, R);
  }
};

TEST(PotentialLanes, GroupsGiveTheOnePairBitsForEveryKindOfPair) {
  if (!cpu_has_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the one-pair path runs";
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Shape> shapes;
  {
    Config c = test::tc105_case("II");
    const ShapeTemplate t = build_potential(c);
    shapes.push_back({t.geometry.as<PotentialGeometry>()});
  }
  const double L = shapes[0].geom.bound_radius;
  shapes.push_back({test::geometry(test::cube_spec(0.4 * L, 0.1 * L, 0.3), 1.01 * (std::sqrt(3.0) * 0.4 + 0.1) * L)});
  shapes.push_back({random_body(rng, 6, 0.5 * L, 0.08 * L, 0.2)});   // 12 planes
  shapes.push_back({random_body(rng, 14, 0.5 * L, 0.08 * L, 0.4)});  // 20 planes
  Shape sphere;
  sphere.sphere = true;
  sphere.radius = 0.6 * L;
  shapes.push_back(sphere);

  // Walks of pairs: each has its two shapes, poses and warm start, moved a little every step.
  struct Walk {
    int sa, sb;
    Mat3 Ra, Rb;
    Vec3 xb, drift;
    PairWarm warm_one, warm_lanes, warm_pose;
  };
  auto rotation = [&](double angle) { return Mat3(Eigen::AngleAxisd(angle, random_unit(rng))); };
  std::vector<Walk> walks;
  for (int k = 0; k < 64; ++k) {
    Walk w;
    w.sa = static_cast<int>(rng() % shapes.size());
    // B is a potential (the canonical order of a sphere-potential pair puts the sphere first).
    w.sb = static_cast<int>(rng() % (shapes.size() - 1));
    w.Ra = rotation(kPi * U(rng));
    w.Rb = rotation(kPi * U(rng));
    const Vec3 dir = random_unit(rng);
    w.xb = dir * (2.2 * L);
    w.drift = -dir * (2.0 * L / 60);  // from apart to deep overlap in 60 steps
    walks.push_back(w);
  }
  int touching = 0, apart = 0, groups = 0;
  PotentialStats total_one, total_lanes, total_pose;
  for (int step = 0; step < 70; ++step) {
    // This step's pairs, in groups of 1 to 8.
    std::size_t k0 = 0;
    while (k0 < walks.size()) {
      const int m = std::min<int>(1 + static_cast<int>(rng() % pairs::kPairLanes), static_cast<int>(walks.size() - k0));
      std::vector<WorldPotential> A(static_cast<std::size_t>(m)), B(static_cast<std::size_t>(m));
      const WorldPotential* Ap[pairs::kPairLanes];
      const WorldPotential* Bp[pairs::kPairLanes];
      ContactGeom g_one[pairs::kPairLanes], g_lanes[pairs::kPairLanes];
      ContactGeom* gp[pairs::kPairLanes];
      PairWarm warm[pairs::kPairLanes];
      bool t_lanes[pairs::kPairLanes];
      for (int j = 0; j < m; ++j) {
        Walk& w = walks[k0 + static_cast<std::size_t>(j)];
        A[static_cast<std::size_t>(j)] = shapes[static_cast<std::size_t>(w.sa)].pose(Vec3::Zero(), w.Ra);
        B[static_cast<std::size_t>(j)] = shapes[static_cast<std::size_t>(w.sb)].pose(w.xb, w.Rb);
        Ap[j] = &A[static_cast<std::size_t>(j)];
        Bp[j] = &B[static_cast<std::size_t>(j)];
        gp[j] = &g_lanes[j];
        warm[j] = w.warm_lanes;
      }
      PotentialStats s_lanes;
      pairs::potential_pairs(Ap, Bp, m, gp, warm, t_lanes, s_lanes, true);
      ++groups;
      // The same group with B unposed.
      pairs::PotentialPose Bu[pairs::kPairLanes];
      WorldPotential Bs[pairs::kPairLanes];
      ContactGeom g_pose[pairs::kPairLanes];
      ContactGeom* gq[pairs::kPairLanes];
      PairWarm warm_pose[pairs::kPairLanes];
      bool t_pose[pairs::kPairLanes];
      for (int j = 0; j < m; ++j) {
        const Walk& w = walks[k0 + static_cast<std::size_t>(j)];
        Bu[j] = {&shapes[static_cast<std::size_t>(w.sb)].geom, w.xb, &w.Rb};
        gq[j] = &g_pose[j];
        warm_pose[j] = w.warm_pose;
      }
      PotentialStats s_pose;
      pairs::potential_pairs(Ap, Bu, Bs, m, gq, warm_pose, t_pose, s_pose, true);
      total_pose += s_pose;
      for (int j = 0; j < m; ++j) {
        Walk& w = walks[k0 + static_cast<std::size_t>(j)];
        PotentialStats s_one;
        const bool t_one = pairs::potential_pair(*Ap[j], *Bp[j], g_one[j], w.warm_one, s_one);
        total_one += s_one;
        ASSERT_EQ(t_one, t_lanes[j]) << "step " << step << " pair " << k0 + static_cast<std::size_t>(j);
        ASSERT_TRUE(same_bits(w.warm_one.x, warm[j].x) && same_bits(w.warm_one.w, warm[j].w))
            << "step " << step << " pair " << k0 + static_cast<std::size_t>(j);
        if (t_one) {
          ++touching;
          ASSERT_TRUE(same_bits(g_one[j].normal, g_lanes[j].normal) && same_bits(g_one[j].point, g_lanes[j].point) &&
                      same_bits(g_one[j].overlap, g_lanes[j].overlap) && same_bits(g_one[j].r_eff, g_lanes[j].r_eff))
              << "step " << step << " pair " << k0 + static_cast<std::size_t>(j);
        } else {
          ++apart;
        }
        w.warm_lanes = warm[j];
        ASSERT_EQ(t_one, t_pose[j]) << "B unposed, step " << step;
        ASSERT_TRUE(same_bits(w.warm_one.x, warm_pose[j].x) && same_bits(w.warm_one.w, warm_pose[j].w))
            << "B unposed, step " << step;
        if (t_one) {
          ASSERT_TRUE(same_bits(g_one[j].normal, g_pose[j].normal) && same_bits(g_one[j].point, g_pose[j].point) &&
                      same_bits(g_one[j].overlap, g_pose[j].overlap) && same_bits(g_one[j].r_eff, g_pose[j].r_eff))
              << "B unposed, step " << step;
        }
        w.warm_pose = warm_pose[j];
      }
      total_lanes += s_lanes;
      k0 += static_cast<std::size_t>(m);
    }
    for (Walk& w : walks) {
      w.xb += w.drift + random_unit(rng) * (2e-3 * L);
      w.Rb = rotation(5e-3) * w.Rb;
    }
  }
  EXPECT_EQ(total_one.solves, total_lanes.solves);
  EXPECT_EQ(total_one.fast, total_lanes.fast);
  EXPECT_EQ(total_one.iterations, total_lanes.iterations);
  EXPECT_EQ(total_one.fallbacks, total_lanes.fallbacks);
  EXPECT_EQ(total_one.nonconverged, total_lanes.nonconverged);
  EXPECT_EQ(total_one.solves, total_pose.solves);
  EXPECT_EQ(total_one.fast, total_pose.fast);
  EXPECT_EQ(total_one.iterations, total_pose.iterations);
  EXPECT_EQ(total_one.fallbacks, total_pose.fallbacks);
  std::cout << groups << " groups: " << touching << " touching, " << apart << " not; "
            << total_one.solves << " solves, " << total_one.fast << " by the KKT Newton alone, "
            << total_one.solves - total_one.fast << " by the nested solve, "
            << total_one.iterations << " iterations\n";
  // Every outcome occurs: contacts, pairs proved apart, and KKT solves that fail to the nested one.
  EXPECT_GT(touching, 1000);
  EXPECT_GT(apart, 500);
  EXPECT_GT(total_one.solves - total_one.fast, 10u);
}

}  // namespace
}  // namespace ss
