// The potential pair's paths, one pair at a time (potential_pair) and up to 8 at once
// (potential_pairs: the warm-started KKT Newton and most contacts' geometry in AVX-512 lanes,
// with both bodies posed, B or both given unposed and posed by the lanes, and the unposed forms
// without lanes too), give the same bits: touching flag, normal, overlap, point, R*, warm start
// and every counter. The pairs are TC105 potentials
// (4 planes), rounded cubes (6 planes, k = 0.3), rounded 12-plane and 20-plane bodies and spheres
// posed as potentials, mixed in one group, along random walks from apart to deep overlap with
// the warm starts a run carries (lanes that converge, are proved apart, fail to the nested solve
// and run out of iterations), in groups of every size from 1 to 8.
#include "contact/pairs/potential_contact.h"
#include "core/config.h"
#include "core/lanes.h"
#include "contact/wall.h"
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

// On a CPU without AVX-512 every form runs one pair at a time, and the tests check that path.
// A build with fused multiply-add is not bit for bit (test::kFusedBuild).
constexpr bool kFused = test::kFusedBuild;
using test::same_bits;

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

// Every form of a group against the one-pair form, bit for bit.
struct Forms {
  int touching = 0, apart = 0, groups = 0, in_lanes = 0;
  PotentialStats one, posed, b_unposed, unposed, b_unposed_scalar, unposed_scalar;
};

bool same_contact(const ContactGeom& a, const ContactGeom& b) {
  return same_bits(a.normal, b.normal) && same_bits(a.point, b.point) &&
         same_bits(a.overlap, b.overlap) && same_bits(a.r_eff, b.r_eff);
}

