// The contact law's two paths, one contact at a time and 8 at once (AVX-512 lanes), give the same
// bits: every combination of sub-models, particle and wall sets, on random contacts that cover
// every regime (sticking and sliding, below and at the rolling cap, history that is zero, in the
// tangent plane or tilted out of it, rows that just stopped touching), over ranges that end
// inside a lane group.
#include "contact/contact_set.h"
#include "contact/law/law.h"
#include "contact/wall.h"
#include "core/lanes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

using ss::Vec3;

struct Bodies {
  std::vector<Vec3> x, v, w, inv_inertia;
  std::vector<double> mass;
  std::vector<std::uint32_t> elem_body;
  std::vector<ss::Wall> walls;
};

Vec3 random_unit(std::mt19937_64& g) {
  std::normal_distribution<double> n(0, 1);
  Vec3 u(n(g), n(g), n(g));
  return u.normalized();
}

// A set of `rows` candidates between the bodies (or against the walls), with histories in every
// regime; `stride` and `couple` as the law choice sizes them.
ss::ContactSet random_set(std::mt19937_64& g, const Bodies& b, bool wall_set, std::size_t rows,
                          int stride, bool couple) {
  std::uniform_real_distribution<double> u(0, 1);
  ss::ContactSet s;
  s.stride = stride;
  s.has_couple = couple;
  s.resize(rows);
  const auto n_elem = static_cast<std::uint32_t>(b.elem_body.size());
  for (std::size_t i = 0; i < rows; ++i) {
    s.a[i] = static_cast<std::uint32_t>(g() % n_elem);
    s.b[i] = wall_set ? static_cast<std::uint32_t>(g() % b.walls.size())
                      : (s.a[i] + 1 + static_cast<std::uint32_t>(g() % (n_elem - 1))) % n_elem;
    ss::ContactGeom& c = s.geom[i];
    c.normal = random_unit(g);
    c.point = b.x[b.elem_body[s.a[i]]] + 2e-3 * random_unit(g);
    c.overlap = 1e-6 * std::pow(10.0, 2.0 * u(g));  // 1e-6 to 1e-4 m
    c.r_eff = 1e-3 + 3e-3 * u(g);
    s.touching[i] = u(g) < 0.85;
    s.live[i] = u(g) < 0.5;
    // History: zero, in the tangent plane, or tilted out of it (the normal turned); lengths from
    // far below to far above what the caps allow (so both sticking and sliding occur).
    for (int k = 0; k < stride; k += 3) {
      const double r = u(g);
      Vec3 h = Vec3::Zero();
      if (r > 0.15) {
        const Vec3 d = random_unit(g);
        h = r < 0.5 ? Vec3(d - c.normal * c.normal.dot(d)) : d;
        h *= 1e-7 * std::pow(10.0, 4.0 * u(g));  // m of spring, N m of torque
      }
      for (int j = 0; j < 3 && k + j < stride; ++j) s.hist[i * stride + k + j] = h[j];
    }
  }
  return s;
}

Bodies random_bodies(std::mt19937_64& g, std::size_t n) {
  std::uniform_real_distribution<double> u(-1, 1);
  Bodies b;
  for (std::size_t i = 0; i < n; ++i) {
    b.x.push_back(Vec3(u(g), u(g), u(g)) * 0.05);
    b.v.push_back(Vec3(u(g), u(g), u(g)) * 0.3);
    b.w.push_back(Vec3(u(g), u(g), u(g)) * 40.0);
    b.mass.push_back(1e-4 * (1.5 + u(g)));
    b.inv_inertia.push_back(Vec3(1.5 + u(g), 1.5 + u(g), 1.5 + u(g)) * 1e9);
    b.elem_body.push_back(static_cast<std::uint32_t>(i));
    b.elem_body.push_back(static_cast<std::uint32_t>(i));  // two elements per body
  }
  for (int k = 0; k < 3; ++k) {
    ss::Wall w;
    w.velocity = k == 0 ? Vec3(Vec3::Zero()) : Vec3(Vec3(u(g), u(g), u(g)) * 0.05);
    b.walls.push_back(w);
  }
  return b;
}

