// Level-set contact kernels against independent answers: a sphere held as a level set against an
// analytic sphere (the sphere element kernel, centre sampled in the grid) and against a plane
// (nodes), whose errors must fall with the voxel size at the measured order; the TC105 level set
// against the TC105 clump (sphere-sphere kernels of its members) in random relative poses; and
// the hard cases: a node at the edge of the narrow band, an overlap deeper than the band (counted,
// never a silent zero), a sphere centre outside the stored band (node fallback), a particle past
// a wall's edge.
#include "contact/pairs/levelset_contact.h"
#include "contact/pairs/sphere_sphere.h"
#include "contact/pairs/sphere_wall.h"
#include "core/error.h"
#include "support/levelset_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <vector>

namespace ss {
namespace {

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, 1);
  Vec3 v(N(rng), N(rng), N(rng));
  return v.normalized();
}

Quat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, 1);
  Quat q(N(rng), N(rng), N(rng), N(rng));
  return q.normalized();
}

constexpr double kR = 2e-3;  // sphere radius of the convergence tests

// RMS errors of the sphere-element kernel (analytic sphere of radius r at distance R + r - delta
// from the level-set sphere's centre, random directions and orientations) for voxel h.
struct Errors {
  double overlap = 0, normal = 0, force = 0;
};

Errors sphere_vs_sphere(double h) {
  // Exterior band wider than the sphere radius so that the centre is sampled in the grid.
  const ShapeTemplate t = test::levelset_sphere(kR, h, 50, 4, 1.6e-3 / h + 3);
  std::mt19937_64 rng(5);
  const double r = 1.5e-3, delta = 5e-5, kn = 1e5;
  Errors e;
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    const Vec3 u = random_unit(rng);
    const Quat q = random_quat(rng);
    const Vec3 xb(1e-4, -2e-4, 3e-4);
    const pairs::PosedLevelSet B = pairs::posed_levelset(test::lsg(t), xb, q.toRotationMatrix());
    const Vec3 c = xb + u * (kR + r - delta);
    ContactGeom ref;
    pairs::LevelSetContacts pc;
    pairs::LevelSetStats st;
    EXPECT_TRUE(pairs::sphere_levelset(c, r, B, pc, st));
    EXPECT_EQ(pc.n, 1);
    const ContactGeom& g = pc.c[0];
    EXPECT_EQ(st.sphere_fallbacks, 0u);
    EXPECT_TRUE(pairs::sphere_sphere(c, r, xb, kR, ref));
    e.overlap += std::pow((g.overlap - ref.overlap) / delta, 2);
    e.normal += (g.normal - ref.normal).squaredNorm();
    e.force += (kn * g.overlap * g.normal - kn * ref.overlap * ref.normal).squaredNorm() /
               std::pow(kn * delta, 2);
  }
  e.overlap = std::sqrt(e.overlap / n);
  e.normal = std::sqrt(e.normal / n);
  e.force = std::sqrt(e.force / n);
  return e;
}

// The same sphere level set (node spacing about h) on a plane: overlap delta of the lowest point.
Errors sphere_vs_plane(double h) {
  const ShapeTemplate t = test::levelset_sphere(kR, h);
  std::mt19937_64 rng(7);
  const Wall w = test::floor_panel(0.1);
  const double delta = 5e-5, kn = 1e5;
  Errors e;
  const int n = 100;
  for (int k = 0; k < n; ++k) {
    const Quat q = random_quat(rng);
    const Vec3 x(1e-3, 2e-3, kR - delta);
    const pairs::PosedLevelSet A = pairs::posed_levelset(test::lsg(t), x, q.toRotationMatrix());
    ContactGeom ref;
    pairs::LevelSetContacts pc;
    pairs::LevelSetStats st;
    EXPECT_TRUE(pairs::levelset_wall(A, w, pc, st));
    EXPECT_EQ(pc.n, 1);  // a sphere has one place of contact
    const ContactGeom& g = pc.c[0];
    EXPECT_TRUE(pairs::sphere_panel(x, kR, w, ref));
    e.overlap += std::pow((g.overlap - ref.overlap) / delta, 2);
    e.normal += (g.normal - ref.normal).squaredNorm();
    e.force += (kn * g.overlap * g.normal - kn * ref.overlap * ref.normal).squaredNorm() /
               std::pow(kn * delta, 2);
  }
  e.overlap = std::sqrt(e.overlap / n);
  e.normal = std::sqrt(e.normal / n);
  e.force = std::sqrt(e.force / n);
  return e;
}

// Measured (voxel R/5, R/10, R/20): trilinear sampling is second order in phi, so the overlap and
// the force fall by about 4 per halving; the normal (gradient of the interpolant) by about 2.
TEST(LevelSetPair, SphereElementConvergesSecondOrder) {
  const Errors e1 = sphere_vs_sphere(kR / 5), e2 = sphere_vs_sphere(kR / 10),
               e3 = sphere_vs_sphere(kR / 20);
  std::cout << "sphere-levelset RMS errors (overlap/delta, normal, force/F) at h = R/5, R/10, R/20:\n"
            << "  " << e1.overlap << " " << e2.overlap << " " << e3.overlap << "\n  " << e1.normal
            << " " << e2.normal << " " << e3.normal << "\n  " << e1.force << " " << e2.force << " "
            << e3.force << "\n";
  EXPECT_GT(e1.overlap / e2.overlap, 3.0);
  EXPECT_GT(e2.overlap / e3.overlap, 3.0);
  EXPECT_GT(e1.normal / e2.normal, 1.7);
  EXPECT_GT(e2.normal / e3.normal, 1.7);
  EXPECT_GT(e1.force / e2.force, 2.5);
  EXPECT_GT(e2.force / e3.force, 2.5);
  EXPECT_LT(e3.overlap, 0.05);
}