/// Walks of `walks` pairs from apart (bounding spheres 10 % clear) to deep overlap in 60 steps,
/// A of shapes[sa], B of shapes[sb] (sa, sb drawn from the given lists), each step's pairs in
/// groups of 1 to 8 through every form, with the warm starts each form carried.
void run_walks(const std::vector<Shape>& shapes, const std::vector<int>& a_shapes,
               const std::vector<int>& b_shapes, std::uint64_t seed, Forms& F) {
  constexpr int kG = pairs::kPairLanes;
  constexpr int kForms = 5;  // posed, B unposed, both unposed; the last two without lanes
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  const double L = shapes[0].geom.bound_radius;
  struct Walk {
    int sa, sb;
    Mat3 Ra, Rb;
    Vec3 xa, xb, drift;
    PairWarm warm_one, warm[kForms];
    int a_of = -1;  // a walk whose A is the one of walk a_of (its geometry, position and matrix)
  };
  auto rotation = [&](double angle) { return Mat3(Eigen::AngleAxisd(angle, random_unit(rng))); };
  std::vector<Walk> walks;
  for (int k = 0; k < 64; ++k) {
    Walk w;
    w.sa = a_shapes[rng() % a_shapes.size()];
    w.sb = b_shapes[rng() % b_shapes.size()];
    w.Ra = rotation(kPi * U(rng));
    w.Rb = rotation(kPi * U(rng));
    w.xa = Vec3(U(rng), U(rng), U(rng)) * L;
    const Vec3 dir = random_unit(rng);
    if (k % 4 == 1) {  // the same A as the walk before: a run of rows with one first element
      w.a_of = k - 1;
      w.sa = walks[static_cast<std::size_t>(k - 1)].sa;
      w.xa = walks[static_cast<std::size_t>(k - 1)].xa;
    }
    w.xb = w.xa + dir * (2.2 * L);
    w.drift = -dir * (2.0 * L / 60);
    walks.push_back(w);
  }
  PotentialStats* totals[kForms] = {&F.posed, &F.b_unposed, &F.unposed, &F.b_unposed_scalar, &F.unposed_scalar};
  for (int step = 0; step < 70; ++step) {
    std::size_t k0 = 0;
    while (k0 < walks.size()) {
      const int m = std::min<int>(1 + static_cast<int>(rng() % kG), static_cast<int>(walks.size() - k0));
      Walk* W[kG];
      WorldPotential A[kG], B[kG], As[kG], Bs[kG];
      const WorldPotential* Ap[kG];
      const WorldPotential* Bp[kG];
      pairs::PotentialPose Au[kG], Bu[kG];
      bool a_potential = true;
      for (int j = 0; j < m; ++j) {
        W[j] = &walks[k0 + static_cast<std::size_t>(j)];
        const Walk& owner = W[j]->a_of >= 0 ? walks[static_cast<std::size_t>(W[j]->a_of)] : *W[j];
        const Shape& sa = shapes[static_cast<std::size_t>(owner.sa)];
        const Shape& sb = shapes[static_cast<std::size_t>(W[j]->sb)];
        A[j] = sa.pose(owner.xa, owner.Ra);
        B[j] = sb.pose(W[j]->xb, W[j]->Rb);
        Ap[j] = &A[j];
        Bp[j] = &B[j];
        Au[j] = {&sa.geom, owner.xa, &owner.Ra};
        Bu[j] = {&sb.geom, W[j]->xb, &W[j]->Rb};
        a_potential = a_potential && !sa.sphere;
      }
      // The one-pair form.
      ContactGeom g_one[kG];
      bool t_one[kG];
      for (int j = 0; j < m; ++j) t_one[j] = pairs::potential_pair(*Ap[j], *Bp[j], g_one[j], W[j]->warm_one, F.one);
      for (int f = 0; f < kForms; ++f) {
        if ((f == 2 || f == 4) && !a_potential) continue;  // a sphere A is only ever given posed
        ContactGeom g[kG];
        ContactGeom* gp[kG];
        PairWarm warm[kG];
        bool t[kG];
        for (int j = 0; j < m; ++j) {
          gp[j] = &g[j];
          warm[j] = W[j]->warm[f];
        }
        if (f == 0) F.in_lanes += pairs::potential_pairs(Ap, Bp, m, gp, warm, t, *totals[f], true);
        if (f == 1) F.in_lanes += pairs::potential_pairs(Ap, Bu, Bs, m, gp, warm, t, *totals[f], true);
        if (f == 2) F.in_lanes += pairs::potential_pairs(Au, As, Bu, Bs, m, gp, warm, t, *totals[f], true);
        if (f == 3) pairs::potential_pairs(Ap, Bu, Bs, m, gp, warm, t, *totals[f], false);
        if (f == 4) pairs::potential_pairs(Au, As, Bu, Bs, m, gp, warm, t, *totals[f], false);
        for (int j = 0; j < m; ++j) {
          ASSERT_EQ(t_one[j], t[j]) << "form " << f << " step " << step << " pair " << k0 + static_cast<std::size_t>(j);
          ASSERT_TRUE(same_bits(W[j]->warm_one.x, warm[j].x) && same_bits(W[j]->warm_one.w, warm[j].w))
              << "form " << f << " step " << step << " pair " << k0 + static_cast<std::size_t>(j);
          if (t_one[j]) {
            ASSERT_TRUE(same_contact(g_one[j], g[j]))
                << "form " << f << " step " << step << " pair " << k0 + static_cast<std::size_t>(j);
          }
          W[j]->warm[f] = warm[j];
        }
      }
      for (int j = 0; j < m; ++j) (t_one[j] ? F.touching : F.apart) += 1;
      // A group whose A is a sphere skips the both-unposed form: keep its warm starts in step.
      if (!a_potential)
        for (int j = 0; j < m; ++j) W[j]->warm[2] = W[j]->warm[4] = W[j]->warm_one;
      ++F.groups;
      k0 += static_cast<std::size_t>(m);
    }
    for (Walk& w : walks) {
      w.xb += w.drift + random_unit(rng) * (2e-3 * L);
      w.Rb = rotation(5e-3) * w.Rb;
      w.Ra = rotation(2e-3) * w.Ra;
    }
  }
}

