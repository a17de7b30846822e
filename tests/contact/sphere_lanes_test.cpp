// The sphere-sphere kernel's two forms, one pair at a time and 8 at once (AVX-512 lanes), give the
// same bits: random pairs apart, touching and deeply overlapping, with coincident centres among
// them, over ranges that end inside a lane group and a block.
#include "contact/pairs/sphere_batch.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

namespace {

using ss::Vec3;

TEST(SphereLanes, BothKernelsGiveTheSameBits) {
#if SS_LANES
  if (!ss::cpu_has_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the one-at-a-time kernel runs";
  std::mt19937_64 g(424242);
  std::uniform_real_distribution<double> u(0, 1);
  const std::size_t rows = 3000, n_elem = 2 * rows;
  std::vector<Vec3> pos(n_elem);
  std::vector<double> rad(n_elem);
  ss::ContactSet s;
  s.resize(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    // Row i: elements 2i and 2i + 1, their centres 0 to 1.5 times their radii's sum apart, so
    // that some are apart, some grazing and some deep; row 7's centres coincide (the kernel's +z).
    const auto a = static_cast<std::uint32_t>(2 * i), b = a + 1;
    s.a[i] = a;
    s.b[i] = b;
    rad[a] = 1e-3 + 3e-3 * u(g);
    rad[b] = 1e-3 + 3e-3 * u(g);
    pos[a] = Vec3(u(g), u(g), u(g)) * 0.02;
    Vec3 dir(u(g) - 0.5, u(g) - 0.5, u(g) - 0.5);
    dir.normalize();
    pos[b] = i == 7 ? pos[a] : Vec3(pos[a] + dir * (1.5 * u(g) * (rad[a] + rad[b])));
    s.geom[i].overlap = -1.0;  // a miss must leave its geometry as it was, in both
  }
  ss::NarrowInput in;
  in.elem_pos = pos.data();
  in.elem_radius = rad.data();
  ss::ContactSet one = s, lanes = s;
  for (auto [r0, r1] : {std::pair<std::size_t, std::size_t>{0, 5}, {5, 300}, {300, 301}, {301, rows}}) {
    ss::pairs::batch_sphere_sphere_one(in, one, r0, r1);
    ss::pairs::batch_sphere_sphere_lanes(in, lanes, r0, r1);
  }
  EXPECT_TRUE(one.touching == lanes.touching);
  EXPECT_EQ(std::memcmp(one.geom.data(), lanes.geom.data(), rows * sizeof(ss::ContactGeom)), 0);
  std::size_t hits = 0;
  for (auto t : one.touching) hits += t;
  EXPECT_GT(hits, rows / 5);
  EXPECT_LT(hits, rows - rows / 5);
  EXPECT_EQ(one.touching[7], 1);
  EXPECT_TRUE(one.geom[7].normal == Vec3::UnitZ());
#else
  GTEST_SKIP() << "this build has no vector kernels";
#endif
}

}  // namespace
