// Tests of the AOR measures on hand-made piles of known angle, built here from geometry.
#include "measure/aor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using ss::deg2rad;
using ss::rad2deg;
using ss::Vec3;
using namespace ss::measure;

/// Particles as the measures take them, plus one body centre per particle.
struct Pile {
  std::vector<Vec3> centres;
  std::vector<int> body_of;
  std::vector<Vec3> body_centres;
  int n_bodies = 0;

  /// Adds a particle of 4 reference centres: a regular tetrahedron of circumradius a around c
  /// (centroid exactly c), one vertex straight up at c + (0, 0, a), the others at z = c.z - a/3.
  int add_tetra(const Vec3& c, double a) {
    const int b = n_bodies++;
    body_centres.push_back(c);
    centres.push_back(c + Vec3(0.0, 0.0, a));
    body_of.push_back(b);
    const double rho = a * std::sqrt(8.0) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const double phi = 2.0 * ss::kPi * k / 3.0;
      centres.push_back(c + Vec3(rho * std::cos(phi), rho * std::sin(phi), -a / 3.0));
      body_of.push_back(b);
    }
    return b;
  }

  /// Adds a particle made of the given centres (its body centre is their mean).
  int add_custom(const std::vector<Vec3>& pts) {
    const int b = n_bodies++;
    Vec3 m = Vec3::Zero();
    for (const Vec3& p : pts) {
      centres.push_back(p);
      body_of.push_back(b);
      m += p;
    }
    body_centres.push_back(m / static_cast<double>(pts.size()));
    return b;
  }
};

/// Expects std::invalid_argument whose message names `field`.
template <class F>
void expect_invalid(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument naming '" << field << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos)
        << "message '" << e.what() << "' does not name '" << field << "'";
  }
}

// ------------------------------------------------------------------------------------------
// Device I: plane strain box.

// Box with nonzero offsets everywhere so that a sign or origin slip shows.
const DeviceIGeometry kBox{/*x_back=*/-0.1, /*x_front=*/0.2, /*y_min=*/0.05, /*y_max=*/0.08,
                           /*floor_z=*/0.01};
constexpr double kS = 0.005;   // lattice spacing
constexpr double kA = 0.0015;  // tetrahedron circumradius (< kS / 2: particles do not overlap)

/// What the wedge builder knows about the pile it placed.
struct Wedge {
  Pile pile;
  int lattice_bodies = 0;
  double x0 = 0.0;     // x of the first (back-most) column
  double y0 = 0.0;     // y of the first row
  double ztop0 = 0.0;  // height of the top lattice point of the back-most column
};

/// Lattice points (spacing kS, half a spacing off the walls and the floor) on or under the line
/// z = floor_z + tan(alpha) (x_front - x). The back-most column is generated first and is the
/// highest (the line falls with x), so its top particle is the apex.
Wedge make_wedge(double alpha_deg) {
  Wedge w;
  const double t = std::tan(deg2rad(alpha_deg));
  w.x0 = kBox.x_back + 0.5 * kS;
  w.y0 = kBox.y_min + 0.5 * kS;
  for (int i = 0;; ++i) {
    const double x = w.x0 + i * kS;
    if (x > kBox.x_front - 0.5 * kS) break;
    const double zline = kBox.floor_z + t * (kBox.x_front - x);
    for (int j = 0;; ++j) {
      const double y = w.y0 + j * kS;
      if (y > kBox.y_max - 0.5 * kS) break;
      for (int m = 0;; ++m) {
        const double z = kBox.floor_z + 0.5 * kS + m * kS;
        if (z > zline) break;
        w.pile.add_tetra(Vec3(x, y, z), kA);
        ++w.lattice_bodies;
        if (i == 0 && j == 0) w.ztop0 = z;
      }
    }
  }
  return w;
}

