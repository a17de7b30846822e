// Narrow phase of rounded convex potential particles (and of spheres against them).
//
// Contact point: the most interior common point x* = argmin_x max(f_A(x), f_B(x)). It is found
// through the dual problem: for a weight w in [0, 1], x_w minimises the strictly convex
// (1 - w) f_A + w f_B (Newton with backtracking; the Hessian is piecewise constant); the dual
// derivative D(w) = f_B(x_w) - f_A(x_w) decreases in w and vanishes at the optimum; w is found by
// Newton on D (dD/dw = -(g_B - g_A)^T H_w^-1 (g_B - g_A)) inside a bisection bracket. A positive
// dual value (1 - w) f_A + w f_B at any x_w proves the bodies apart (weak duality), so separated
// candidates exit early. Warm start: x* and w of the last step. A solve that has not converged
// after 40 outer iterations is restarted cold by pure bisection (a counted fallback); if that
// fails too it is counted as non-converged and its last interior point is used.
//
// Normal: n = (g_B/|g_B| - g_A/|g_A|) normalised at x* (from B to A; at the optimum the two
// gradients are antiparallel). Overlap: along the line x* + s n, B's surface at s_B > 0 and A's
// at -s_A (in closed form: f is piecewise quadratic along a line): delta = s_A + s_B, contact
// point in the middle of the overlap x* + n (s_B - s_A) / 2.
//
// Walls are zero-thickness surfaces: q* = argmin f_A over the wall (projected Newton on the
// wall's parameters: panel rectangle, disk and its rim, cylinder shell with its end circles),
// n = -grad f_A(q*) / |grad f_A(q*)| (from the wall to the particle), delta = the distance from q*
// to A's surface along -n, point q* - n delta / 2. For a sphere these reduce exactly to the
// sphere kernels.
//
// Fast paths (counted as `fast`): both iterative problems are first solved by Newton on their
// optimality systems in all unknowns at once, warm-started from the last step (pairs: x* and w;
// walls: the deepest point and its multiplier), which takes one to three iterations while a
// contact persists. Only when that fails (a weight or multiplier leaving its range, a singular
// Hessian, no convergence in 12 iterations) do the nested solves above run.
#pragma once

#include "contact/geom.h"
#include "contact/wall.h"
#include "shapes/potential/potential_geometry.h"

#include <algorithm>
#include <cstdint>

