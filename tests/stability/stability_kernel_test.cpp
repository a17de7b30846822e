// Stability suite, the kernels on flat faces against analytic answers (the fixes of
// potential_contact.cpp and levelset_contact.cpp):
// * a k = 0 rounded cube face down on a panel and a disk, in its template's body frame (the
//   principal frame of a nearly isotropic body, so its faces are parallel to the plate only to
//   round-off): the overlap is the deficit of the face's height, the normal the plate's, the point
//   under the centre, no torque (it reported 0.83 mm, 50 N);
// * two such cubes face to face, offset sideways: overlap, normal, and the point at the centre of
//   the faces' overlap rectangle;
// * the contact of a tilted k = 0 face and of a tilted level-set face is conservative (its
//   generalised stiffness is symmetric): no energy can be gained;
// * a level-set cube face on a panel carries k delta in total (it was split into several patches
//   each carrying about k delta).
#include "contact/pairs/levelset_contact.h"
#include "contact/pairs/potential_contact.h"
#include "stability/stability_util.h"

namespace ss {
namespace {

constexpr double d = 2.5e-3, r = 0.5e-3;  // a 6 mm cube: faces at 3 mm

Wall disk_floor() {
  Wall w;
  w.kind = kWallDisk;
  w.radius = 0.05;
  return w;
}

ContactGeom wall_contact(const pairs::WorldPotential& A, const Wall& w, bool* touching = nullptr) {
  ContactGeom g;
  pairs::WallWarm warm;
  pairs::PotentialStats st;
  const bool t = pairs::potential_wall(A, w, g, warm, st);
  if (touching) *touching = t;
  return g;
}

/// The 6 mm k = 0 cube template of the suite posed at x in orientation q (its body frame is the
/// principal frame of a nearly isotropic body: arbitrary, so the faces are parallel to the world
/// axes only to round-off).
pairs::WorldPotential template_cube(const Vec3& x, const Quat& q) {
  const stab::Rep& rep = stab::rep("PotentialCubeK0");
  return pairs::posed_potential(rep.t.geometry.as<PotentialGeometry>(), x,
                                q.toRotationMatrix());
}

TEST(StabilityKernel, PotentialK0FaceOnPlateIsExact) {
  const stab::Rep& rep = stab::rep("PotentialCubeK0");
  const double delta = 5e-8;
  const Vec3 x(0.013, -0.007, d + r - delta);
  for (const Wall& w : {stab::floor(0.05), disk_floor()}) {
    bool t = false;
    const ContactGeom g = wall_contact(template_cube(x, rep.face), w, &t);
    ASSERT_TRUE(t);
    EXPECT_NEAR(g.overlap, delta, 1e-15);
    EXPECT_LT((g.normal - Vec3::UnitZ()).norm(), 1e-12);
    EXPECT_NEAR(g.point.x(), x.x(), 1e-12);
    EXPECT_NEAR(g.point.y(), x.y(), 1e-12);
    EXPECT_NEAR(g.point.z(), -0.5 * delta, 1e-15);
    const Vec3 torque = (g.point - x).cross(stab::kKn * g.overlap * g.normal);
    EXPECT_LT(torque.norm(), 1e-9 * stab::kKn * delta * d);
  }
}

// The same cube resting face down on a panel and a disk under gravity, step by step through the
// pipeline (warm starts kept in the kernel state): at every step the contact is the analytic one
// for the current pose, overlap = height of the lowest point below the plate, normal +z, point
// under the centre. (Before: the kernel reported an edge 0.8 mm deep within a few steps and the
// cube was launched, 2.5 m in 1e5 steps.)
TEST(StabilityKernel, PotentialK0RestingFaceStaysExact) {
  const stab::Rep& rep = stab::rep("PotentialCubeK0");
  for (const Wall& wall : {stab::floor(0.05), disk_floor()}) {
    World w;
    const auto ti = w.add_template(rep.t);
    const double h = stab::lowest(rep, rep.face), dz = rep.t.mass * stab::kG / stab::kKn;
    w.add_body(ti, Vec3(0.013, -0.007, h - dz), rep.face);
    w.walls.push_back(wall);
    PhysicsOptions o = stab::physics(0.5, 0.5);
    o.gravity = Vec3(0, 0, -stab::kG);
    o.skin = 0.25 * rep.size();
    w.dt = 0.2 * rep.dt_cr();
    Simulation sim(w, o);
    for (int s = 0; s < 50; ++s) {
      sim.step();
      ASSERT_EQ(w.pw.touching_count(), 1u) << "step " << s;
      std::size_t c = 0;
      while (!w.pw.touching[c]) ++c;
      const ContactGeom& g = w.pw.geom[c];
      const Vec3 x = w.bodies.x[0];
      const double expect = stab::lowest(rep, w.bodies.q[0]) - x.z();
      EXPECT_NEAR(g.overlap, expect, 1e-12) << "step " << s;
      EXPECT_LT((g.normal - Vec3::UnitZ()).norm(), 1e-9) << "step " << s;
      EXPECT_LT(std::hypot(g.point.x() - x.x(), g.point.y() - x.y()), 1e-9) << "step " << s;
    }
  }
}

TEST(StabilityKernel, PotentialK0FaceOnFaceIsExact) {
  const stab::Rep& rep = stab::rep("PotentialCubeK0");
  const double delta = 2e-6, ox = 0.7 * d, oy = -0.3 * d;
  const pairs::WorldPotential B = template_cube(Vec3::Zero(), rep.face);
  const pairs::WorldPotential A = template_cube(Vec3(ox, oy, 2 * (d + r) - delta), rep.face);
  ContactGeom g;
  pairs::PairWarm warm;
  pairs::PotentialStats st;
  ASSERT_TRUE(pairs::potential_pair(A, B, g, warm, st));
  EXPECT_NEAR(g.overlap, delta, 1e-14);
  EXPECT_LT((g.normal - Vec3::UnitZ()).norm(), 1e-10);
  // The faces' overlap: x in [ox - 3, 3] mm, y in [-3, oy + 3] mm; its centre.
  EXPECT_NEAR(g.point.x(), 0.5 * ox, 1e-9);
  EXPECT_NEAR(g.point.y(), 0.5 * oy, 1e-9);
  EXPECT_NEAR(g.point.z(), d + r - 0.5 * delta, 1e-12);
}

/// The contact force of body A is the gradient of an energy: its generalised stiffness is
/// symmetric. With q = (z, theta_x, theta_y) (a translation along z and rotations about the world
/// axes through x) and Q(q) = (F_z, T_x, T_y), dQ_i / dq_j = dQ_j / dq_i, by central differences.
/// (The contact reported k max(d_i) at the centroid of the depths before, whose stiffness is not
/// symmetric.)
template <class Contact>
void expect_conservative(const Contact& contact, const Vec3& x, const Mat3& R0, double len,
                         double tol) {
  auto Q = [&](int j, double h) {
    Vec3 dx = Vec3::Zero(), rot = Vec3::Zero();
    if (j == 0) dx.z() = h;
    else rot[j - 1] = h;
    const Mat3 R = rot.norm() > 0 ? Mat3(Eigen::AngleAxisd(rot.norm(), rot.normalized()) * R0) : R0;
    Vec3 f, t;
    contact(x + dx, R, f, t);
    return Vec3(f.z(), t.x(), t.y());
  };
  const double step[3] = {1e-9, 1e-7, 1e-7};  // m, rad, rad
  Mat3 K;
  for (int j = 0; j < 3; ++j) K.col(j) = (Q(j, step[j]) - Q(j, -step[j])) / (2 * step[j]);
  const Vec3 q0 = Q(0, 0);
  ASSERT_GT(q0.x(), 0);
  const double scale[3] = {1.0, len, len};  // K_ij in N / m times the lever arms
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const double kij = K(i, j) / (scale[i] * scale[j]), kji = K(j, i) / (scale[i] * scale[j]);
      EXPECT_NEAR(kij, kji, tol * std::max({std::abs(kij), std::abs(kji), std::abs(K(0, 0))}))
          << "K(" << i << ", " << j << ")";
    }
}

TEST(StabilityKernel, PotentialK0TiltedFaceContactIsConservative) {
  const Wall w = stab::floor(0.05);
  const Mat3 R0 = Mat3(Eigen::AngleAxisd(2e-3, Vec3(1, 0.4, 0).normalized())) *
                  stab::rep("PotentialCubeK0").face.toRotationMatrix();
  auto contact = [&](const Vec3& xx, const Mat3& R, Vec3& f, Vec3& t) {
    bool touching = false;
    const ContactGeom g = wall_contact(template_cube(xx, Quat(R)), w, &touching);
    if (!touching) {
      f.setZero();
      t.setZero();
      return 0.0;
    }
    f = stab::kKn * g.overlap * g.normal;
    t = (g.point - xx).cross(f);
    return g.overlap;
  };
  expect_conservative(contact, Vec3(1e-3, 2e-3, d + r - 2e-6), R0, d, 1e-3);
}

const stab::Rep& ls_cube() { return stab::rep("LevelSetCube"); }

/// A level-set cube against the floor: the total force and torque about its centre of its rows,
/// and the sum of their overlaps.
double ls_wall(const Vec3& xx, const Mat3& R, Vec3& f, Vec3& t, int* rows = nullptr) {
  const auto A = pairs::posed_levelset(test::lsg(ls_cube().t), xx, R);
  pairs::LevelSetContacts pc;
  pairs::LevelSetStats st;
  f.setZero();
  t.setZero();
  double s = 0;
  if (pairs::levelset_wall(A, stab::floor(0.05), pc, st))
    for (int k = 0; k < pc.n; ++k) {
      const Vec3 fk = stab::kKn * pc.c[k].overlap * pc.c[k].normal;
      f += fk;
      t += (pc.c[k].point - xx).cross(fk);
      s += pc.c[k].overlap;
    }
  if (rows) *rows = pc.n;
  return s;
}

TEST(StabilityKernel, LevelSetCubeFaceCarriesExactlyOneSpring) {
  const stab::Rep& rep = ls_cube();
  const Mat3 R = rep.face.toRotationMatrix();
  const double delta = 2e-5, h0 = stab::lowest(rep, rep.face);
  Vec3 f, t;
  int rows = 0;
  const double s = ls_wall(Vec3(2e-3, -1e-3, h0 - delta), R, f, t, &rows);
  EXPECT_GE(rows, 1);
  // The face is flat, its nodes delta deep (those within a voxel of its edges lie on the grid's
  // rounded edge, a little shallower): k delta in all within 1 %, along the plate normal.
  EXPECT_NEAR(s, delta, 1e-2 * delta);
  EXPECT_NEAR(f.z(), stab::kKn * delta, 1e-2 * stab::kKn * delta);
  EXPECT_LT(Vec3(f.x(), f.y(), 0).norm(), 1e-9 * f.z());
  // The force acts within the face, near its middle (the nodes' centroid, within a node spacing).
  EXPECT_LT(std::hypot(t.x(), t.y()) / f.z(), 1e-3);  // node spacing 0.7 mm
}

TEST(StabilityKernel, LevelSetTiltedFaceContactIsConservative) {
  const stab::Rep& rep = ls_cube();
  const Mat3 R0 = Mat3(Eigen::AngleAxisd(1e-3, Vec3(1, 0.4, 0).normalized())) * rep.face.toRotationMatrix();
  const double h0 = stab::lowest(rep, Quat(R0));
  auto contact = [&](const Vec3& xx, const Mat3& R, Vec3& f, Vec3& t) { return ls_wall(xx, R, f, t); };
  // The whole face touches. Within 5 % of k_n: the nodes within a voxel of the face's edges lie
  // on the grid's rounded edge, so the patch is not exactly flat (before: 160 %).
  expect_conservative(contact, Vec3(0, 0, h0 - 2e-5), R0, 3e-3, 5e-2);
}

}  // namespace
}  // namespace ss