/// Particles that left the box, all higher than any pile particle: must all be ignored.
void add_escaped_particles(Pile& p) {
  const double ymid = 0.5 * (kBox.y_min + kBox.y_max);
  p.add_tetra(Vec3(kBox.x_front + 0.02, ymid, kBox.floor_z + 1.0), kA);       // past the toe, high
  p.add_tetra(Vec3(kBox.x_front + 0.05, ymid, kBox.floor_z + 0.5 * kS), kA);  // floor in front
  p.add_tetra(Vec3(kBox.x_back + 0.01, kBox.y_max + 0.01, kBox.floor_z + 2.0), kA);  // y > max
  p.add_tetra(Vec3(kBox.x_back + 0.01, kBox.y_min - 0.01, kBox.floor_z + 2.0), kA);  // y < min
  p.add_tetra(Vec3(kBox.x_back - 0.01, ymid, kBox.floor_z + 2.0), kA);  // behind the back wall
  // Straddles the toe: its highest centre is inside in x, but its centroid is at
  // x_front + 0.001, so the whole particle is out.
  const double xf = kBox.x_front;
  const double zt = kBox.floor_z + 3.0;
  p.add_custom({Vec3(xf - 0.002, ymid, zt), Vec3(xf + 0.002, ymid, zt - 0.01),
                Vec3(xf + 0.002, ymid + 0.001, zt - 0.01),
                Vec3(xf + 0.002, ymid - 0.001, zt - 0.01)});
}

/// Pile angles tested: shallow, intermediate, steep.
const double kAlphas[] = {30.0, 41.4, 55.0};

TEST(AorDeviceI, WedgeOfKnownAngleWithEscapedParticles) {
  for (const double alpha : kAlphas) {
    SCOPED_TRACE("alpha = " + std::to_string(alpha));
    Wedge w = make_wedge(alpha);
    ASSERT_GT(w.lattice_bodies, 1000);
    add_escaped_particles(w.pile);

    const AorResult r = aor_device_I(w.pile.centres, w.pile.body_of, kBox);

    // The apex we placed: the up-vertex of the top particle of the back-most column, first row.
    const Vec3 apex(w.x0, w.y0, w.ztop0 + kA);
    EXPECT_NEAR(r.apex.x(), apex.x(), 1e-12);
    EXPECT_NEAR(r.apex.y(), apex.y(), 1e-12);
    EXPECT_NEAR(r.apex.z(), apex.z(), 1e-12);
    ASSERT_GE(r.apex_index, 0);
    EXPECT_EQ(w.pile.centres[static_cast<std::size_t>(r.apex_index)], r.apex);
    EXPECT_EQ(w.pile.body_of[static_cast<std::size_t>(r.apex_index)], r.apex_body);
    EXPECT_EQ(r.bodies_counted, w.lattice_bodies);
    EXPECT_TRUE(r.theta_i_deg.empty());

    // Eq. 1 from the known apex.
    const double Z = apex.z() - kBox.floor_z;
    const double L = kBox.x_front - apex.x();
    EXPECT_NEAR(r.z_apex_height, Z, 1e-12);
    EXPECT_NEAR(r.horizontal_distance, L, 1e-12);
    EXPECT_NEAR(r.theta_deg, rad2deg(std::atan(Z / L)), 1e-9);

    // Close to alpha: the top lattice point of the column lies less than one spacing below the
    // line, and the up-vertex adds kA < kS, so |Z - tan(alpha) L| <= kS; with
    // d(theta)/dZ = cos^2(theta) / L <= 1 / L that bounds |theta - alpha| by kS / L rad.
    const double tol = rad2deg(kS / L);
    EXPECT_LT(tol, 1.0);  // a dense pile: the bound is below one degree
    EXPECT_NEAR(r.theta_deg, alpha, tol);
  }
}