TEST(LevelSetPair, SphereOnPlaneConvergesWithVoxelAndNodes) {
  const Errors e1 = sphere_vs_plane(kR / 5), e2 = sphere_vs_plane(kR / 10),
               e3 = sphere_vs_plane(kR / 20);
  std::cout << "levelset-plane RMS errors (overlap/delta, normal, force/F) at h = R/5, R/10, R/20 "
               "(node spacing ~ h):\n"
            << "  " << e1.overlap << " " << e2.overlap << " " << e3.overlap << "\n  " << e1.normal
            << " " << e2.normal << " " << e3.normal << "\n  " << e1.force << " " << e2.force << " "
            << e3.force << "\n";
  EXPECT_GT(e1.overlap / e2.overlap, 3.0);
  EXPECT_GT(e2.overlap / e3.overlap, 3.0);
  EXPECT_LT(e3.normal, 1e-12);  // the wall's normal
  EXPECT_GT(e2.force / e3.force, 3.0);
}


// The clump's answer: the sum of the sphere-sphere contacts of the members (reference points of
// the level-set template, i.e. the same four spheres in the same body frame).
struct ClumpAnswer {
  Vec3 f = Vec3::Zero(), torque = Vec3::Zero();
  int contacts = 0;
  double max_overlap = 0;
};
ClumpAnswer clump_answer(const ShapeTemplate& t, const Vec3& xa, const Mat3& Ra, const Vec3& xb,
                         const Mat3& Rb, double r, double kn) {
  ClumpAnswer c;
  for (const Vec3& pa : t.reference_points)
    for (const Vec3& pb : t.reference_points) {
      ContactGeom g;
      if (!pairs::sphere_sphere(xa + Ra * pa, r, xb + Rb * pb, r, g)) continue;
      ++c.contacts;
      c.max_overlap = std::max(c.max_overlap, g.overlap);
      const Vec3 f = kn * g.overlap * g.normal;
      c.f += f;
      c.torque += (g.point - xa).cross(f);
    }
  return c;
}

// TC105 level set against the TC105 clump in the same poses: random orientations and directions,
// B moved along the direction until the clump's overlap is 50 um (poses where the clump touches at
// more than one member pair are skipped: there the one-contact aggregation differs by design).
// The force and torque differences (linear spring) fall with the voxel (node spacing ~ h).
TEST(LevelSetPair, Tc105LevelSetConvergesToTheClump) {
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  const double kn = 6e4, delta = 5e-5;
  const double fracs[3] = {0.08, 0.04, 0.02};
  ShapeTemplate ts[3];
  for (int i = 0; i < 3; ++i) ts[i] = test::levelset_tc105(fracs[i]);
  std::mt19937_64 rng(11);
  double ef[3] = {0, 0, 0}, et[3] = {0, 0, 0};
  int used = 0;
  for (int trial = 0; trial < 40 && used < 12; ++trial) {
    const Mat3 Ra = random_quat(rng).toRotationMatrix(), Rb = random_quat(rng).toRotationMatrix();
    const Vec3 u = random_unit(rng);
    // March B in from 12 mm, then bisect on the clump's largest member overlap.
    double s_hi = 0.012, s_lo = s_hi;
    const ShapeTemplate& t0 = ts[2];
    while (clump_answer(t0, Vec3::Zero(), Ra, -s_lo * u, Rb, r, kn).max_overlap < delta) {
      s_hi = s_lo;
      s_lo -= 2e-5;
    }
    for (int it = 0; it < 60; ++it) {
      const double sm = 0.5 * (s_lo + s_hi);
      (clump_answer(t0, Vec3::Zero(), Ra, -sm * u, Rb, r, kn).max_overlap < delta ? s_hi : s_lo) = sm;
    }
    const Vec3 xb = -0.5 * (s_lo + s_hi) * u;
    const ClumpAnswer ref = clump_answer(t0, Vec3::Zero(), Ra, xb, Rb, r, kn);
    if (ref.contacts != 1) continue;
    ++used;
    for (int i = 0; i < 3; ++i) {
      // The same physical pose for template i: its body frame differs from t0's (principal
      // axes of a nearly isotropic body are arbitrary); map through the common input frame.
      const LevelSetGeometry &gi = test::lsg(ts[i]), &g0 = test::lsg(t0);
      const Mat3 M = g0.rot.transpose() * gi.rot;
      const Vec3 o = g0.rot.transpose() * (gi.off - g0.off);
      const auto A = pairs::posed_levelset(gi, Ra * o, Ra * M);
      const auto B = pairs::posed_levelset(gi, xb + Rb * o, Rb * M);
      pairs::LevelSetContacts pc;
      pairs::LevelSetStats st;
      // On a coarse grid no node may reach 50 um into the other body: then the force is zero
      // and the difference is the whole force.
      const bool touch = pairs::levelset_levelset(A, B, pc, st);
      if (i == 2) {
        EXPECT_TRUE(touch);
      }
      EXPECT_EQ(st.band_limited, 0u);
      // The sum over the patches (sub-contacts) about A's clump centre (the origin).
      Vec3 f = Vec3::Zero(), tq = Vec3::Zero();
      for (int k = 0; k < pc.n; ++k) {
        const Vec3 fk = kn * pc.c[k].overlap * pc.c[k].normal;
        f += fk;
        tq += pc.c[k].point.cross(fk);
      }
      ef[i] += (f - ref.f).squaredNorm() / ref.f.squaredNorm();
      et[i] += (tq - ref.torque).squaredNorm() / std::pow(ref.f.norm() * 4.3e-3, 2);
    }
  }
  ASSERT_GE(used, 8);
  for (int i = 0; i < 3; ++i) {
    ef[i] = std::sqrt(ef[i] / used);
    et[i] = std::sqrt(et[i] / used);
  }
  std::cout << "TC105 levelset vs clump, " << used << " poses, RMS relative force / torque "
            << "differences at voxel 0.08, 0.04, 0.02 d_eq: " << ef[0] << " " << ef[1] << " "
            << ef[2] << " / " << et[0] << " " << et[1] << " " << et[2] << "\n";
  // Measured: 0.99, 0.32, 0.088 (force) and 0.31, 0.10, 0.028 (torque): about second order.
  EXPECT_GT(ef[0] / ef[1], 2.5);
  EXPECT_GT(ef[1] / ef[2], 2.5);
  EXPECT_GT(et[0] / et[2], 6.0);
  EXPECT_LT(ef[2], 0.1);
}