ss::PairParams params() {
  ss::PairParams p;
  p.kn = 6e4;
  p.e_star = 1.2e8;
  p.zeta = 0.3;
  p.kt_over_kn = 0.82;
  p.g_star = 2.3e7;
  p.mu = 0.45;
  p.mu_r = 0.1;
  p.eta_r = 0.3;
  return p;
}

// (An empty array's data() may be null, which memcmp must not be given even for no bytes.)
bool same_bits(const void* a, const void* b, std::size_t bytes) {
  return bytes == 0 || std::memcmp(a, b, bytes) == 0;
}

TEST(LawLanes, BothPathsGiveTheSameBitsForEveryCombination) {
  if (!ss::cpu_has_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the one-at-a-time path runs";
  std::mt19937_64 g(20261224);
  const Bodies b = random_bodies(g, 300);
  const ss::PairParams p = params();
  ss::LawInput in{b.x.data(),    b.v.data(),           b.w.data(), b.mass.data(),
                  b.inv_inertia.data(), b.elem_body.data(), b.walls.data(), 1e-5};
  int combos = 0;
  std::size_t sliding = 0, sticking = 0, capped = 0, below_cap = 0;
  for (const auto& normal : ss::normal_models())
    for (const auto& damping : ss::damping_models())
      for (const auto& tangential : ss::tangential_models())
        for (const auto& rolling : ss::rolling_models())
          for (bool wall_set : {false, true}) {
            ss::LawChoice c;
            c.normal = normal;
            c.damping = damping;
            c.tangential = tangential;
            c.rolling = rolling;
            const std::string what = c.describe() + (wall_set ? " (wall set)" : "");
            const std::size_t rows = 2000;
            const ss::ContactSet s0 = random_set(g, b, wall_set, rows, c.history_size(), c.has_couple());
            ss::ContactSet one = s0, lanes = s0;
            const ss::LawFn f1 = ss::select_law(c, ss::LawPath::scalar);
            const ss::LawFn f8 = ss::select_law(c, ss::LawPath::lanes);
            ASSERT_NE(f1, f8) << what;
            // Ranges that start and end inside a lane group and a block.
            for (auto [r0, r1] : {std::pair<std::size_t, std::size_t>{0, 3}, {3, 700}, {700, 1333}, {1333, rows}}) {
              f1(in, p, one, wall_set, r0, r1);
              f8(in, p, lanes, wall_set, r0, r1);
            }
            EXPECT_TRUE(same_bits(one.force.data(), lanes.force.data(), rows * sizeof(Vec3))) << what;
            EXPECT_TRUE(same_bits(one.hist.data(), lanes.hist.data(), one.hist.size() * sizeof(double))) << what;
            EXPECT_TRUE(one.live == lanes.live) << what;
            if (c.has_couple()) {
              EXPECT_TRUE(same_bits(one.couple.data(), lanes.couple.data(), rows * sizeof(Vec3))) << what;
            }
            ++combos;
            // The regimes the contacts reached (from the one-at-a-time results).
            for (std::size_t i = 0; i < rows; ++i) {
              if (!s0.touching[i]) continue;
              const Vec3 n = s0.geom[i].normal, F = one.force[i];
              const double fn = F.dot(n), ft = (F - fn * n).norm();
              if (tangential == "spring" && fn > 0) (ft >= p.mu * fn * (1 - 1e-12) ? sliding : sticking)++;
              if (rolling == "epsd" && fn > 0) {
                const double m = one.couple[i].norm(), cap = p.mu_r * s0.geom[i].r_eff * fn;
                (m >= cap * (1 - 1e-12) ? capped : below_cap)++;
              }
            }
          }
  EXPECT_EQ(combos, static_cast<int>(2 * ss::normal_models().size() * ss::damping_models().size() *
                                     ss::tangential_models().size() * ss::rolling_models().size()));
  // Each regime was met often (so each side of every choice in the lanes was compared).
  EXPECT_GT(sliding, 1000u);
  EXPECT_GT(sticking, 1000u);
  const auto& rm = ss::rolling_models();
  if (std::find(rm.begin(), rm.end(), "epsd") != rm.end()) {  // unless rolling is compiled out
    EXPECT_GT(capped, 1000u);
    EXPECT_GT(below_cap, 1000u);
  }
}

}  // namespace