TEST(AorDeviceI, BodyCentresOnly) {
  for (const double alpha : kAlphas) {
    SCOPED_TRACE("alpha = " + std::to_string(alpha));
    Wedge w = make_wedge(alpha);
    add_escaped_particles(w.pile);

    const AorResult r = aor_device_I(w.pile.body_centres, kBox);
    EXPECT_NEAR(r.apex.x(), w.x0, 1e-12);
    EXPECT_NEAR(r.apex.z(), w.ztop0, 1e-12);
    EXPECT_EQ(r.bodies_counted, w.lattice_bodies);
    EXPECT_EQ(r.apex_body, r.apex_index);
    const double Z = w.ztop0 - kBox.floor_z;
    const double L = kBox.x_front - w.x0;
    EXPECT_NEAR(r.theta_deg, rad2deg(std::atan(Z / L)), 1e-9);
    EXPECT_NEAR(r.theta_deg, alpha, rad2deg(kS / L));  // same bound as above (here |dZ| < kS)

    // The explicit identity mapping gives the same answer.
    std::vector<int> ids(w.pile.body_centres.size());
    for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<int>(k);
    const AorResult r2 = aor_device_I(w.pile.body_centres, ids, kBox);
    EXPECT_EQ(r2.theta_deg, r.theta_deg);
    EXPECT_EQ(r2.apex_index, r.apex_index);
  }
}

TEST(AorDeviceI, SimpleTrianglesExact) {
  // Apex 3 above the floor, 4 behind the toe: a 3-4-5 triangle.
  const DeviceIGeometry g{0.0, 10.0, -1.0, 1.0, 2.0};
  Pile p;
  p.add_tetra(Vec3(6.0, 0.0, 2.0 + 3.0 - 0.5), 0.5);  // up-vertex at (6, 0, 5)
  p.add_tetra(Vec3(2.0, 0.0, 2.5), 0.5);              // lower, further back
  const AorResult r = aor_device_I(p.centres, p.body_of, g);
  EXPECT_EQ(r.apex_body, 0);
  EXPECT_EQ(r.apex_index, 0);
  EXPECT_NEAR(r.theta_deg, rad2deg(std::atan2(3.0, 4.0)), 1e-12);
  EXPECT_EQ(r.bodies_counted, 2);

  // 45 degrees: Z = L = 1.
  Pile q;
  q.add_custom({Vec3(9.0, 0.0, 3.0)});
  EXPECT_NEAR(aor_device_I(q.centres, q.body_of, g).theta_deg, 45.0, 1e-12);
}

TEST(AorDeviceI, ApexAtOrPastToeGivesNinety) {
  const DeviceIGeometry g{0.0, 1.0, 0.0, 1.0, 0.0};
  // L == 0: a single body centre right on the toe (inclusive boundary).
  const AorResult r0 = aor_device_I(std::vector<Vec3>{Vec3(1.0, 0.5, 0.2)}, g);
  EXPECT_EQ(r0.bodies_counted, 1);
  EXPECT_DOUBLE_EQ(r0.horizontal_distance, 0.0);
  EXPECT_EQ(r0.theta_deg, 90.0);

  // L < 0: centroid inside, but the highest centre sticks out past the toe.
  Pile p;
  p.add_custom(
      {Vec3(1.01, 0.5, 0.3), Vec3(0.98, 0.5, 0.1), Vec3(0.98, 0.51, 0.1), Vec3(0.98, 0.49, 0.1)});
  p.add_tetra(Vec3(0.5, 0.5, 0.05), 0.01);
  const AorResult r1 = aor_device_I(p.centres, p.body_of, g);
  EXPECT_EQ(r1.apex_body, 0);
  EXPECT_NEAR(r1.horizontal_distance, -0.01, 1e-12);
  EXPECT_EQ(r1.theta_deg, 90.0);
}

