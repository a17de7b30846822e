// The potential batch kernels as the solver calls them: the pair table's potential-potential and
// sphere-potential entries on the rows of a ContactSet. Each row gets what potential_pair gives
// its pair from the warm start its row keeps (touching flag, normal, overlap, point, R* and the
// kept warm start, bit for bit), whatever the touching flag it came in with (the kernel queues the
// pairs that touched at the last step apart from the others), and wherever the calls' ranges end.
// A cloud of TC105 potentials, rounded cubes (a second template, 6 planes against 4) and spheres,
// many of them overlapping, moved a little between the steps so that the warm starts carry over;
// and a sparse cloud of many spheres with a contact or two each, so that one group of 8 holds
// pairs of up to 8 spheres (the kernel's ring of posed spheres). The kernels' counters are
// compared with potential_pair's too. Pairs proven apart keep their certificate, and the kernel
// keeps them apart without a solve while it holds (pair_apart_kept): those rows, too, must get
// what potential_pair gives them, with the same counts.
#include "contact/pair_table.h"
#include "contact/pairs/potential_contact.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/sphere/sphere_shape.h"
#include "solver/simulation.h"
#include "support/potential_util.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

namespace ss {
namespace {

constexpr bool kFused = test::kFusedBuild;  // Eigen's own products may fuse: not bit for bit
using test::same_bits;

Quat random_rotation(std::mt19937_64& g) {
  std::normal_distribution<double> n(0, 1);
  return Quat(n(g), n(g), n(g), n(g)).normalized();
}

struct Cloud {
  World w;
  std::vector<std::uint32_t> potentials, spheres;  // their elements
  double L = 0;
};

/// `potentials` bodies (every third a rounded cube) and `spheres` spheres at random in a box of
/// `side` bounding radii.
Cloud make_cloud(std::uint64_t seed, int potentials, int spheres, double side) {
  Cloud c;
  Config cfg = test::tc105_case("II");
  const ShapeTemplate tc105 = build_potential(cfg);
  c.L = tc105.geometry.as<PotentialGeometry>().bound_radius;
  ShapeTemplate cube = tc105;  // mass properties as TC105's: the kernels do not read them
  const double d = 0.45 * c.L, r = 0.15 * c.L;
  const PotentialGeometry cg = test::geometry(test::cube_spec(d, r, 0.3), 1.01 * (std::sqrt(3.0) * d + r));
  cube.bound_radius = cg.bound_radius;
  cube.elements[0].radius = cg.bound_radius;
  cube.geometry = TemplateGeometry(std::make_shared<const PotentialGeometry>(cg));
  const auto tp = c.w.add_template(tc105);
  const auto tc = c.w.add_template(cube);
  const auto ts = c.w.add_template(build_sphere(cfg));
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> U(0, 1);
  auto place = [&]() -> Vec3 { return Vec3(U(g), U(g), U(g)) * (side * c.L); };
  for (int i = 0; i < potentials; ++i)
    c.potentials.push_back(c.w.bodies.elem_begin[c.w.add_body(i % 3 == 2 ? tc : tp, place(), random_rotation(g))]);
  for (int i = 0; i < spheres; ++i)
    c.spheres.push_back(c.w.bodies.elem_begin[c.w.add_body(ts, place(), random_rotation(g))]);
  return c;
}

/// The rows of one batch as the broad phase orders them (grouped by a): potential-potential
/// pairs (a < b), or sphere-potential ones (a the sphere).
ContactSet make_rows(const Cloud& c, bool sphere_a) {
  ContactSet s;
  s.kernel_stride = pair_table().pp_state[sphere_a ? kElemSphere : kElemPotential][kElemPotential];
  std::vector<std::pair<std::uint32_t, std::uint32_t>> rows;
  const auto& as = sphere_a ? c.spheres : c.potentials;
  for (std::uint32_t a : as)
    for (std::uint32_t b : c.potentials)
      if (sphere_a || a < b) rows.push_back({a, b});
  s.resize(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    s.a[i] = rows[i].first;
    s.b[i] = rows[i].second;
  }
  return s;
}

/// What batch_pair gives row i, one pair at a time: the row's warm start (x in b's body frame
/// and w) to the world, potential_pair, and back.
struct RowResult {
  bool touching = false;
  ContactGeom g;
  double state[4] = {0, 0, 0, 0};
  bool solved = false;  // the elements' bounding spheres overlap
  pairs::PotentialStats stats;
};

RowResult one_pair(const World& w, const ContactSet& s, std::size_t i, bool sphere_a) {
  RowResult r;
  const std::uint32_t a = s.a[i], b = s.b[i];
  const Vec3& pa = w.elems.pos[a];
  const Vec3& pb = w.elems.pos[b];
  const double rs = w.elems.radius[a] + w.elems.radius[b];
  const double* st = &s.kernel_state[i * static_cast<std::size_t>(s.kernel_stride)];
  r.state[0] = st[0];
  r.state[1] = st[1];
  r.state[2] = st[2];
  if ((pa - pb).squaredNorm() >= rs * rs) return r;  // state[3] = 0, nothing else written
  r.solved = true;
  const std::uint32_t ba = w.elems.body[a], bb = w.elems.body[b];
  auto geometry = [&](std::uint32_t body) -> const PotentialGeometry& {
    return w.templates[w.bodies.tmpl[body]].geometry.as<PotentialGeometry>();
  };
  const pairs::WorldPotential A = sphere_a ? pairs::sphere_potential(pa, w.elems.radius[a])
                                           : pairs::posed_potential(geometry(ba), w.bodies.x[ba], w.bodies.R[ba]);
  const pairs::WorldPotential B = pairs::posed_potential(geometry(bb), w.bodies.x[bb], w.bodies.R[bb]);
  pairs::PairWarm warm;
  if (st[3] > 0) {
    warm.x = w.bodies.x[bb] + w.bodies.R[bb] * Vec3(st[0], st[1], st[2]);
    warm.w = st[3];
  }
  r.touching = pairs::potential_pair(A, B, r.g, warm, r.stats);
  const Vec3 loc = w.bodies.R[bb].transpose() * (warm.x - w.bodies.x[bb]);
  r.state[0] = loc.x();
  r.state[1] = loc.y();
  r.state[2] = loc.z();
  r.state[3] = warm.w;
  return r;
}

void expect_row(const ContactSet& s, std::size_t i, const RowResult& r, const std::string& what) {
  ASSERT_EQ(static_cast<bool>(s.touching[i]), r.touching) << what << " row " << i;
  const double* st = &s.kernel_state[i * static_cast<std::size_t>(s.kernel_stride)];
  if (r.solved) {
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(same_bits(st[k], r.state[k])) << what << " row " << i << " state " << k;
  } else {
    ASSERT_EQ(st[3], 0.0) << what << " row " << i;
  }
  if (r.touching) {
    const ContactGeom& g = s.geom[i];
    ASSERT_TRUE(same_bits(g.normal, r.g.normal) && same_bits(g.point, r.g.point) &&
                same_bits(g.overlap, r.g.overlap) && same_bits(g.r_eff, r.g.r_eff))
        << what << " row " << i;
  }
}

void expect_counters(const pairs::PotentialStats& want, const std::string& what) {
  const pairs::PotentialStats got = potential_counters();
  EXPECT_EQ(got.solves, want.solves) << what;
  EXPECT_EQ(got.fast, want.fast) << what;
  EXPECT_EQ(got.fallbacks, want.fallbacks) << what;
  EXPECT_EQ(got.nonconverged, want.nonconverged) << what;
  EXPECT_EQ(got.iterations, want.iterations) << what;
}

struct Steps {
  int touching = 0, solved = 0;
  std::uint64_t kept = 0;  ///< rows the kernel kept apart by their certificate (flags as left)
};

/// 40 steps of the cloud, the bodies moved by up to `move` of the bounding radius and turned by up
/// to `move` radians between them; returns the touching and the solved row-steps.
Steps run_steps(Cloud c, bool sphere_a, std::uint64_t seed, double move = 0.01) {
  World& w = c.w;
  const BatchKernel kernel = pair_table().pp[sphere_a ? kElemSphere : kElemPotential][kElemPotential];
  EXPECT_NE(kernel, nullptr);
  if (!kernel) return {};
  // The same rows three ways: the touching flags as the kernel left them (as in a run), all
  // flags cleared before each step (one queue), and random flags with the range cut in two.
  ContactSet run = make_rows(c, sphere_a), one_queue = run, cut = run;
  std::mt19937_64 g(seed + 1);
  std::uniform_real_distribution<double> U(-1, 1);
  Steps out;
  for (int step = 0; step < 40; ++step) {
    // The one-pair results from the warm starts the rows keep (the same in all three sets).
    std::vector<RowResult> ref(run.size());
    pairs::PotentialStats want;
    for (std::size_t i = 0; i < run.size(); ++i) {
      ref[i] = one_pair(w, run, i, sphere_a);
      want += ref[i].stats;
    }
    const std::string at = "step " + std::to_string(step);
    const NarrowInput in = narrow_input(w);
    reset_potential_counters();
    kernel(in, run, 0, run.size());
    expect_counters(want, at + ", flags as left");
    out.kept += potential_counters().kept_apart;
    std::fill(one_queue.touching.begin(), one_queue.touching.end(), 0);
    reset_potential_counters();
    kernel(in, one_queue, 0, one_queue.size());
    expect_counters(want, at + ", one queue");
    for (auto& t : cut.touching) t = static_cast<std::uint8_t>(g() % 2);
    const std::size_t k = static_cast<std::size_t>(g() % (cut.size() + 1));
    reset_potential_counters();
    kernel(in, cut, 0, k);
    kernel(in, cut, k, cut.size());
    expect_counters(want, at + ", random flags, cut");
    for (std::size_t i = 0; i < run.size(); ++i) {
      expect_row(run, i, ref[i], at + ", flags as left");
      expect_row(one_queue, i, ref[i], at + ", one queue");
      expect_row(cut, i, ref[i], at + ", random flags, cut at " + std::to_string(k));
      if (testing::Test::HasFatalFailure() || testing::Test::HasNonfatalFailure()) return {};
      out.touching += ref[i].touching;
      out.solved += ref[i].solved;
    }
    // Every body moves and turns a little: the warm starts carry over.
    for (std::uint32_t b = 0; b < w.bodies.size(); ++b) {
      w.bodies.x[b] += Vec3(U(g), U(g), U(g)) * (move * c.L);
      const Quat turn(Eigen::AngleAxisd(move * U(g), Vec3(U(g), U(g), U(g)).normalized()));
      w.bodies.q[b] = (turn * w.bodies.q[b]).normalized();
      w.bodies.R[b] = w.bodies.q[b].toRotationMatrix();
      w.update_elements(b);
    }
  }
  std::cout << run.size() << " rows, " << out.solved << " solves, " << out.touching
            << " touching, " << out.kept << " kept apart by their certificate over 40 steps\n";
  return out;
}

TEST(PotentialBatch, PotentialRowsGetTheOnePairBitsWhateverTheirQueue) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  const Steps s = run_steps(make_cloud(3, 36, 12, 4.0), false, 3);
  EXPECT_GT(s.touching, 2000);
  EXPECT_GT(s.solved - s.touching, 400);  // pairs solved and found apart, in both queues
  // Some pairs apart kept so by their certificate, others solved again (it no longer held).
  EXPECT_GT(s.kept, 50u);
  EXPECT_LT(s.kept + 100, static_cast<std::uint64_t>(s.solved - s.touching));
}

// Bodies that move a hundred times less between the steps, as in a settled pile: most pairs
// apart stay so by their certificate, and still get the one-pair bits.
TEST(PotentialBatch, PairsApartKeptByTheirCertificateGetTheOnePairBits) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  const Steps s = run_steps(make_cloud(11, 36, 12, 4.0), false, 11, 1e-4);
  EXPECT_GT(s.solved - s.touching, 400);
  EXPECT_GT(s.kept, static_cast<std::uint64_t>(s.solved - s.touching) / 2);
}