void expect_same_counts(const PotentialStats& a, const PotentialStats& b) {
  EXPECT_EQ(a.solves, b.solves);
  EXPECT_EQ(a.fast, b.fast);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.fallbacks, b.fallbacks);
  EXPECT_EQ(a.nonconverged, b.nonconverged);
}

std::vector<Shape> test_shapes() {
  std::mt19937_64 rng(17);
  std::vector<Shape> shapes;
  Config c = test::tc105_case("II");
  const ShapeTemplate t = build_potential(c);
  shapes.push_back({t.geometry.as<PotentialGeometry>()});
  const double L = shapes[0].geom.bound_radius;
  shapes.push_back({test::geometry(test::cube_spec(0.4 * L, 0.1 * L, 0.3), 1.01 * (std::sqrt(3.0) * 0.4 + 0.1) * L)});
  // k = 0: two of them meet by their features; against a blended body its Hessian may be
  // singular (a failed pivot in the lanes).
  shapes.push_back({test::geometry(test::cube_spec(0.4 * L, 0.1 * L, 0.0), 1.01 * (std::sqrt(3.0) * 0.4 + 0.1) * L)});
  shapes.push_back({random_body(rng, 6, 0.5 * L, 0.08 * L, 0.2)});   // 12 planes
  shapes.push_back({random_body(rng, 14, 0.5 * L, 0.08 * L, 0.4)});  // 20 planes
  Shape sphere;
  sphere.sphere = true;
  sphere.radius = 0.6 * L;
  shapes.push_back(sphere);  // last: only ever A (a sphere-potential pair puts the sphere first)
  return shapes;
}

TEST(PotentialLanes, GroupsGiveTheOnePairBitsForEveryKindOfPair) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  const std::vector<Shape> shapes = test_shapes();
  Forms F;
  run_walks(shapes, {0, 1, 2, 3, 4, 5}, {0, 1, 2, 3, 4}, 17, F);
  for (const PotentialStats* s : {&F.posed, &F.b_unposed, &F.b_unposed_scalar}) expect_same_counts(F.one, *s);
  expect_same_counts(F.unposed, F.unposed_scalar);  // both skip the groups with a sphere A
  std::cout << F.groups << " groups: " << F.touching << " touching, " << F.apart << " not; "
            << F.one.solves << " solves, " << F.one.fast << " by the KKT Newton alone, "
            << F.one.solves - F.one.fast << " by the nested solve, " << F.one.iterations << " iterations\n";
  // Every outcome occurs: contacts, pairs proved apart, and KKT solves that fail to the nested one.
  EXPECT_GT(F.touching, 1000);
  EXPECT_GT(F.apart, 500);
  EXPECT_GT(F.one.solves - F.one.fast, 10u);
  if (cpu_has_lanes()) {
    EXPECT_GT(F.in_lanes, 5000);  // the lanes ran (not only the one-pair path)
  }
}

// More pairs than lanes in one call: taken kPairLanes at a time, in order.
TEST(PotentialLanes, MorePairsThanLanesGoInGroups) {
  const std::vector<Shape> shapes = test_shapes();
  const double L = shapes[0].geom.bound_radius;
  std::mt19937_64 rng(5);
  constexpr int m = 21;
  std::vector<WorldPotential> A(m), B(m);
  std::vector<const WorldPotential*> Ap(m), Bp(m);
  std::vector<ContactGeom> g1(m), g2(m);
  std::vector<ContactGeom*> gp(m);
  std::vector<PairWarm> w1(m), w2(m);
  bool t2[m];
  PotentialStats s1, s2;
  for (int j = 0; j < m; ++j) {
    A[static_cast<std::size_t>(j)] = shapes[0].pose(Vec3::Zero(), Mat3(Eigen::AngleAxisd(0.1 * j, random_unit(rng))));
    B[static_cast<std::size_t>(j)] = shapes[0].pose(random_unit(rng) * (1.2 * L), Mat3(Eigen::AngleAxisd(0.2 * j, random_unit(rng))));
    Ap[static_cast<std::size_t>(j)] = &A[static_cast<std::size_t>(j)];
    Bp[static_cast<std::size_t>(j)] = &B[static_cast<std::size_t>(j)];
    gp[static_cast<std::size_t>(j)] = &g2[static_cast<std::size_t>(j)];
  }
  pairs::potential_pairs(Ap.data(), Bp.data(), m, gp.data(), w2.data(), t2, s2, true);
  int touching = 0;
  for (int j = 0; j < m; ++j) {
    const auto u = static_cast<std::size_t>(j);
    const bool t1 = pairs::potential_pair(A[u], B[u], g1[u], w1[u], s1);
    ASSERT_EQ(t1, t2[j]) << j;
    ASSERT_TRUE(same_bits(w1[u].x, w2[u].x) && same_bits(w1[u].w, w2[u].w)) << j;
    if (t1) {
      ASSERT_TRUE(same_contact(g1[u], g2[u])) << j;
      ++touching;
    }
  }
  expect_same_counts(s1, s2);
  EXPECT_GT(touching, 5);
}