namespace ss::pairs {

/// A convex potential posed in the world frame (a potential particle, or a sphere).
struct WorldPotential {
  int n = 0;
  Vec3 nrm[kMaxPotentialPlanes];
  double d[kMaxPotentialPlanes];
  double r = 0, k = 1, R = 0;
  Vec3 o = Vec3::Zero();       ///< blend sphere centre, world
  Vec3 centre = Vec3::Zero();  ///< centre of the bounding sphere
  double bound = 0;            ///< bounding radius
  double curv = 0;             ///< curvature radius for R*
  /// PotentialGeometry::solve_tolerance; 0 for a sphere (a pair takes its partner's).
  double tol = kPotentialSolveTolerance;
  /// k = 0 only: the inner polytope's vertices, world (0 otherwise; see potential_wall).
  int nv = 0;
  Vec3 vert[kMaxPotentialVertices];
  int ne = 0;                                     ///< edges, k = 0 only
  std::array<std::uint8_t, 2> edge[kMaxPotentialEdges];  ///< vertex index pairs
  [[gnu::always_inline]] double eval(const Vec3& x, Vec3* g = nullptr, Mat3* H = nullptr) const {
    return potential_eval(nrm, d, n, r, k, R, o, x, g, H);
  }
};

/// Geometry `g` (body frame) at pose (x, Rm).
WorldPotential posed_potential(const PotentialGeometry& g, const Vec3& x, const Mat3& Rm);
/// The same into an existing P (every field its value depends on is set; no 3 KB copy).
void pose_potential(const PotentialGeometry& g, const Vec3& x, const Mat3& Rm, WorldPotential& P);
/// A sphere (centre c, radius r) as a potential: f = |x - c|^2 - r^2.
WorldPotential sphere_potential(const Vec3& c, double r);
void pose_sphere_potential(const Vec3& c, double r, WorldPotential& P);

struct PotentialStats {
  std::uint64_t solves = 0;        ///< calls that reached the iterative solve
  std::uint64_t fallbacks = 0;     ///< pair: nested solve failed, cold bisection used; wall:
                                   ///< support point failed, line root used (the kernels count
                                   ///< the wall ones as wall_fallbacks)
  std::uint64_t nonconverged = 0;  ///< the fallback did not converge either
  std::uint64_t iterations = 0;    ///< inner Newton iterations
  std::uint64_t fast = 0;          ///< solves settled by the warm-started KKT Newton alone
  std::uint64_t wall_fallbacks = 0;  ///< totals only: the wall kernels' fallbacks
  /// Of the solves, the pairs whose kept certificate proved them apart again without posing
  /// either body (the batch kernel; pair_apart_kept).
  std::uint64_t kept_apart = 0;
  PotentialStats& operator+=(const PotentialStats& o) {
    solves += o.solves;
    fallbacks += o.fallbacks;
    nonconverged += o.nonconverged;
    iterations += o.iterations;
    fast += o.fast;
    wall_fallbacks += o.wall_fallbacks;
    kept_apart += o.kept_apart;
    return *this;
  }
};

/// Warm start of a pair solve (world point and weight); valid when w > 0.
struct PairWarm {
  Vec3 x = Vec3::Zero();
  double w = 0;
  /// Out: true when the warm-started Newton proved the pair apart by its certificate at x (see
  /// kkt_newton), with both sides' values and gradients there (world): what a batch kernel needs
  /// to know, at later steps, that the same test would prove the pair apart again (pair_apart_kept).
  bool certified = false;
  double fA = 0, fB = 0;
  Vec3 gA = Vec3::Zero(), gB = Vec3::Zero();
};

/// The dual weight a pair's warm start keeps after a solve (never 0, which means "none"); the batch
/// kernel keeps a pair apart with it too, so both store the same bits.
inline double kept_weight(double w) { return std::max(w, 1e-12); }

/// What a certificate of separation of a pair (A, B) at the point x with weight w says, kept in
/// the bodies' frames: the point in each (yA, yB), each side's value and gradient (body frame).
/// Later, with the bodies moved so that x (kept in B's frame) lies at yA' in A's frame and yB' in
/// B's, convexity and the gradients' Lipschitz bound H (PotentialGeometry::hessian_bound) give
///   f_A(x) >= fA - |gA| |yA' - yA|,   |grad f_A(x) - R_A gA| <= H_A |yA' - yA|   (and for B),
/// hence a lower bound of the certificate (1 - w) f_A + w f_B - |(1 - w) g_A + w g_B|^2 / (2 m).
struct PairApartCert {
  Vec3 yA, gA, yB, gB;
  double fA = 0, fB = 0;
};
/// |v|_1, an upper bound of |v| with no square root.
inline double norm1(const Vec3& v) { return (std::abs(v.x()) + std::abs(v.y())) + std::abs(v.z()); }

/// That lower bound at the bodies' poses now (xA, RA; B's frame given by yB, the point x in it),
/// with the point x (world) and weight w, less the certificate's threshold 1e-12 L^2 and a margin
/// far above the round-off of evaluating the certificate in world coordinates, times 2 m (m is
/// kkt_newton's 2 ((1 - w) k_A + w k_B) > 0; HA and HB the sides' Hessian bounds): when positive,
/// kkt_newton's first test at (x, w) proves the pair apart again. (It is never above 2 m times the
/// certificate less its threshold; below a blend of m = 1e-6 it does not apply.) The norms of displacements and gradients are bounded above
/// by their 1-norms (no square root; that only makes the bound a little more cautious), and
/// |G + e|^2 <= |G|^2 + (2 |G|_1 + E) E for |e| <= E. NaN, or -1, where it does not apply.
inline double pair_apart_bound(const PairApartCert& c, const Vec3& x, const Vec3& yB, double w,
                               double L, double m, double HA, double HB, const Vec3& xA,
                               const Mat3& RA, const Mat3& RB) {
  if (!(m >= 1e-6) || !(HA > 0) || !(HB > 0) || !(w > 0 && w < 1)) return -1.0;
  const Vec3 yA = RA.transpose() * (x - xA);
  const double dA = norm1(yA - c.yA), dB = norm1(yB - c.yB);
  const double w1 = 1.0 - w;
  const Vec3 G = w1 * (RA * c.gA) + w * (RB * c.gB);
  // |(1 - w) g_A + w g_B| at x is below |G| + E: the change of the gradients over the point's
  // displacement, and their round-off in world coordinates (some units of it times |x|).
  const double E = w1 * HA * dA + w * HB * dB + 1e-13 * (HA + HB) * (norm1(x) + L);
  const double Q = G.squaredNorm() + (2.0 * norm1(G) + E) * E;  // bounds that squared
  const double h = w1 * (c.fA - norm1(c.gA) * dA) + w * (c.fB - norm1(c.gB) * dB);
  // The margin: the evaluation kkt_newton would make, in world coordinates, errs by some units of
  // round-off of its terms and of |x|^2 (f is a sum of squares of n . x - d); 1e-9 of them is
  // far above that.
  const double L2 = L * L;
  const double keep = h - 1e-12 * L2 - 1e-9 * (L2 + std::abs(w1 * c.fA) + std::abs(w * c.fB)) -
                      1e-12 * x.squaredNorm();
  return 2.0 * m * keep - Q * (1.0 + 1e-9);
}
/// pair_apart_bound > 0 (false for a NaN anywhere).
inline bool pair_apart_kept(const PairApartCert& c, const Vec3& x, const Vec3& yB, double w, double L,
                            double m, double HA, double HB, const Vec3& xA, const Mat3& RA,
                            const Mat3& RB) {
  return pair_apart_bound(c, x, yB, w, L, m, HA, HB, xA, RA, RB) > 0;
}

/// A-B contact: true and g filled when they overlap. `warm` is read and updated.
bool potential_pair(const WorldPotential& A, const WorldPotential& B, ContactGeom& g,
                    PairWarm& warm, PotentialStats& st);

/// The most pairs potential_pairs takes at once.
constexpr int kPairLanes = 8;
/// potential_pair of the m pairs (A[j], B[j]), with the same results, warm starts and counts to
/// the bit (except in an SS_NATIVE build, where Eigen's own products may fuse); with `lanes` and
/// a CPU with AVX-512 their warm-started KKT Newton solves, and the geometry of most of their
/// contacts, run kPairLanes at a time, one pair per lane (core/lanes.h). Each entry's g and warm
/// are its own (the pairs are not taken in order). Returns how many pairs were solved in lanes.
int potential_pairs(const WorldPotential* const A[], const WorldPotential* const B[], int m,
                    ContactGeom* const g[], PairWarm warm[], bool touching[], PotentialStats& st,
                    bool lanes = true);
/// A potential not yet posed: its geometry at pose (x, R), as pose_potential takes them.
struct PotentialPose {
  const PotentialGeometry* g = nullptr;
  Vec3 x = Vec3::Zero();
  const Mat3* R = nullptr;
};
/// The same with each B given unposed: the lanes pose its planes themselves (pose_potential's
/// operations), and B is posed whole into Bs[j] only where a pair needs all of it (its contact
/// finished one pair at a time, two k = 0 bodies, a group with one pair to solve, no lanes).
/// Any m: the pairs go kPairLanes at a time, in order.
int potential_pairs(const WorldPotential* const A[], const PotentialPose B[], WorldPotential Bs[],
                    int m, ContactGeom* const g[], PairWarm warm[], bool touching[],
                    PotentialStats& st, bool lanes = true);
/// The same with both sides given unposed (A posed whole into As[j] where needed; As and Bs are
/// distinct arrays of m each). Without lanes, a run of pairs with one A (the same geometry,
/// position and rotation matrix) poses it once.
int potential_pairs(const PotentialPose A[], WorldPotential As[], const PotentialPose B[],
                    WorldPotential Bs[], int m, ContactGeom* const g[], PairWarm warm[],
                    bool touching[], PotentialStats& st, bool lanes = true);

/// Warm start of a wall solve (world points): q* on the wall (valid), and the deepest point p of
/// the particle with its multiplier mu (valid when mu > 0).
struct WallWarm {
  Vec3 q = Vec3::Zero();
  bool valid = false;
  Vec3 p = Vec3::Zero();
  double mu = 0;
};

/// A against a wall: true and g filled when they overlap. `warm` is read and updated.
bool potential_wall(const WorldPotential& A, const Wall& w, ContactGeom& g, WallWarm& warm,
                    PotentialStats& st);
/// potential_wall of the m particles A[j] against walls W[j], with the same results, warm starts
/// and counts to the bit (except in an SS_NATIVE build); with `lanes` and a CPU with AVX-512 the
/// wall minima of those against a cylinder shell (tie-break term 0), and the warm-started Newton
/// solves of the deepest point (below a panel or disk, and on the shell), run kPairLanes at a
/// time, one particle per lane. Each entry's g and warm are its own (the particles are not taken
/// in order). Returns how many wall minima ran in lanes, and adds to *supports_in_lanes (where
/// given) how many deepest-point solves did.
int potential_walls(const WorldPotential* const A[], const Wall* const W[], int m,
                    ContactGeom* const g[], WallWarm warm[], bool touching[], PotentialStats& st,
                    bool lanes = true, int* supports_in_lanes = nullptr);

/// Distance s > 0 from x0 (inside P) to P's surface along the direction u (0 when x0 is not
/// inside), in closed form: f is piecewise quadratic along a line.
double potential_line_root(const WorldPotential& P, const Vec3& x0, const Vec3& u);

}  // namespace ss::pairs

namespace ss {
/// Process-wide totals of the potential kernels (reset by reset_potential_counters; read by the
/// runner into the result file and by the tests).
pairs::PotentialStats potential_counters();
void reset_potential_counters();
}  // namespace ss