TEST(PotentialBatch, SphereRowsGetTheOnePairBitsWhateverTheirQueue) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  const Steps s = run_steps(make_cloud(5, 36, 12, 4.0), true, 5);
  EXPECT_GT(s.touching, 1000);
  EXPECT_GT(s.solved - s.touching, 300);
  EXPECT_EQ(s.kept, 0u);  // a sphere A keeps no certificate
}

// A certificate names the geometries it was proven for: with the shapes changed under the rows
// (a checkpoint resumed with another potential), none is used, and every row gets what
// potential_pair gives it with the new shapes.
TEST(PotentialBatch, CertificatesOfAnotherShapeAreNotUsed) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  Cloud c = make_cloud(13, 36, 12, 4.0);
  World& w = c.w;
  const BatchKernel kernel = pair_table().pp[kElemPotential][kElemPotential];
  ASSERT_NE(kernel, nullptr);
  ContactSet run = make_rows(c, false);
  std::uint64_t kept = 0;
  for (int step = 0; step < 3; ++step) {
    reset_potential_counters();
    kernel(narrow_input(w), run, 0, run.size());
    kept += potential_counters().kept_apart;
  }
  ASSERT_GT(kept, 100u);  // the bodies did not move: every pair apart is kept at steps 2 and 3
  // Both potential templates rounded 2 % more.
  for (auto& t : w.templates) {
    if (!t.geometry.holds<PotentialGeometry>()) continue;
    PotentialGeometry g = t.geometry.as<PotentialGeometry>();
    g.r *= 1.02;
    finish_potential_geometry(g);
    t.geometry = TemplateGeometry(std::make_shared<const PotentialGeometry>(g));
  }
  std::vector<RowResult> ref(run.size());
  pairs::PotentialStats want;
  for (std::size_t i = 0; i < run.size(); ++i) {
    ref[i] = one_pair(w, run, i, false);
    want += ref[i].stats;
  }
  reset_potential_counters();
  kernel(narrow_input(w), run, 0, run.size());
  EXPECT_EQ(potential_counters().kept_apart, 0u);
  expect_counters(want, "new shapes");
  for (std::size_t i = 0; i < run.size(); ++i) expect_row(run, i, ref[i], "new shapes");
}

// Many spheres, each near one or two potentials: a group of 8 holds the pairs of up to 8 spheres.
TEST(PotentialBatch, SparseSpheresFillTheRingOfPosedSpheres) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  Cloud c = make_cloud(7, 40, 120, 9.0);
  // Rows per sphere (bounding spheres overlapping): most spheres have one or two.
  int one_or_two = 0;
  for (std::uint32_t a : c.spheres) {
    int n = 0;
    for (std::uint32_t b : c.potentials) {
      const double rs = c.w.elems.radius[a] + c.w.elems.radius[b];
      n += (c.w.elems.pos[a] - c.w.elems.pos[b]).squaredNorm() < rs * rs;
    }
    one_or_two += n == 1 || n == 2;
  }
  std::cout << one_or_two << " of " << c.spheres.size() << " spheres with one or two candidates\n";
  EXPECT_GT(one_or_two, 40);
  const Steps s = run_steps(std::move(c), true, 9);
  EXPECT_GT(s.touching, 500);
  EXPECT_GT(s.solved - s.touching, 300);
}

}  // namespace
}  // namespace ss