// Every contact of two results equal to the last bit (overlap, normal, point); the counts are
// asserted by the caller.
void expect_same_contacts(const pairs::LevelSetContacts& c1, const pairs::LevelSetContacts& c2, int tag) {
  for (int k = 0; k < std::min(c1.n, c2.n); ++k) {
    EXPECT_EQ(c1.c[k].overlap, c2.c[k].overlap) << tag;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(c1.c[k].normal[i], c2.c[k].normal[i]) << tag;
      EXPECT_EQ(c1.c[k].point[i], c2.c[k].point[i]) << tag;
    }
  }
}

// The kernel's culling (the distance bound that skips clusters far from the other body, the
// per-cell bit that skips nodes whose cell has no negative corner) changes no result: the same
// pairs with both culls switched off give the same contacts bit for bit, in poses from deep
// overlap to apart by more than the stored band; and the culls skip most of the work.
TEST(LevelSetPair, CullingChangesNoResult) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  LevelSetGeometry plain = g;  // the same geometry without either cull
  plain.bound = DistanceBound{};
  plain.grid.cell_negative.clear();
  ASSERT_FALSE(g.bound.D.empty());
  ASSERT_FALSE(g.grid.cell_negative.empty());
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> U(0, 1);
  int touching = 0, apart = 0;
  std::uint64_t samples_culled = 0, samples_plain = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Mat3 Ra = random_quat(rng).toRotationMatrix(), Rb = random_quat(rng).toRotationMatrix();
    // Centre distance from deep overlap (5 mm) to beyond the bounding spheres (11 mm).
    const Vec3 xb = random_unit(rng) * (5e-3 + 6e-3 * U(rng));
    pairs::LevelSetContacts c1, c2;
    pairs::LevelSetStats s1, s2;
    const bool t1 = pairs::levelset_levelset(pairs::posed_levelset(g, Vec3::Zero(), Ra),
                                             pairs::posed_levelset(g, xb, Rb), c1, s1);
    const bool t2 = pairs::levelset_levelset(pairs::posed_levelset(plain, Vec3::Zero(), Ra),
                                             pairs::posed_levelset(plain, xb, Rb), c2, s2);
    ASSERT_EQ(t1, t2) << trial;
    ASSERT_EQ(c1.n, c2.n) << trial;
    expect_same_contacts(c1, c2, trial);
    EXPECT_EQ(s1.band_limited, s2.band_limited);
    EXPECT_EQ(s1.patch_merges, s2.patch_merges);
    if (!t1) {  // the poses a settled pile has most of: near but apart
      samples_culled += s1.node_samples;
      samples_plain += s2.node_samples;
    }
    (t1 ? touching : apart) += 1;
  }
  std::cout << "culling: " << touching << " touching and " << apart << " apart poses; node samples "
            << "of those apart " << samples_culled << " against " << samples_plain << " without the culls\n";
  EXPECT_GT(touching, 100);
  EXPECT_GT(apart, 50);
  EXPECT_LT(samples_culled * 4, samples_plain);
}

// The node lists a pair keeps between steps change no result: along random relative motions
// (small steps that reuse a list, larger ones that leave its margin, rotations, from apart into
// deep overlap) the kept lists give the contacts of the full test bit for bit, with the same
// grid samples, and are made again only when the motion leaves the margin. A pair in deep overlap,
// whose list would be too long, keeps none and takes the full test.
TEST(LevelSetPair, NodeListsChangeNoResult) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(0, 1);
  constexpr int K = pairs::kLevelSetSlots;
  int steps = 0, touching = 0, reused = 0, full = 0;
  std::uint64_t builds = 0, samples_kept = 0, samples_full = 0;
  for (int walk = 0; walk < 40; ++walk) {
    std::vector<double> state(K * pairs::kLevelSetListState, 0.0);  // a new candidate's zeros
    pairs::LevelSetLists lists;
    for (int k = 0; k < K; ++k) lists.row[k] = &state[static_cast<std::size_t>(k) * pairs::kLevelSetListState];
    Quat qa = random_quat(rng), qb = random_quat(rng);
    Vec3 xb = random_unit(rng) * (6e-3 + 4e-3 * U(rng));
    const Vec3 to_a = -xb.normalized();
    // Steps of 1 um to 0.3 mm and small rotations, drifting towards the other body.
    const double step = std::pow(10.0, -6.0 + 2.5 * U(rng));
    for (int i = 0; i < 60; ++i, ++steps) {
      xb += step * (0.5 * to_a + random_unit(rng));
      const Vec3 w = random_unit(rng) * (step / 4e-3);
      qb = (Quat(Eigen::AngleAxisd(w.norm(), w.normalized())) * qb).normalized();
      qa = (Quat(Eigen::AngleAxisd(0.5 * w.norm(), random_unit(rng))) * qa).normalized();
      const pairs::PosedLevelSet A = pairs::posed_levelset(g, Vec3::Zero(), qa.toRotationMatrix());
      const pairs::PosedLevelSet B = pairs::posed_levelset(g, xb, qb.toRotationMatrix());
      pairs::LevelSetContacts c1, c2;
      pairs::LevelSetStats s1, s2;
      const bool t1 = pairs::levelset_levelset(A, B, c1, s1, &lists);
      const bool t2 = pairs::levelset_levelset(A, B, c2, s2);
      ASSERT_EQ(t1, t2) << walk << " " << i;
      ASSERT_EQ(c1.n, c2.n) << walk << " " << i;
      for (int k = 0; k < c1.n; ++k) {
        ASSERT_EQ(c1.c[k].overlap, c2.c[k].overlap) << walk << " " << i;
        for (int j = 0; j < 3; ++j) {
          ASSERT_EQ(c1.c[k].normal[j], c2.c[k].normal[j]) << walk << " " << i;
          ASSERT_EQ(c1.c[k].point[j], c2.c[k].point[j]) << walk << " " << i;
        }
      }
      // The lists sample only nodes that can be inside (fewer, never more); the hits are the same.
      EXPECT_LE(s1.node_samples, s2.node_samples);
      samples_kept += s1.node_samples;
      samples_full += s2.node_samples;
      EXPECT_EQ(s1.band_limited, s2.band_limited);
      EXPECT_EQ(s1.patch_merges, s2.patch_merges);
      builds += s1.list_builds;
      reused += s1.list_builds == 0 ? 1 : 0;
      full += (state[15] < 0 ? 1 : 0) + (state[2 * pairs::kLevelSetListState + 15] < 0 ? 1 : 0);
      touching += t1 ? 1 : 0;
    }
  }
  std::cout << "node lists: " << steps << " steps (" << touching << " touching), " << builds
            << " lists made, " << reused << " steps on kept lists, " << full
            << " directions on the full test (list too long); node samples " << samples_kept
            << " against " << samples_full << " in the full test\n";
  EXPECT_GT(touching, 300);
  EXPECT_GT(reused, 600);             // the small steps keep their lists
  EXPECT_GT(builds, 200u);            // the large ones make them again
  EXPECT_LT(builds, 2u * steps);
  EXPECT_GT(full, 0);                 // deep overlaps go to the full test
  EXPECT_LT(samples_kept, samples_full);
  // A state this code did not write (a checkpoint of another case): indices beyond the node
  // set, a NaN header, a length beyond the capacity; each is made again, with the full result.
  std::vector<double> state(K * pairs::kLevelSetListState, 0.0);
  pairs::LevelSetLists lists;
  for (int k = 0; k < K; ++k) lists.row[k] = &state[static_cast<std::size_t>(k) * pairs::kLevelSetListState];
  const pairs::PosedLevelSet A = pairs::posed_levelset(g, Vec3::Zero(), random_quat(rng).toRotationMatrix());
  const pairs::PosedLevelSet B = pairs::posed_levelset(g, Vec3(6.5e-3, 1e-3, 0), random_quat(rng).toRotationMatrix());
  pairs::LevelSetContacts ref;
  pairs::LevelSetStats sref;
  ASSERT_TRUE(pairs::levelset_levelset(A, B, ref, sref));
  for (int bad = 0; bad < 4; ++bad) {
    pairs::LevelSetContacts c;
    pairs::LevelSetStats st;
    ASSERT_TRUE(pairs::levelset_levelset(A, B, c, st, &lists));  // a valid list first
    ASSERT_GT(state[15], 1.0);
    if (bad == 0) state[16] = 65535.0 * (1 + 65536.0 + 65536.0 * 65536.0);  // indices 65535
    if (bad == 1) state[0] = std::nan("");
    if (bad == 2) state[15] = pairs::kLevelSetListNodes + 5.0;
    if (bad == 3) state[16] = -1.0;
    pairs::LevelSetStats s2;
    ASSERT_TRUE(pairs::levelset_levelset(A, B, c, s2, &lists));
    EXPECT_GE(s2.list_builds, 1u) << bad;
    ASSERT_EQ(c.n, ref.n) << bad;
    for (int k = 0; k < c.n; ++k) {
      EXPECT_EQ(c.c[k].overlap, ref.c[k].overlap) << bad;
      EXPECT_EQ(c.c[k].point, ref.c[k].point) << bad;
    }
  }
}