// A scene of one shape: every group has one geometry per side (its planes given to all lanes at
// once), as in a TC105 pile.
TEST(PotentialLanes, GroupsOfOneShapeGiveTheOnePairBits) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  const std::vector<Shape> shapes = test_shapes();
  Forms F;
  run_walks(shapes, {0}, {0}, 23, F);
  for (const PotentialStats* s : {&F.posed, &F.b_unposed, &F.unposed, &F.b_unposed_scalar, &F.unposed_scalar})
    expect_same_counts(F.one, *s);
  std::cout << F.groups << " groups: " << F.touching << " touching, " << F.apart << " not\n";
  EXPECT_GT(F.touching, 1000);
  EXPECT_GT(F.apart, 500);
  if (cpu_has_lanes()) {
    EXPECT_GT(F.in_lanes, 5000);
  }
}


// The wall minima on a cylinder shell and the deepest points 8 at once (potential_walls) against
// potential_wall one particle at a time: particles inside and outside a cylinder, some by its
// ends (the axial parameter at its bound), walked into the shell with rotations; a disk, a panel
// (over its middle, its sides and corners) and a nearly flat potential (its tie-break term not 0:
// its whole cylinder contact one at a time, its deepest points below the disk and the panel in
// lanes) in the same groups.
struct WallCounts {
  int touching = 0, apart = 0, in_lanes = 0, supports_in_lanes = 0;
  PotentialStats one, lanes;
};