TEST(AorDeviceI, TieGoesToFirstCentreAndBodyIdsNeedNotBeOrdered) {
  const DeviceIGeometry g{0.0, 1.0, 0.0, 1.0, 0.0};
  // Bodies 7 and 3 (ids out of order, with gaps); equal heights: the first centre wins.
  const std::vector<Vec3> c{Vec3(0.2, 0.5, 0.1), Vec3(0.5, 0.5, 0.4), Vec3(0.6, 0.5, 0.4),
                            Vec3(0.3, 0.5, 0.1)};
  const std::vector<int> b{7, 7, 3, 3};
  const AorResult r = aor_device_I(c, b, g);
  EXPECT_EQ(r.apex_index, 1);
  EXPECT_EQ(r.apex_body, 7);
  EXPECT_EQ(r.bodies_counted, 2);
  EXPECT_NEAR(r.theta_deg, rad2deg(std::atan(0.4 / 0.5)), 1e-12);
}

TEST(AorDeviceI, DegenerateInputsThrow) {
  const std::vector<Vec3> c{Vec3(0.5, 0.5, 0.5)};
  const std::vector<int> b{0};
  const DeviceIGeometry ok{0.0, 1.0, 0.0, 1.0, 0.0};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  DeviceIGeometry g = ok;
  g.x_front = g.x_back;
  expect_invalid([&] { aor_device_I(c, b, g); }, "x_front");
  g.x_front = -1.0;
  expect_invalid([&] { aor_device_I(c, b, g); }, "x_front");
  g = ok;
  g.y_max = g.y_min;
  expect_invalid([&] { aor_device_I(c, b, g); }, "y_max");
  g = ok;
  g.floor_z = nan;
  expect_invalid([&] { aor_device_I(c, b, g); }, "floor_z");
  g = ok;
  g.x_back = -inf;
  expect_invalid([&] { aor_device_I(c, b, g); }, "x_back");
  g = ok;
  g.y_min = nan;
  expect_invalid([&] { aor_device_I(c, b, g); }, "y_min");

  expect_invalid([&] { aor_device_I(c, std::vector<int>{0, 0}, ok); }, "body_of");
  expect_invalid(
      [&] {
        aor_device_I(std::vector<Vec3>{c[0], c[0]}, std::vector<int>{0, -1}, ok);
      },
      "body_of[1]");
  expect_invalid(
      [&] {
        aor_device_I(std::vector<Vec3>{c[0], c[0], Vec3(0.5, nan, 0.5)}, std::vector<int>{0, 0, 1},
                     ok);
      },
      "centres[2]");

  EXPECT_THROW(aor_device_I(std::vector<Vec3>{}, std::vector<int>{}, ok), std::runtime_error);
  // Everything left the box.
  EXPECT_THROW(aor_device_I(std::vector<Vec3>{Vec3(1.5, 0.5, 0.0), Vec3(0.5, 2.0, 1.0)}, ok),
               std::runtime_error);
}

// ------------------------------------------------------------------------------------------
// Device II: cylinder on a bottom plate.

const DeviceIIGeometry kPlate{/*axis_x=*/0.3, /*axis_y=*/-0.2, /*radius=*/0.1, /*plate_z=*/0.05};
constexpr double kS2 = 0.004;   // lattice spacing
constexpr double kA2 = 0.0012;  // tetrahedron circumradius

/// What the cone builder knows about the pile it placed.
struct Cone {
  Pile pile;
  int plate_bodies = 0;
  int tip_body = -1;
  double h = 0.0;  // tip height above the plate (body centre of the tip particle)
};

/// Cone of half-angle complement alpha (surface slope alpha) with its tip h above the plate at
/// xy = tip. Columns on a square lattice through the tip; levels run down from each column's
/// surface height, z = plate_z + h - tan(alpha) r - m kS2, so the tip column is the unique
/// highest. Only columns on the plate (within R - kS2 / 2 of the axis) are built.
Cone make_cone(double alpha_deg, double h, double tip_x, double tip_y) {
  Cone c;
  c.h = h;
  const double t = std::tan(deg2rad(alpha_deg));
  const int n = static_cast<int>(2.0 * kPlate.radius / kS2) + 1;
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double x = tip_x + i * kS2;
      const double y = tip_y + j * kS2;
      if (std::hypot(x - kPlate.axis_x, y - kPlate.axis_y) > kPlate.radius - 0.5 * kS2) continue;
      const double surface = kPlate.plate_z + h - t * std::hypot(x - tip_x, y - tip_y);
      for (int m = 0;; ++m) {
        const double z = surface - m * kS2;
        if (z < kPlate.plate_z + 0.5 * kS2) break;
        const int b = c.pile.add_tetra(Vec3(x, y, z), kA2);
        ++c.plate_bodies;
        if (i == 0 && j == 0 && m == 0) c.tip_body = b;
      }
    }
  }
  return c;
}

