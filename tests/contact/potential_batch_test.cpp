// The potential batch kernels as the solver calls them: the pair table's potential-potential and
// sphere-potential entries on the rows of a ContactSet. Each row gets what potential_pair gives
// its pair from the warm start its row keeps (touching flag, normal, overlap, point, R* and the
// kept warm start, bit for bit), whatever the touching flag it came in with (the kernel queues the
// pairs that touched at the last step apart from the others), and wherever the calls' ranges end.
// A cloud of TC105 potentials and spheres, many of them overlapping, moved a little between the
// steps so that the warm starts carry over.
#include "contact/pair_table.h"
#include "contact/pairs/potential_contact.h"
#include "shapes/potential/potential_shape.h"
#include "shapes/sphere/sphere_shape.h"
#include "solver/simulation.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cstring>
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

Cloud make_cloud(std::uint64_t seed) {
  Cloud c;
  Config cfg = test::tc105_case("II");
  const auto tp = c.w.add_template(build_potential(cfg));
  const auto ts = c.w.add_template(build_sphere(cfg));
  c.L = c.w.templates[tp].geometry.as<PotentialGeometry>().bound_radius;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> U(0, 1);
  // A box of 4 bounding radii a side: most bounding spheres overlap, many bodies touch.
  auto place = [&]() -> Vec3 { return Vec3(U(g), U(g), U(g)) * (4 * c.L); };
  for (int i = 0; i < 36; ++i) c.potentials.push_back(c.w.bodies.elem_begin[c.w.add_body(tp, place(), random_rotation(g))]);
  for (int i = 0; i < 12; ++i) c.spheres.push_back(c.w.bodies.elem_begin[c.w.add_body(ts, place(), random_rotation(g))]);
  return c;
}

/// The rows of one batch as the broad phase orders them (grouped by a): potential-potential
/// pairs (a < b), or sphere-potential ones (a the sphere).
ContactSet make_rows(const Cloud& c, bool sphere_a) {
  ContactSet s;
  s.kernel_stride = 4;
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
};

RowResult one_pair(const World& w, const ContactSet& s, std::size_t i, bool sphere_a) {
  RowResult r;
  const std::uint32_t a = s.a[i], b = s.b[i];
  const Vec3& pa = w.elems.pos[a];
  const Vec3& pb = w.elems.pos[b];
  const double rs = w.elems.radius[a] + w.elems.radius[b];
  const double* st = &s.kernel_state[i * 4];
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
  pairs::PotentialStats ps;
  r.touching = pairs::potential_pair(A, B, r.g, warm, ps);
  const Vec3 loc = w.bodies.R[bb].transpose() * (warm.x - w.bodies.x[bb]);
  r.state[0] = loc.x();
  r.state[1] = loc.y();
  r.state[2] = loc.z();
  r.state[3] = warm.w;
  return r;
}

void expect_row(const ContactSet& s, std::size_t i, const RowResult& r, const std::string& what) {
  ASSERT_EQ(static_cast<bool>(s.touching[i]), r.touching) << what << " row " << i;
  const double* st = &s.kernel_state[i * 4];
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

void run_steps(bool sphere_a, std::uint64_t seed) {
  Cloud c = make_cloud(seed);
  World& w = c.w;
  const BatchKernel kernel = pair_table().pp[sphere_a ? kElemSphere : kElemPotential][kElemPotential];
  ASSERT_NE(kernel, nullptr);
  // The same rows three ways: the touching flags as the kernel left them (as in a run), all
  // flags cleared before each step (one queue), and random flags with the range cut in two.
  ContactSet run = make_rows(c, sphere_a), one_queue = run, cut = run;
  std::mt19937_64 g(seed + 1);
  std::uniform_real_distribution<double> U(-1, 1);
  int touching = 0, solved = 0;
  for (int step = 0; step < 40; ++step) {
    // The one-pair results from the warm starts the rows keep (the same in all three sets).
    std::vector<RowResult> ref(run.size());
    for (std::size_t i = 0; i < run.size(); ++i) ref[i] = one_pair(w, run, i, sphere_a);
    const NarrowInput in = narrow_input(w);
    kernel(in, run, 0, run.size());
    std::fill(one_queue.touching.begin(), one_queue.touching.end(), 0);
    kernel(in, one_queue, 0, one_queue.size());
    for (auto& t : cut.touching) t = g() % 2;
    const std::size_t k = static_cast<std::size_t>(g() % (cut.size() + 1));
    kernel(in, cut, 0, k);
    kernel(in, cut, k, cut.size());
    for (std::size_t i = 0; i < run.size(); ++i) {
      const std::string at = "step " + std::to_string(step);
      expect_row(run, i, ref[i], at + ", flags as left");
      expect_row(one_queue, i, ref[i], at + ", one queue");
      expect_row(cut, i, ref[i], at + ", random flags, cut at " + std::to_string(k));
      if (testing::Test::HasFatalFailure()) return;
      touching += ref[i].touching;
      solved += ref[i].solved;
    }
    // Every body moves and turns a little: the warm starts carry over.
    for (std::uint32_t b = 0; b < w.bodies.size(); ++b) {
      w.bodies.x[b] += Vec3(U(g), U(g), U(g)) * (0.01 * c.L);
      const Quat turn(Eigen::AngleAxisd(0.01 * U(g), Vec3(U(g), U(g), U(g)).normalized()));
      w.bodies.q[b] = (turn * w.bodies.q[b]).normalized();
      w.bodies.R[b] = w.bodies.q[b].toRotationMatrix();
      w.update_elements(b);
    }
  }
  std::cout << run.size() << " rows, " << solved << " solves, " << touching << " touching over 40 steps\n";
  EXPECT_GT(touching, 2000);
  EXPECT_GT(solved - touching, 400);  // pairs solved and found apart, in both queues
}

TEST(PotentialBatch, PotentialRowsGetTheOnePairBitsWhateverTheirQueue) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  run_steps(false, 3);
}

TEST(PotentialBatch, SphereRowsGetTheOnePairBitsWhateverTheirQueue) {
  if (kFused) GTEST_SKIP() << "a build with fused multiply-add (SS_NATIVE): Eigen's products may fuse";
  run_steps(true, 5);
}

}  // namespace
}  // namespace ss
