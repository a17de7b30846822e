// Geometry of a rounded convex potential particle (Houlsby 2009; 3D form of Boon, Houlsby and
// Utili 2013), in the body frame:
//
//   f(y) = (1 - k) [ sum_i <n_i . y - d_i>^2 - r^2 ] + k [ |y - o|^2 - R^2 ],   <a> = max(a, 0)
//
// f < 0 inside, f = 0 on the surface. Planes n_i . y = d_i (unit outward normals) bound the inner
// polytope; r is the rounding radius (a flat face lies at n_i . y = d_i + r); k in [0, 1] blends
// in the sphere of radius R about o (o = the origin of the input frame, carried into the body
// frame). f is convex and C1; its Hessian is piecewise constant:
//   grad f = 2 (1 - k) sum_{active} <n_i . y - d_i> n_i + 2 k (y - o),
//   H      = 2 (1 - k) sum_{active} n_i n_i^T + 2 k I.
// A sphere element is the same function with no planes and k = 1 (R = its radius).
#pragma once

#include "shapes/shape.h"
#include "core/types.h"

#include <array>
#include <vector>

namespace ss {

/// The element kind of this representation: rounded convex potential particle (PotentialGeometry).
inline constexpr ElemKind kElemPotential = 1;

/// Most planes a potential particle may have (the kernels keep a world copy on the stack).
constexpr int kMaxPotentialPlanes = 32;
/// Most vertices of the inner polytope kept for the k = 0 wall contact (2 n - 4 for n planes in
/// general position; 60 for 32 planes).
constexpr int kMaxPotentialVertices = 64;
/// Most edges of that polytope (3 V / 2 for a simple polytope).
constexpr int kMaxPotentialEdges = 128;
/// Default step tolerance of the warm-started Newton solves (pair contact point, wall support
/// point), relative to the body size: the step after which a solve stops (docs/models.md).
/// 3e-6: Newton converges quadratically, so the accepted point is still within about 1e-11 of
/// the size (tests/contact/potential_pair_test.cpp), at about 0.8 of the per-step cost of 1e-11;
/// ten seeds per device at 300 particles give the same angle (docs/results.md).
constexpr double kPotentialSolveTolerance = 3e-6;

struct PotentialGeometry {
  std::vector<Vec3> normals;    ///< unit outward normals n_i, body frame
  std::vector<double> offsets;  ///< d_i, m
  double r = 0;                 ///< rounding radius, m
  double k = 0;                 ///< sphere blend in [0, 1]
  double R = 0;                 ///< blend sphere radius, m
  Vec3 o = Vec3::Zero();        ///< blend sphere centre, body frame
  double bound_radius = 0;      ///< encloses the body about the body origin (centre of mass)
  double curvature_radius = 0;  ///< R* used by the contact law for this particle (see models.md)
  /// The warm-started Newton solves of its contacts accept their point once a step is below
  /// solve_tolerance L (L: the larger bounding radius of the pair), and the step of the weight
  /// or multiplier below max(1e-9, 10 solve_tolerance) (relative to the multiplier for walls).
  double solve_tolerance = kPotentialSolveTolerance;
  /// An upper bound of the Hessian's largest eigenvalue anywhere, 2 ((1 - k) lambda_max(sum_i
  /// n_i n_i^T) + k) (a sum over every plane bounds the sum over the active ones): the gradient's
  /// Lipschitz constant, which bounds how far a certificate of separation holds as the bodies
  /// move (potential_pairs.cpp). 0: not known, and no such certificate is kept. Set, with
  /// fingerprint, by finish_potential_geometry.
  double hessian_bound = 0;
  /// A hash of everything f depends on (planes, r, k, R, o), as an integer-valued double (0: none):
  /// a kept certificate names the geometries it was proven for, so that it is never applied to
  /// another (a checkpoint resumed with another shape).
  double fingerprint = 0;
  /// k = 0 only: vertices of the inner polytope n_i . y <= d_i (body frame). With orthogonal
  /// planes the body is that polytope swept by a sphere of radius r; the contact kernels use its
  /// vertices and edges (potential_contact.cpp).
  std::vector<Vec3> vertices;
  /// Edges of the inner polytope: pairs of vertex indices sharing two planes.
  std::vector<std::array<int, 2>> edges;
};

/// Vertices of the polytope {y : n_i . y <= d_i} (every feasible intersection of three planes,
/// duplicates merged).
std::vector<Vec3> potential_vertices(const std::vector<Vec3>& normals,
                                     const std::vector<double>& offsets);
/// Edges of that polytope: the vertex pairs that lie together on two of the planes.
std::vector<std::array<int, 2>> potential_edges(const std::vector<Vec3>& normals,
                                                const std::vector<double>& offsets,
                                                const std::vector<Vec3>& vertices);

/// Sets the fields of g derived from its planes and blend: hessian_bound (a little above the
/// exact value, so that round-off in the eigenvalue cannot make it low) and then fingerprint
/// (never 0). Whatever builds or changes a geometry calls it last.
void finish_potential_geometry(PotentialGeometry& g);

/// f, its gradient and Hessian at y (frame of the given planes). Always inlined: at each call
/// the null or non-null g and H are known, so the branches on them go, and a Newton iteration
/// of the kernels keeps its values in registers across the evaluations.
[[gnu::always_inline]] inline double potential_eval(const Vec3* n, const double* d, int np, double r, double k, double R,
                             const Vec3& o, const Vec3& y, Vec3* g, Mat3* H) {
  double s = 0;
  Vec3 gp = Vec3::Zero();
  Mat3 hp = Mat3::Zero();
  for (int i = 0; i < np; ++i) {
    const double a = n[i].dot(y) - d[i];
    if (a > 0) {
      s += a * a;
      if (g) gp += a * n[i];
      if (H) hp.noalias() += n[i] * n[i].transpose();
    }
  }
  const Vec3 dy = y - o;
  if (g) *g = 2.0 * ((1.0 - k) * gp + k * dy);
  if (H) *H = 2.0 * ((1.0 - k) * hp + k * Mat3::Identity());
  return (1.0 - k) * (s - r * r) + k * (dy.squaredNorm() - R * R);
}

inline double potential_eval(const PotentialGeometry& p, const Vec3& y, Vec3* g = nullptr,
                             Mat3* H = nullptr) {
  return potential_eval(p.normals.data(), p.offsets.data(), static_cast<int>(p.normals.size()),
                        p.r, p.k, p.R, p.o, y, g, H);
}

}  // namespace ss