/// Particles that fell off the plate, all higher than the pile: must all be ignored.
void add_fallen_particles(Pile& p) {
  const double R = kPlate.radius;
  p.add_tetra(Vec3(kPlate.axis_x + 1.5 * R, kPlate.axis_y, kPlate.plate_z + 1.0), kA2);
  p.add_tetra(Vec3(kPlate.axis_x, kPlate.axis_y - 1.2 * R, kPlate.plate_z + 2.0), kA2);
  p.add_tetra(Vec3(kPlate.axis_x - 0.8 * R, kPlate.axis_y + 0.8 * R, kPlate.plate_z + 2.0), kA2);
  // Straddles the rim: its highest centre is over the plate, its centroid at R + 0.001.
  const double x = kPlate.axis_x + R;
  const double zt = kPlate.plate_z + 3.0;
  p.add_custom({Vec3(x - 0.002, kPlate.axis_y, zt), Vec3(x + 0.002, kPlate.axis_y, zt - 0.01),
                Vec3(x + 0.002, kPlate.axis_y + 0.001, zt - 0.01),
                Vec3(x + 0.002, kPlate.axis_y - 0.001, zt - 0.01)});
}

TEST(AorDeviceII, RimPointsStartAtPlusXAndRunCounterClockwise) {
  EXPECT_EQ(kDeviceIIRimPoints, 360);
  const Vec3 p0 = device_II_rim_point(kPlate, 0);
  EXPECT_NEAR(p0.x(), kPlate.axis_x + kPlate.radius, 1e-15);
  EXPECT_NEAR(p0.y(), kPlate.axis_y, 1e-15);
  EXPECT_EQ(p0.z(), kPlate.plate_z);
  const Vec3 p90 = device_II_rim_point(kPlate, 90);
  EXPECT_NEAR(p90.x(), kPlate.axis_x, 1e-15);
  EXPECT_NEAR(p90.y(), kPlate.axis_y + kPlate.radius, 1e-15);
  const Vec3 p1 = device_II_rim_point(kPlate, 1);
  EXPECT_NEAR((p1 - p0).norm(), 2.0 * kPlate.radius * std::sin(deg2rad(0.5)), 1e-15);
}