// The culls' two bounds against brute force: a point whose sample is negative always has its
// cell's bit set; the distance bound never exceeds the distance to the nearest of a fine set of
// points where the sample is negative (a subset of the region the bound is to), and is within
// the stated slack of it (one voxel diagonal, half a lattice diagonal, one storage unit, the
// fine set's own spacing) where it is below its cap.
TEST(LevelSetPair, CullingBoundsAgainstBruteForce) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  const DenseLevelSet& d = g.grid;
  const DistanceBound& b = g.bound;
  std::vector<Vec3> neg;  // negative samples on a lattice of h / 3 (grid frame)
  const double fs = d.h / 3;
  for (double z = d.origin.z(); z < d.origin.z() + (d.nz - 1) * d.h; z += fs)
    for (double y = d.origin.y(); y < d.origin.y() + (d.ny - 1) * d.h; y += fs)
      for (double x = d.origin.x(); x < d.origin.x() + (d.nx - 1) * d.h; x += fs) {
        const Vec3 p(x, y, z);
        const LevelSetSample s = d.sample(p, false);
        if (s.phi < 0) {
          EXPECT_TRUE(d.maybe_negative(p));
          // Only the points near the surface can be nearest to an outside point.
          if (s.phi > -2 * d.h) neg.push_back(p);
        }
      }
  ASSERT_GT(neg.size(), 1000u);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> U(-1, 1);
  const double reach = g.bound_radius + 4e-3, cap = 255 * b.unit;
  const double slack = std::sqrt(3.0) * d.h + 0.5 * std::sqrt(3.0) * b.s + b.unit + std::sqrt(3.0) * fs;
  int below_cap = 0, culled_cells = 0, outside = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 x = g.off + reach * Vec3(U(rng), U(rng), U(rng));
    double dn = 1e300;
    for (const Vec3& p : neg) dn = std::min(dn, (x - p).norm());
    const double lo = b.lower(x);
    EXPECT_LE(lo, dn + 1e-15) << k;
    if (d.sample(x, false).phi > 0) {
      ++outside;
      if (dn + slack < cap - b.unit) {
        ++below_cap;
        EXPECT_GE(lo, dn - slack) << k;
      }
      if (!d.maybe_negative(x)) ++culled_cells;
    }
  }
  EXPECT_GT(below_cap, 200);
  EXPECT_GT(culled_cells, outside * 9 / 10);  // most outside points need no sample at all
  // maybe_negative_near(x, r) false: no point of the box about x of half-width r is in a cell
  // with a negative corner (corners and random points of the box, near the surface).
  int near_false = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vec3 x = neg[static_cast<std::size_t>(k * 7919) % neg.size()] + 2 * d.h * Vec3(U(rng), U(rng), U(rng));
    const double r = d.h * (0.5 + 0.25 * U(rng));  // 0.25 h to 0.75 h
    if (d.maybe_negative_near(x, r)) continue;
    ++near_false;
    for (int c = 0; c < 8; ++c)
      EXPECT_FALSE(d.maybe_negative(x + r * Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1))) << k;
    for (int j = 0; j < 20; ++j) EXPECT_FALSE(d.maybe_negative(x + r * Vec3(U(rng), U(rng), U(rng)))) << k;
  }
  EXPECT_GT(near_false, 100);  // measured: 167 of the 4000 points
}

