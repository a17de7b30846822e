// The TC105 clump template built from the case: union mass properties (not the sum of the
// members), principal frame, reference points, and the equal-volume sphere.
#include "core/config.h"
#include "core/error.h"
#include "shapes/clump/clump_shape.h"
#include "shapes/sphere/sphere_shape.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ss {
namespace {

TEST(ClumpShape, Tc105UnionMassProperties) {
  Config cfg = test::tc105_case();
  const ShapeTemplate t = build_clump(cfg);
  // Published (DESIGN section 3): volume 332.97 mm^3, mass 3.699e-4 kg, inertia 2.869e-9 kg m^2.
  EXPECT_NEAR(t.volume * 1e9, 332.97, 332.97 * 1e-3);
  EXPECT_NEAR(t.mass, 3.699e-4, 3.699e-4 * 1e-3);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t.inertia[k], 2.869e-9, 2.869e-9 * 5e-3);
  EXPECT_TRUE(t.isotropic);
  ASSERT_EQ(t.elements.size(), 4u);
  // Body frame origin at the centre of mass: by symmetry the member centres average to zero.
  Vec3 mean = Vec3::Zero();
  for (const auto& e : t.elements) mean += e.local;
  EXPECT_LT((mean / 4).norm(), 1e-6);
  // Members keep their mutual distances (edge = 3.101 mm).
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j)
      EXPECT_NEAR((t.elements[i].local - t.elements[j].local).norm(), 3.101e-3, 2e-6);
  // m_eff = 1 / (1/m + L^2/I) = 0.237 m (DESIGN section 4).
  EXPECT_NEAR(t.effective_mass() / t.mass, 0.237, 0.002);
}

TEST(ClumpShape, SumMethodReproducesTheTrap) {
  Config cfg = test::tc105_case();
  cfg.set_override("shape.clump.mass_properties=\"sum\"");
  const ShapeTemplate s = build_clump(cfg);
  Config cfg2 = test::tc105_case();
  const ShapeTemplate u = build_clump(cfg2);
  const double r = 3.101e-3;
  EXPECT_NEAR(s.mass, 4 * 1111.0 * 4.0 / 3.0 * kPi * r * r * r, 1e-12);
  EXPECT_NEAR(s.mass / u.mass, 1.5, 0.05);          // "50 % too much mass"
  EXPECT_NEAR(s.inertia.mean() / u.inertia.mean(), 1.21, 0.03);  // "21 % too much inertia"
}

TEST(ClumpShape, EqualVolumeSphere) {
  Config cfg = test::tc105_case();
  const ShapeTemplate t = build_sphere(cfg);
  ASSERT_EQ(t.elements.size(), 1u);
  EXPECT_NEAR(t.elements[0].radius, 4.2995e-3, 1e-6);  // issue 3: r = 4.2995 mm
  Config cfg2 = test::tc105_case();
  EXPECT_NEAR(t.mass, build_clump(cfg2).mass, 1e-9);
  EXPECT_EQ(t.reference_points.size(), 4u);  // carries the tetrahedron for the AOR apex
}

TEST(ClumpShape, CustomMembersValidated) {
  Config cfg = test::tc105_case();
  cfg.set_override("shape.clump.members=\"custom\"");
  cfg.set_override("shape.clump.centres=[[0,0,0],[0.002,0,0]]");
  cfg.set_override("shape.clump.radii=[0.001,0.001,0.001]");
  EXPECT_THROW(build_clump(cfg), ConfigError);
}

}  // namespace
}  // namespace ss