TEST(AorDeviceII, CentredConeAllThetaEqual) {
  for (const double alpha : kAlphas) {
    SCOPED_TRACE("alpha = " + std::to_string(alpha));
    const double h = std::tan(deg2rad(alpha)) * kPlate.radius;  // surface meets the plate at R
    Cone c = make_cone(alpha, h, kPlate.axis_x, kPlate.axis_y);
    ASSERT_GT(c.plate_bodies, 1000);
    add_fallen_particles(c.pile);

    const AorResult r = aor_device_II(c.pile.centres, c.pile.body_of, kPlate);
    EXPECT_EQ(r.apex_body, c.tip_body);
    EXPECT_EQ(r.bodies_counted, c.plate_bodies);
    EXPECT_NEAR(r.apex.x(), kPlate.axis_x, 1e-12);
    EXPECT_NEAR(r.apex.y(), kPlate.axis_y, 1e-12);
    EXPECT_NEAR(r.horizontal_distance, 0.0, 1e-12);
    const double Z = h + kA2;  // the tip particle's up-vertex
    EXPECT_NEAR(r.z_apex_height, Z, 1e-12);

    const double expected = rad2deg(std::atan(Z / kPlate.radius));
    ASSERT_EQ(r.theta_i_deg.size(), 360u);
    for (std::size_t i = 0; i < r.theta_i_deg.size(); ++i) {
      EXPECT_NEAR(r.theta_i_deg[i], expected, 1e-9) << "i = " << i;
    }
    EXPECT_NEAR(r.theta_deg, expected, 1e-9);
    // The up-vertex sits kA2 above the cone tip: |dZ| = kA2, so |theta - alpha| <= kA2 / R rad.
    EXPECT_NEAR(r.theta_deg, alpha, rad2deg(kA2 / kPlate.radius));

    // Body centres only: the tip is exactly on the cone, theta = alpha.
    const AorResult rb = aor_device_II(c.pile.body_centres, kPlate);
    EXPECT_EQ(rb.apex_body, c.tip_body);
    EXPECT_EQ(rb.bodies_counted, c.plate_bodies);
    EXPECT_NEAR(rb.theta_deg, alpha, 1e-9);
    EXPECT_NEAR(rb.theta_i_deg.front(), alpha, 1e-9);
    EXPECT_NEAR(rb.theta_i_deg.back(), alpha, 1e-9);
  }
}

/// Checks every theta_i against the law of cosines for an apex at distance d from the axis in
/// direction phi_deg, height Z: |apex - p_i|^2 = R^2 + d^2 - 2 R d cos(i - phi).
void expect_off_axis(const AorResult& r, double Z, double d, int phi_deg) {
  const double R = kPlate.radius;
  ASSERT_EQ(r.theta_i_deg.size(), 360u);
  for (int i = 0; i < 360; ++i) {
    const double dist = std::sqrt(R * R + d * d - 2.0 * R * d * std::cos(deg2rad(i - phi_deg)));
    EXPECT_NEAR(r.theta_i_deg[static_cast<std::size_t>(i)], rad2deg(std::atan(Z / dist)), 1e-9)
        << "i = " << i;
  }
  const double th_max = rad2deg(std::atan(Z / (R - d)));  // nearest rim point, toward the apex
  const double th_min = rad2deg(std::atan(Z / (R + d)));  // farthest, opposite side
  const auto at = [&](int i) { return r.theta_i_deg[static_cast<std::size_t>(i % 360)]; };
  EXPECT_NEAR(at(phi_deg), th_max, 1e-9);
  EXPECT_NEAR(at(phi_deg + 180), th_min, 1e-9);
  for (int i = 0; i < 360; ++i) {
    EXPECT_LE(at(i), th_max + 1e-12);
    EXPECT_GE(at(i), th_min - 1e-12);
  }
  EXPECT_NEAR(r.theta_deg, 0.5 * (th_max + th_min), 1e-9);
  EXPECT_NEAR(r.horizontal_distance, d, 1e-12);
  EXPECT_NEAR(r.z_apex_height, Z, 1e-12);
}

TEST(AorDeviceII, OffAxisApexTowardPlusX) {
  // Cone tip 0.3 R from the axis toward +x: theta_0 is the largest, theta_180 the smallest.
  const double alpha = 41.4;
  const double d = 0.3 * kPlate.radius;
  const double h = std::tan(deg2rad(alpha)) * (kPlate.radius - d);
  Cone c = make_cone(alpha, h, kPlate.axis_x + d, kPlate.axis_y);
  add_fallen_particles(c.pile);

  const AorResult r = aor_device_II(c.pile.centres, c.pile.body_of, kPlate);
  EXPECT_EQ(r.apex_body, c.tip_body);
  EXPECT_EQ(r.bodies_counted, c.plate_bodies);
  expect_off_axis(r, h + kA2, d, 0);
  EXPECT_GT(r.theta_i_deg[0], r.theta_i_deg[1]);
  EXPECT_GT(r.theta_i_deg[0], r.theta_i_deg[359]);

  const AorResult rb = aor_device_II(c.pile.body_centres, kPlate);
  expect_off_axis(rb, h, d, 0);
  EXPECT_NEAR(rb.theta_i_deg[0], alpha, 1e-9);  // the cone surface meets the rim at i = 0
}