// Two TC105 bodies facing each other edge to edge: A's lobes 0 and 1 touch B's lobes 0 and 1
// (B = A turned half a turn about the edge direction e, moved out along u, the direction from the
// centre to the edge's middle), each pair with overlap delta, the other lobes apart. Q turns the
// whole scene. Returns B's pose; e and u in the world frame.
struct EdgePose {
  Vec3 xb, e, u;
  Mat3 Rb;
};
EdgePose edge_to_edge(const ShapeTemplate& t, const Mat3& Q, double r, double delta) {
  const Vec3 p0 = t.reference_points[0], p1 = t.reference_points[1];
  const Vec3 m = 0.5 * (p0 + p1), e = (p1 - p0).normalized(), u = m.normalized();
  const Mat3 Rb = Eigen::AngleAxisd(kPi, e).toRotationMatrix();
  const Vec3 xb = 2 * m + u * (2 * r - delta);
  return {Q * xb, Q * e, Q * u, Q * Rb};
}

// The clump's member contacts in a pose (sphere-sphere kernels of the reference points).
std::vector<ContactGeom> clump_contacts(const ShapeTemplate& t, const Vec3& xa, const Mat3& Ra,
                                        const Vec3& xb, const Mat3& Rb, double r) {
  std::vector<ContactGeom> out;
  for (const Vec3& pa : t.reference_points)
    for (const Vec3& pb : t.reference_points) {
      ContactGeom g;
      if (pairs::sphere_sphere(xa + Ra * pa, r, xb + Rb * pb, r, g)) out.push_back(g);
    }
  return out;
}

// The margin of a pair's lists follows its motion, and no margin changes a result. A pair in
// contact (two lobe pairs touching edge to edge) trembles by 0.02 to 2 um a step as in a settled
// pile, is shaken by 20 to 80 um steps for a while, then trembles again: every step's contacts and
// hits are bit for bit those of the full test; while it trembles its lists narrow to the finest
// margin (h / 128) and sample far fewer nodes than the full test; the shaking widens them.
TEST(LevelSetPair, NodeListMarginFollowsTheMotionAndChangesNoResult) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> U(0, 1);
  constexpr int K = pairs::kLevelSetSlots;
  std::vector<double> state(K * pairs::kLevelSetListState, 0.0);
  pairs::LevelSetLists lists;
  for (int k = 0; k < K; ++k) lists.row[k] = &state[static_cast<std::size_t>(k) * pairs::kLevelSetListState];
  // The level of each direction's list (the last double of its second row: level + 8 age).
  auto level = [&](int dir) { return static_cast<int>(std::fmod(state[(2 * dir + 2) * pairs::kLevelSetListState - 1], 8.0)); };
  const Mat3 Q = random_quat(rng).toRotationMatrix();
  const EdgePose p = edge_to_edge(t, Q, r, 0.05 * r);
  const Vec3 xb0 = p.xb;
  Vec3 xb = xb0;
  Quat qb(p.Rb);
  int max_level[2] = {0, 0}, level_after_shake[2] = {9, 9};
  std::uint64_t calm_kept = 0, calm_full = 0;
  int touching = 0;
  for (int i = 0; i < 1500; ++i) {
    const bool shake = i >= 700 && i < 760;
    const double step = shake ? 2e-5 + 6e-5 * U(rng) : std::pow(10.0, -7.7 + 2.0 * U(rng));
    // A random walk held near the start (so that the pair stays in contact).
    xb += step * random_unit(rng) - 0.02 * (xb - xb0);
    const Vec3 w = random_unit(rng) * (step / (4 * r));
    qb = (Quat(Eigen::AngleAxisd(w.norm(), w.normalized())) * qb).normalized();
    const pairs::PosedLevelSet A = pairs::posed_levelset(g, Vec3::Zero(), Q);
    const pairs::PosedLevelSet B = pairs::posed_levelset(g, xb, qb.toRotationMatrix());
    pairs::LevelSetContacts c1, c2;
    pairs::LevelSetStats s1, s2;
    const bool t1 = pairs::levelset_levelset(A, B, c1, s1, &lists);
    const bool t2 = pairs::levelset_levelset(A, B, c2, s2);
    ASSERT_EQ(t1, t2) << i;
    ASSERT_EQ(c1.n, c2.n) << i;
    for (int k = 0; k < c1.n; ++k) {
      ASSERT_EQ(c1.c[k].overlap, c2.c[k].overlap) << i;
      ASSERT_EQ(c1.c[k].normal, c2.c[k].normal) << i;
      ASSERT_EQ(c1.c[k].point, c2.c[k].point) << i;
    }
    ASSERT_LE(s1.node_samples, s2.node_samples) << i;
    touching += t1 ? 1 : 0;
    for (int dir = 0; dir < 2; ++dir) {
      if (i < 700) max_level[dir] = std::max(max_level[dir], level(dir));
      if (i == 765) level_after_shake[dir] = level(dir);
    }
    if (i >= 400 && i < 700) {
      calm_kept += s1.node_samples;
      calm_full += s2.node_samples;
    }
  }
  std::cout << "margin levels reached " << max_level[0] << " and " << max_level[1] << ", after the shaking "
            << level_after_shake[0] << " and " << level_after_shake[1] << "; calm node samples " << calm_kept
            << " against " << calm_full << " in the full test\n";
  EXPECT_EQ(touching, 1500);
  EXPECT_EQ(max_level[0], 6);
  EXPECT_EQ(max_level[1], 6);
  EXPECT_LE(level_after_shake[0], 2);
  EXPECT_LE(level_after_shake[1], 2);
  EXPECT_LT(calm_kept * 2, calm_full);
}