/// The walks into the walls, `max_group` particles at most per potential_walls call; then
/// `rest_steps` steps of motions 1e-9 of the walks' (a settled pile: the warm starts are the
/// minima, and the last Newton steps' decrease is lost in rounding, so their line searches halve
/// many times).
void run_wall_walks(const std::vector<Shape>& shapes, int max_group, std::uint64_t seed, WallCounts& C,
                    int rest_steps = 0) {
  const double L = shapes[0].geom.bound_radius;
  Wall cyl;
  cyl.kind = kWallCylinder;
  cyl.origin = Vec3(0.3, -0.2, 0.1) * L;
  cyl.normal = Vec3(0.1, 0.2, 1.0).normalized();
  cyl.u = Vec3::UnitX();
  cyl.radius = 12 * L;
  cyl.axial_min = -3 * L;
  cyl.axial_max = 3 * L;
  // A narrow cylinder about as wide as a particle: its shell curves faster than the particle's
  // surface, so the reduced Hessian of the wall minimum is indefinite and its diagonal is shifted.
  Wall narrow = cyl;
  narrow.radius = 1.3 * L;
  Wall disk;
  disk.kind = kWallDisk;
  disk.origin = cyl.origin + cyl.normal * cyl.axial_min;
  disk.normal = cyl.normal;
  disk.radius = cyl.radius;
  const Vec3 e1 = (cyl.u - cyl.normal * cyl.normal.dot(cyl.u)).normalized(), e2 = cyl.normal.cross(e1);
  // A panel across the cylinder's other end, smaller than the disk: particles over its middle
  // and by its sides and corners.
  Wall panel;
  panel.kind = kWallPanel;
  panel.origin = cyl.origin + cyl.normal * cyl.axial_max;
  panel.normal = -cyl.normal;
  panel.u = e1;
  panel.v = e2;
  panel.half_u = 4 * L;
  panel.half_v = 3 * L;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  auto rotation = [&](double angle) { return Mat3(Eigen::AngleAxisd(angle, random_unit(rng))); };
  struct Walk {
    int shape;
    const Wall* wall;
    Mat3 R;
    Vec3 x, drift;
    pairs::WallWarm warm_one, warm_lanes;
  };
  std::vector<Walk> walks;
  for (int k = 0; k < 64; ++k) {
    Walk w;
    w.shape = static_cast<int>(rng() % shapes.size());
    w.wall = k % 7 == 6 ? &disk : &cyl;
    w.R = rotation(kPi * U(rng));
    const double phi = kPi * U(rng);
    const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
    const bool outside = k % 5 == 4;
    // Axial place: mostly within the shell, some by or past its ends.
    const double z = (k % 3 == 0 ? 3.6 * U(rng) : 2.5 * U(rng)) * L;
    const double r0 = outside ? cyl.radius + 2.2 * L : cyl.radius - 2.2 * L;
    w.x = cyl.origin + cyl.normal * z + radial * r0;
    w.drift = radial * ((outside ? -2.0 : 2.0) * L / 60);
    if (w.wall == &disk) {
      w.x = disk.origin + radial * (U(rng) * 8 * L) + disk.normal * (2.2 * L);
      w.drift = -disk.normal * (2.0 * L / 60);
    }
    if (k % 7 == 3) {  // over the panel, some beyond its sides
      w.wall = &panel;
      w.x = panel.origin + e1 * (5 * L * U(rng)) + e2 * (4 * L * U(rng)) + panel.normal * (2.2 * L);
      w.drift = -panel.normal * (2.0 * L / 60);
    }
    if (k % 11 == 10) {  // inside the narrow cylinder, from near its axis outward
      w.wall = &narrow;
      w.x = cyl.origin + cyl.normal * z + radial * (0.1 * L);
      w.drift = radial * (0.6 * L / 60);
    }
    walks.push_back(w);
  }
  PotentialStats& s_one = C.one;
  PotentialStats& s_lanes = C.lanes;
  int& touching = C.touching;
  int& apart = C.apart;
  for (int step = 0; step < 70 + rest_steps; ++step) {
    const double motion = step < 70 ? 1.0 : 1e-9;
    std::size_t k0 = 0;
    while (k0 < walks.size()) {
      const int m = std::min<int>(1 + static_cast<int>(rng() % static_cast<std::uint64_t>(max_group)),
                                  static_cast<int>(walks.size() - k0));
      constexpr int kMax = 64;
      WorldPotential A[kMax];
      const WorldPotential* Ap[kMax];
      const Wall* Wp[kMax];
      ContactGeom g_one[kMax], g_lanes[kMax];
      ContactGeom* gp[kMax];
      pairs::WallWarm warm[kMax];
      bool t_lanes[kMax];
      for (int j = 0; j < m; ++j) {
        Walk& w = walks[k0 + static_cast<std::size_t>(j)];
        A[j] = shapes[static_cast<std::size_t>(w.shape)].pose(w.x, w.R);
        Ap[j] = &A[j];
        Wp[j] = w.wall;
        gp[j] = &g_lanes[j];
        warm[j] = w.warm_lanes;
      }
      C.in_lanes += pairs::potential_walls(Ap, Wp, m, gp, warm, t_lanes, s_lanes, true, &C.supports_in_lanes);
      for (int j = 0; j < m; ++j) {
        Walk& w = walks[k0 + static_cast<std::size_t>(j)];
        const bool t_one = pairs::potential_wall(A[j], *w.wall, g_one[j], w.warm_one, s_one);
        const std::size_t id = k0 + static_cast<std::size_t>(j);
        ASSERT_EQ(t_one, t_lanes[j]) << "step " << step << " particle " << id;
        ASSERT_TRUE(same_bits(w.warm_one.q, warm[j].q) && w.warm_one.valid == warm[j].valid &&
                    same_bits(w.warm_one.p, warm[j].p) && same_bits(w.warm_one.mu, warm[j].mu))
            << "step " << step << " particle " << id;
        if (t_one) {
          ASSERT_TRUE(same_contact(g_one[j], g_lanes[j])) << "step " << step << " particle " << id;
          ++touching;
        } else {
          ++apart;
        }
        w.warm_lanes = warm[j];
      }
      k0 += static_cast<std::size_t>(m);
    }
    for (Walk& w : walks) {
      w.x += (w.drift + random_unit(rng) * (2e-3 * L)) * motion;
      w.R = rotation(5e-3 * motion) * w.R;
    }
  }
}