TEST(AorDeviceII, OffAxisApexAtThirtySevenDegrees) {
  const double alpha = 30.0;
  const double d = 0.45 * kPlate.radius;
  const double phi = deg2rad(37.0);
  const double h = std::tan(deg2rad(alpha)) * (kPlate.radius - d);
  Cone c =
      make_cone(alpha, h, kPlate.axis_x + d * std::cos(phi), kPlate.axis_y + d * std::sin(phi));
  add_fallen_particles(c.pile);
  const AorResult r = aor_device_II(c.pile.centres, c.pile.body_of, kPlate);
  EXPECT_EQ(r.apex_body, c.tip_body);
  expect_off_axis(r, h + kA2, d, 37);
}

TEST(AorDeviceII, ApexAboveRimPointIsNinety) {
  // A particle on the plate whose highest centre is exactly above rim point 0: theta_0 = 90.
  const Vec3 p0 = device_II_rim_point(kPlate, 0);
  Pile p;
  p.add_custom({p0 + Vec3(0.0, 0.0, 0.02), p0 + Vec3(-0.01, 0.0, 0.0), p0 + Vec3(-0.01, 0.002, 0.0),
                p0 + Vec3(-0.01, -0.002, 0.0)});
  const AorResult r = aor_device_II(p.centres, p.body_of, kPlate);
  EXPECT_EQ(r.bodies_counted, 1);
  EXPECT_EQ(r.apex_index, 0);
  EXPECT_DOUBLE_EQ(r.theta_i_deg[0], 90.0);
  EXPECT_NEAR(r.theta_i_deg[180], rad2deg(std::atan(0.02 / (2.0 * kPlate.radius))), 1e-9);
}

TEST(AorDeviceII, DegenerateInputsThrow) {
  const std::vector<Vec3> c{Vec3(kPlate.axis_x, kPlate.axis_y, 0.1)};
  const std::vector<int> b{0};
  const double nan = std::numeric_limits<double>::quiet_NaN();

  DeviceIIGeometry g = kPlate;
  g.radius = 0.0;
  expect_invalid([&] { aor_device_II(c, b, g); }, "radius");
  g.radius = -0.1;
  expect_invalid([&] { aor_device_II(c, b, g); }, "radius");
  g.radius = nan;
  expect_invalid([&] { aor_device_II(c, b, g); }, "radius");
  g = kPlate;
  g.axis_x = nan;
  expect_invalid([&] { aor_device_II(c, b, g); }, "axis_x");
  g = kPlate;
  g.axis_y = std::numeric_limits<double>::infinity();
  expect_invalid([&] { aor_device_II(c, b, g); }, "axis_y");
  g = kPlate;
  g.plate_z = nan;
  expect_invalid([&] { aor_device_II(c, b, g); }, "plate_z");

  expect_invalid([&] { aor_device_II(c, std::vector<int>{}, kPlate); }, "body_of");
  expect_invalid([&] { aor_device_II(c, std::vector<int>{-3}, kPlate); }, "body_of[0]");
  expect_invalid([&] { aor_device_II(std::vector<Vec3>{Vec3(nan, 0.0, 0.0)}, kPlate); },
                 "centres[0]");

  EXPECT_THROW(aor_device_II(std::vector<Vec3>{}, kPlate), std::runtime_error);
  // Everything fell off the plate.
  EXPECT_THROW(
      aor_device_II(
          std::vector<Vec3>{Vec3(kPlate.axis_x + 2.0 * kPlate.radius, kPlate.axis_y, 0.1)}, kPlate),
      std::runtime_error);
}

}  // namespace