// A list is used only within its margin: pairs brought just into touch, a list made there
// (margin delta = h / 4, a new list's), then moved straight towards each other by 0.9 delta (the
// list is kept) and by 1.9 delta from where it was made (it must be made again: the nodes it left
// out can be inside by then). Both times the contacts are those of the full test, bit for bit.
TEST(LevelSetPair, NodeListsAreMadeAgainOnceTheMotionLeavesTheMargin) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  const double delta = 0.25 * g.grid.h;
  std::mt19937_64 rng(43);
  constexpr int K = pairs::kLevelSetSlots;
  int kept = 0, made = 0, deeper = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Mat3 Ra = random_quat(rng).toRotationMatrix(), Rb = random_quat(rng).toRotationMatrix();
    const Vec3 dir = random_unit(rng);
    const pairs::PosedLevelSet A = pairs::posed_levelset(g, Vec3::Zero(), Ra);
    auto touches = [&](double dist) {
      pairs::LevelSetContacts c;
      pairs::LevelSetStats st;
      return pairs::levelset_levelset(A, pairs::posed_levelset(g, dist * dir, Rb), c, st);
    };
    double lo = 3e-3, hi = 12e-3;  // touching at lo, apart at hi
    if (!touches(lo) || touches(hi)) continue;
    for (int it = 0; it < 40; ++it) (touches(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
    std::vector<double> state(K * pairs::kLevelSetListState, 0.0);
    pairs::LevelSetLists lists;
    for (int k = 0; k < K; ++k) lists.row[k] = &state[static_cast<std::size_t>(k) * pairs::kLevelSetListState];
    int n0 = 0;
    for (const double f : {0.0, 0.9, 1.9}) {
      const pairs::PosedLevelSet B = pairs::posed_levelset(g, (hi - f * delta) * dir, Rb);
      pairs::LevelSetContacts c1, c2;
      pairs::LevelSetStats s1, s2;
      const bool t1 = pairs::levelset_levelset(A, B, c1, s1, &lists);
      const bool t2 = pairs::levelset_levelset(A, B, c2, s2);
      ASSERT_EQ(t1, t2) << trial << " " << f;
      ASSERT_EQ(c1.n, c2.n) << trial << " " << f;
      for (int k = 0; k < c1.n; ++k) {
        ASSERT_EQ(c1.c[k].overlap, c2.c[k].overlap) << trial << " " << f;
        ASSERT_EQ(c1.c[k].point, c2.c[k].point) << trial << " " << f;
      }
      if (f == 0.9) kept += s1.list_builds == 0 ? 1 : 0;
      if (f == 1.9) made += s1.list_builds == 2 ? 1 : 0;
      if (f == 0.0) n0 = static_cast<int>(s2.node_samples);
      if (f == 1.9 && static_cast<int>(s2.node_samples) > n0) ++deeper;
    }
  }
  std::cout << "lists kept at 0.9 delta in " << kept << " poses, made again at 1.9 delta in " << made
            << "; " << deeper << " poses sample more nodes at 1.9 delta\n";
  EXPECT_GT(kept, 200);
  EXPECT_EQ(made, kept);
  EXPECT_GT(deeper, 100);
}

// The Lipschitz constant of the interpolant, which the lists' phi test relies on, against brute
// force: random pairs of points in the box, near the surface and across it, never differ in phi
// by more than lipschitz times their distance, and the bound is not loose (a signed distance
// changes at rate 1, so at most sqrt(3) and a little more for the grid's rounding).
TEST(LevelSetPair, LipschitzBoundOfTheInterpolant) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const DenseLevelSet& d = test::lsg(t).grid;
  ASSERT_GT(d.lipschitz, 0);
  EXPECT_LT(d.lipschitz, 1.2 * std::sqrt(3.0));
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> U(0, 1);
  const Vec3 span((d.nx - 1) * d.h, (d.ny - 1) * d.h, (d.nz - 1) * d.h);
  double worst = 0;
  for (int k = 0; k < 200000; ++k) {
    const Vec3 x = d.origin + Vec3(U(rng) * span.x(), U(rng) * span.y(), U(rng) * span.z()) * 0.999999;
    const Vec3 y = x + random_unit(rng) * (d.h * std::pow(10.0, -3.0 + 3.5 * U(rng)));
    if (!d.in_box(x) || !d.in_box(y)) continue;
    const double dp = std::abs(d.sample(y, false).phi - d.sample(x, false).phi);
    worst = std::max(worst, dp / (y - x).norm());
  }
  std::cout << "largest |dphi| / |dx| seen " << worst << ", bound " << d.lipschitz << "\n";
  EXPECT_LE(worst, d.lipschitz);
  EXPECT_GT(worst, 0.5);  // the sampling found the steep places
}

// Two separate lobe contacts of two TC105 level sets are two patches (sub-contacts), each with
// the overlap, normal and point of the corresponding sphere-sphere contact of the clump in the
// same pose, within the voxel's accuracy (voxel h = 0.03 d_eq = 0.2 mm, overlap 0.1 mm).
TEST(LevelSetPair, TwoLobePairsGiveTwoContactsLikeTheClump) {
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  const ShapeTemplate t = test::levelset_tc105(0.03);
  const LevelSetGeometry& g = test::lsg(t);
  const double h = g.grid.h, delta = 1e-4;
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 4; ++trial) {
    const Mat3 Q = trial == 0 ? Mat3::Identity() : random_quat(rng).toRotationMatrix();
    const EdgePose P = edge_to_edge(t, Q, r, delta);
    const std::vector<ContactGeom> ref = clump_contacts(t, Vec3::Zero(), Q, P.xb, P.Rb, r);
    ASSERT_EQ(ref.size(), 2u);
    const auto A = pairs::posed_levelset(g, Vec3::Zero(), Q);
    const auto B = pairs::posed_levelset(g, P.xb, P.Rb);
    pairs::LevelSetContacts pc;
    pairs::LevelSetStats st;
    ASSERT_TRUE(pairs::levelset_levelset(A, B, pc, st));
    ASSERT_EQ(pc.n, 2) << "trial " << trial;
    EXPECT_EQ(st.patch_merges, 0u);
    for (const ContactGeom& c : ref) {
      // The patch nearest this member contact.
      int k = (pc.c[0].point - c.point).norm() < (pc.c[1].point - c.point).norm() ? 0 : 1;
      const ContactGeom& got = pc.c[k];
      std::cout << "trial " << trial << ": overlap " << got.overlap << " (clump " << c.overlap
                << "), normal error " << (got.normal - c.normal).norm() << ", point error "
                << (got.point - c.point).norm() << " m (voxel " << h << ")\n";
      EXPECT_NEAR(got.overlap, c.overlap, 0.15 * h);
      EXPECT_LT((got.normal - c.normal).norm(), 0.05);
      EXPECT_LT((got.point - c.point).norm(), h);
      EXPECT_NEAR(got.r_eff, 0.5 * r, 1e-12);
    }
    EXPECT_GT((pc.c[0].point - pc.c[1].point).norm(), 0.5 * r);
  }
}