TEST(PotentialLanes, CylinderWallMinimaGiveTheOneParticleBits) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  std::vector<Shape> shapes = test_shapes();
  shapes.pop_back();  // no sphere
  {
    std::mt19937_64 g(3);
    const double L = shapes[0].geom.bound_radius;
    shapes.push_back({random_body(g, 4, 0.5 * L, 0.08 * L, 0.005)});  // nearly flat: tie-break > 0
  }
  WallCounts C;
  run_wall_walks(shapes, pairs::kPairLanes, 29, C);
  expect_same_counts(C.one, C.lanes);
  std::cout << C.touching << " touching, " << C.apart << " not; " << C.one.solves << " solves, "
            << C.one.iterations << " iterations, " << C.one.fallbacks << " fallbacks; "
            << C.in_lanes << " minima and " << C.supports_in_lanes << " deepest points in lanes\n";
  EXPECT_GT(C.touching, 1500);
  EXPECT_GT(C.apart, 300);
  if (cpu_has_lanes()) {
    EXPECT_GT(C.in_lanes, 1000);  // the lanes ran (not only the one-particle path)
    EXPECT_GT(C.supports_in_lanes, 1000);
  }
}

// TC105 potentials alone (every lane group of 4 planes), up to 64 particles per call (taken 8 at
// a time).
TEST(PotentialLanes, CylinderWallMinimaOfOneShapeInLargeCalls) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  std::vector<Shape> shapes = test_shapes();
  shapes.resize(1);
  WallCounts C;
  run_wall_walks(shapes, 64, 31, C);
  expect_same_counts(C.one, C.lanes);
  std::cout << C.touching << " touching, " << C.apart << " not; " << C.in_lanes << " minima and "
            << C.supports_in_lanes << " deepest points in lanes\n";
  EXPECT_GT(C.touching, 1500);
  if (cpu_has_lanes()) {
    EXPECT_GT(C.in_lanes, 1500);
    EXPECT_GT(C.supports_in_lanes, 1500);
  }
}

// The same walks, then particles all but at rest against the walls: most of a group's lanes end
// their line search at the first trial, and the one or two that halve on have their trials spread
// over the lanes (wall_min_lanes), which must leave each lane where the one-particle form ends.
TEST(PotentialLanes, CylinderWallMinimaAtRestGiveTheOneParticleBits) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  std::vector<Shape> shapes = test_shapes();
  shapes.pop_back();  // no sphere
  WallCounts C;
  run_wall_walks(shapes, pairs::kPairLanes, 37, C, 60);
  expect_same_counts(C.one, C.lanes);
  std::cout << C.touching << " touching, " << C.apart << " not; " << C.one.iterations << " iterations; "
            << C.in_lanes << " minima in lanes\n";
  EXPECT_GT(C.touching, 3000);
  if (cpu_has_lanes()) {
    EXPECT_GT(C.in_lanes, 3000);
  }
}

}  // namespace
}  // namespace ss