// A TC105 level set on a panel with one face of the tetrahedron down stands on three lobes:
// three patches, each the sphere-panel contact of its lobe.
TEST(LevelSetPair, ThreeLobesOnAPanelGiveThreeContacts) {
  Config cfg = Config::tc105();
  const double r = cfg.number("particle.sphere_radius", Bounds::positive());
  const ShapeTemplate t = test::levelset_tc105(0.03);
  const LevelSetGeometry& g = test::lsg(t);
  const double h = g.grid.h, delta = 5e-5;
  const Wall w = test::floor_panel(0.1);
  const auto& P = t.reference_points;
  const Vec3 f = ((P[0] + P[1] + P[2]) / 3.0).normalized();  // out of the face of lobes 0, 1, 2
  const Mat3 R = Quat::FromTwoVectors(f, -Vec3::UnitZ()).toRotationMatrix();
  const Vec3 x(1e-3, -2e-3, r - delta - (R * P[0]).z());
  const auto A = pairs::posed_levelset(g, x, R);
  pairs::LevelSetContacts pc;
  pairs::LevelSetStats st;
  ASSERT_TRUE(pairs::levelset_wall(A, w, pc, st));
  ASSERT_EQ(pc.n, 3);
  for (int i = 0; i < 3; ++i) {
    ContactGeom ref;
    ASSERT_TRUE(pairs::sphere_panel(x + R * P[i], r, w, ref));
    int best = 0;
    for (int k = 1; k < pc.n; ++k)
      if ((pc.c[k].point - ref.point).norm() < (pc.c[best].point - ref.point).norm()) best = k;
    const ContactGeom& c = pc.c[best];
    EXPECT_NEAR(c.overlap, ref.overlap, 0.15 * h);
    EXPECT_LT((c.normal - ref.normal).norm(), 1e-12);
    EXPECT_LT((c.point - ref.point).norm(), h);
  }
}

// Two level-set spheres (R = 2 mm, h = R/10, band 4 h = 0.8 mm): at an overlap of 0.4 mm every
// sampled cell lies in the band and the overlap is right; at 1.2 mm (deeper than the band) the
// deepest nodes are counted as band-limited and the overlap is clamped near the band depth: the
// contact is still reported, never a silent zero.
TEST(LevelSetPair, NodesAtTheEdgeOfAndBeyondTheBand) {
  const double h = kR / 10;
  const ShapeTemplate t = test::levelset_sphere(kR, h);
  const auto A = pairs::posed_levelset(test::lsg(t), Vec3::Zero(), Mat3::Identity());
  for (double delta : {0.4e-3, 1.2e-3}) {
    const auto B = pairs::posed_levelset(test::lsg(t), Vec3(0, 0, -(2 * kR - delta)), Mat3::Identity());
    pairs::LevelSetContacts pc;
    pairs::LevelSetStats st;
    ASSERT_TRUE(pairs::levelset_levelset(A, B, pc, st));
    // Overlaps this deep (a tenth of the diameter and more) spread the contact wider than the
    // patch radius (half the curvature radius), so it splits into patches: the first, deepest,
    // patch carries the overlap; the overlap-weighted normal of the patches is the common normal.
    ASSERT_GE(pc.n, 1);
    const ContactGeom& g = pc.c[0];
    Vec3 nsum = Vec3::Zero();
    for (int k = 0; k < pc.n; ++k) nsum += pc.c[k].overlap * pc.c[k].normal;
    std::cout << "delta " << delta << ": " << pc.n << " patches, first normal z " << g.normal.z()
              << ", weighted normal z " << nsum.normalized().z() << "\n";
    // Deeper than the band the clamped depths tilt the patches a little (measured 0.975).
    EXPECT_NEAR(nsum.normalized().z(), 1.0, delta < 0.5e-3 ? 1e-3 : 0.05);
    if (delta < 0.5e-3) {
      EXPECT_EQ(st.band_limited, 0u);
      EXPECT_NEAR(g.overlap, delta, 0.02 * delta);
    } else {
      EXPECT_GT(st.band_limited, 0u);
      EXPECT_GE(g.overlap, 4 * h - std::sqrt(3.0) * h);
      EXPECT_LE(g.overlap, 4 * h + 1e-12);
    }
  }
}

// The template refuses a band thinner than the largest expected overlap plus a cell diagonal.
TEST(LevelSetPair, BandTooThinForTheExpectedOverlapIsRefused) {
  LevelSetSpec s;
  s.centres = {Vec3::Zero()};
  s.radii = {kR};
  s.h = kR / 10;
  s.band_in = s.band_out = 4 * s.h;
  s.max_overlap = 0.7e-3;  // 0.7 mm + 0.35 mm > 0.8 mm
  EXPECT_THROW(levelset_template(s, 1000, 1e-3, {}), RuntimeError);
  s.max_overlap = 0.4e-3;
  EXPECT_NO_THROW(levelset_template(s, 1000, 1e-3, {}));
  s.band_in = 2 * s.h;  // below 3 voxels
  s.max_overlap = 0;
  EXPECT_THROW(levelset_template(s, 1000, 1e-3, {}), RuntimeError);
}

// A sphere element whose centre lies outside the stored exterior band: the level set's nodes
// are tested against the analytic sphere instead (counted), with the node-spacing accuracy.
TEST(LevelSetPair, SphereCentreOutsideTheBandFallsBackToNodes) {
  const double h = kR / 20;
  const ShapeTemplate t = test::levelset_sphere(kR, h);  // exterior band 4 h = 0.4 mm < r
  const auto B = pairs::posed_levelset(test::lsg(t), Vec3::Zero(), Mat3::Identity());
  const double r = 1e-3, delta = 1e-4;
  const Vec3 c = Vec3(1, 2, -0.5).normalized() * (kR + r - delta);
  ContactGeom ref;
  pairs::LevelSetContacts pc;
  pairs::LevelSetStats st;
  ASSERT_TRUE(pairs::sphere_levelset(c, r, B, pc, st));
  ASSERT_EQ(pc.n, 1);
  const ContactGeom& g = pc.c[0];
  EXPECT_EQ(st.sphere_fallbacks, 1u);
  ASSERT_TRUE(pairs::sphere_sphere(c, r, Vec3::Zero(), kR, ref));
  EXPECT_NEAR(g.overlap, delta, 0.1 * delta);
  EXPECT_LT((g.normal - ref.normal).norm(), 0.02);
  // Far away (beyond the band and beyond r): no contact and no fallback needed only when the band
  // exceeds r; here it does not, so the nodes decide: none inside.
  pairs::LevelSetContacts g2;
  EXPECT_FALSE(pairs::sphere_levelset(c * 2, r, B, g2, st));
  EXPECT_EQ(g2.n, 0);
}

// Walls: a level-set sphere inside a cylinder and beyond a panel edge against the sphere kernels
// (the analytic answer for a sphere).
TEST(LevelSetPair, WallsMatchTheSphereKernels) {
  const double h = kR / 20;
  const ShapeTemplate t = test::levelset_sphere(kR, h);
  Wall cyl;
  cyl.kind = kWallCylinder;
  cyl.radius = 0.01;
  cyl.axial_min = -0.01;
  cyl.axial_max = 0.01;
  Wall disk;
  disk.kind = kWallDisk;
  disk.radius = 0.01;
  const Wall panel = test::floor_panel(0.01);
  const double delta = 1e-4;
  struct Case {
    const Wall* w;
    Vec3 x;
    bool (*k)(const Vec3&, double, const Wall&, ContactGeom&);
  };
  const Case cases[] = {
      {&cyl, Vec3(0.01 - kR + delta, 0, 0), &pairs::sphere_cylinder},     // inside, on the shell
      {&cyl, Vec3(0, -(0.01 + kR - delta), 0.002), &pairs::sphere_cylinder},  // outside
      {&disk, Vec3(0.003, 0, -(kR - delta)), &pairs::sphere_disk},        // below the disk
      // Past the panel's edge: centre beyond x = 0.01, touching the edge line.
      {&panel, Vec3(0.01 + 0.6 * kR, 0, 0.8 * kR - delta), &pairs::sphere_panel},
  };
  std::mt19937_64 rng(3);
  for (const Case& c : cases) {
    const auto A = pairs::posed_levelset(test::lsg(t), c.x, random_quat(rng).toRotationMatrix());
    ContactGeom ref;
    pairs::LevelSetContacts pc;
    pairs::LevelSetStats st;
    ASSERT_TRUE(c.k(c.x, kR, *c.w, ref));
    ASSERT_TRUE(pairs::levelset_wall(A, *c.w, pc, st)) << c.x.transpose();
    ASSERT_EQ(pc.n, 1) << c.x.transpose();
    const ContactGeom& g = pc.c[0];
    EXPECT_NEAR(g.overlap, ref.overlap, 0.05 * ref.overlap) << c.x.transpose();
    EXPECT_LT((g.normal - ref.normal).norm(), 0.02) << c.x.transpose();
    EXPECT_LT((g.point - ref.point).norm(), 0.05 * kR) << c.x.transpose();
  }
}

// The walls' prefilter in the body frame (clusters and nodes farther than 1e-9 m above the wall
// are not tested) changes no result: a TC105 level set against an inclined panel, a disk and a
// cylinder from inside and outside, in random poses from apart to deep, gives the contacts of
// the same geometry without the prefilter (its coordinate arrays removed) bit for bit.
TEST(LevelSetPair, WallPrefilterChangesNoResult) {
  const ShapeTemplate t = test::levelset_tc105(0.05, 500);
  const LevelSetGeometry& g = test::lsg(t);
  LevelSetGeometry plain = g;
  plain.cl_x.clear();
  plain.nd_x.clear();
  Wall panel = test::floor_panel(0.02);
  panel.origin = Vec3(0.001, -0.002, 0.003);
  panel.normal = Vec3(0.3, -0.2, 1.0).normalized();
  panel.u = panel.normal.unitOrthogonal();
  panel.v = panel.normal.cross(panel.u);
  Wall disk = test::floor_disk(0.02);
  Wall cyl;
  cyl.kind = kWallCylinder;
  cyl.radius = 0.03;
  cyl.axial_min = -0.02;
  cyl.axial_max = 0.02;
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> U(-1, 1);
  int touching = 0, poses = 0;
  std::uint64_t tested = 0, tested_plain = 0;
  for (const Wall* w : {&panel, &disk, &cyl}) {
    for (int trial = 0; trial < 150; ++trial, ++poses) {
      // Centre within 8 mm of the surface (either side; the cylinder from inside and outside).
      const double off = 8e-3 * U(rng);
      Vec3 x;
      if (w->kind == kWallCylinder) {
        const double phi = 3.14159 * U(rng);
        x = (cyl.radius + off) * Vec3(std::cos(phi), std::sin(phi), 0) + Vec3(0, 0, 0.01 * U(rng));
      } else {
        x = w->origin + w->normal * off + 0.01 * U(rng) * (w->kind == kWallPanel ? w->u : Vec3::UnitX()) +
            0.01 * U(rng) * (w->kind == kWallPanel ? w->v : Vec3::UnitY());
      }
      const Mat3 R = random_quat(rng).toRotationMatrix();
      pairs::LevelSetContacts c1, c2;
      pairs::LevelSetStats s1, s2;
      const bool t1 = pairs::levelset_wall(pairs::posed_levelset(g, x, R), *w, c1, s1);
      const bool t2 = pairs::levelset_wall(pairs::posed_levelset(plain, x, R), *w, c2, s2);
      ASSERT_EQ(t1, t2) << poses;
      ASSERT_EQ(c1.n, c2.n) << poses;
      expect_same_contacts(c1, c2, poses);
      touching += t1 ? 1 : 0;
      tested += s1.node_samples;
      tested_plain += s2.node_samples;
    }
  }
  std::cout << "wall prefilter: " << touching << " of " << poses << " poses touching; nodes tested "
            << tested << " against " << tested_plain << " without it\n";
  EXPECT_GT(touching, 150);
  EXPECT_LT(touching, poses);
  EXPECT_LT(tested * 3, tested_plain * 2);  // measured: 30,140 against 54,527
}

}  // namespace
}  // namespace ss
