// Narrow phase of level-set particles (and of spheres and walls against them).
//
// Non-convex bodies touch at several places; every surface node of one body found inside the
// other (phi < 0 at the node) is a contact point with depth d_i = -phi and normal n_i (from B to
// A: grad phi_B at A's nodes, -grad phi_A at B's nodes, normalised) and the middle of its local
// overlap m_i (m_i = x_i + n_i d_i / 2 for A's nodes, x_i - n_i d_i / 2 for B's).
//
// PATCHES. The penetrating nodes of a candidate, both ways, are grouped into patches, one per
// separate place of contact (e.g. one per touching lobe pair of two TC105 particles, one for a
// face lying on a plate): the connected components of the penetrating nodes, linked cluster by
// cluster when their nodes lie within 1.5 node spacings of each other with agreeing normals.
// Each patch is one contact whose force is the gradient of U = k Delta^2 / 2 with
//   Delta = (S4 / S3) (1 + (15/4) (S2 S4 / S3^2 - 1)),  S_p = sum_i d_i^p,
// which is d for a face lying flat (all depths equal) and the deepest depth for depths spread
// uniformly from 0 (a spherical cap: a lobe contact, so each patch still converges to the
// corresponding member contact of the clump; a tilted face touching along a strip). Flat patches
// (depths a linear function of position) take that gradient exactly: force k Delta sum w_i n_i,
// w_i = d Delta / d d_i, at sum w_i m_i / sum w_i, conservative; curved ones (caps) take the
// overlap min(Delta, max d_i) at the depth-weighted centroid with the depth-weighted normal (the
// gradient's point is noisy on the few nodes of a small cap). A single flat patch is shared
// among the quadrants of its tangent plane, up to four contacts with the same total force and
// torque, so a face resists twisting and rocking through separate tangential springs.
// A candidate holds kLevelSetSlots contacts (sub-contact slots: PairTable::pp_slots, the batch
// kernels in levelset_pairs.cpp keep each patch in its slot from step to step so that its
// tangential spring follows it); patches beyond that are merged into the nearest kept patch
// (counted as levelset_counters().patch_merges). See docs/models.md.
//
// Nodes are tested by clusters, and every cull is exact (it skips only work whose answer is "not
// inside"; tests/contact/levelset_pair_test.cpp, CullingChangesNoResult): a cluster is skipped
// when its bounding sphere misses the other body's bounding sphere (tested in the body frame over
// coordinate arrays, without a branch) or when the other body's distance bound
// (LevelSetGeometry::bound, a lower bound of the distance to the cells where phi can be negative,
// also beyond the stored band) exceeds its radius; a node is sampled only when its cell of the
// other grid has a negative corner (DenseLevelSet::maybe_negative, one bit per cell).
// NODE LISTS. Between steps a pair keeps, per direction, the list of the nodes that could come
// inside within a margin delta of relative motion: those whose bounding-sphere test passes with
// delta to spare, whose distance bound is at most delta, that have a cell with a negative corner
// within delta (DenseLevelSet::maybe_negative_near) and, inside the other grid's box, whose phi is
// at most L delta (L: the interpolant's Lipschitz constant, DenseLevelSet::lipschitz; a node with
// more cannot reach phi < 0 by moving delta). The margin is the other grid's voxel h over 2^(l+1),
// l = 0 to 6, chosen per pair and direction from the motion: a new list takes h / 4, a list the
// motion left after fewer than 4 uses is made again with twice the margin, and one still valid
// after 32 uses is made again with half (a settled pile moves little, so its lists shrink to the
// nodes within about a per cent of a voxel of the other surface; any margin gives the same
// result). While
// the nodes have moved by less than delta in the other body's grid since the list was made (bound:
// |dM|_F R + |du| for the map x_grid = M x_body + u, and the other centre's shift in the body frame)
// only the listed nodes are tested, in the same order: every node left out is still provably not
// inside, so the hits, their order and every result are those of the full test (tests:
// LevelSetPair.NodeListsChangeNoResult). A list longer than kLevelSetListNodes is not kept: the
// full test runs until the motion leaves the margin.
// A sample whose trilinear cell touches a voxel outside the stored band is "band-limited": its
// depth is taken as min(-phi, band depth) (never a silent zero) and counted
// (levelset_counters().band_limited); the runner warns when any occurred.
//
// Sphere element against a level set: the sphere centre c sampled in the grid, overlap
// r - phi_B(c), n = grad phi_B(c) normalised, point c - n (r - overlap / 2). When c lies outside
// the stored exterior band (the band is thinner than the sphere radius), B's nodes are tested
// against the analytic sphere instead (counted as sphere_fallbacks).
//
// Walls: A's nodes against the analytic wall (clusters and nodes more than 1e-9 m above it are
// ruled out first in the body frame, without a branch; the rest take the exact test). The particle's centre fixes the side of the
// (two-sided, zero-thickness) wall; a node beyond the wall plane (cylinder: beyond its radius)
// and within the wall's extent penetrates by its distance to the wall surface, normal = the wall
// normal towards the centre's side. When the centre itself is beyond the wall's extent (past a
// panel edge, a disk rim or a cylinder's end), the wall meets the body at its edge: the edge
// point q nearest the centre is sampled in A's grid (overlap -phi_A(q), n = -grad phi_A(q)).
#pragma once

#include "contact/geom.h"
#include "contact/wall.h"
#include "shapes/levelset/levelset_geometry.h"

#include <algorithm>
#include <cstdint>

namespace ss::pairs {

/// Sub-contact slots of a level-set candidate: the most separate contacts one pair can have at
/// once. Four covers a TC105 particle on a plate (three lobes down) and two TC105 particles
/// touching at two or three lobe pairs, with one to spare; each slot costs a row of the
/// candidate list (law history, force, gather entries) and kLevelSetSlotState doubles of state.
constexpr int kLevelSetSlots = 4;
/// Kernel state per slot row: the previous contact point in the body frame of the candidate's
/// body a (3 doubles) and a flag, 1 when the slot held a contact at the previous step.
constexpr int kLevelSetSlotState = 4;  // = kSlotState (slots.h)

/// Kernel state per slot row after the slot state, for the pair's node lists (NODE LISTS above):
/// rows 0-1 hold the list of the first body's nodes in the second, rows 2-3 the other way; per
/// direction a header of 16 doubles (the map and centre it was made at, its length), 47 doubles
/// of node indices, three 16-bit indices per double held as an exact integer (so that the state
/// stays finite numbers), and one double for the margin level l and the list's age a (l + 8 a).
constexpr int kLevelSetListState = 32;
constexpr int kLevelSetListNodes = 3 * (2 * kLevelSetListState - 16 - 1);

/// A candidate's node-list state: per slot row, kLevelSetListState doubles (zero: no list yet).
struct LevelSetLists {
  double* row[kLevelSetSlots] = {nullptr, nullptr, nullptr, nullptr};
};

/// The contacts of one candidate: n patches, deepest first.
struct LevelSetContacts {
  int n = 0;
  ContactGeom c[kLevelSetSlots];
};

/// A level-set body in the world: pose and the world -> grid map x_grid = G x + t.
struct PosedLevelSet {
  const LevelSetGeometry* g = nullptr;
  Vec3 x = Vec3::Zero();        ///< centre of mass (body origin), world
  Mat3 R = Mat3::Identity();    ///< body -> world
  Mat3 G = Mat3::Identity();    ///< world -> grid rotation (rot R^T)
  Vec3 t = Vec3::Zero();        ///< world -> grid offset
  /// phi at a world point; gradient returned in the world frame.
  LevelSetSample sample(const Vec3& p) const {
    LevelSetSample s = g->grid.sample(G * p + t);
    s.grad = G.transpose() * s.grad;
    return s;
  }
};

PosedLevelSet posed_levelset(const LevelSetGeometry& g, const Vec3& x, const Mat3& R);

struct LevelSetStats {
  std::uint64_t contacts = 0;         ///< candidates evaluated past the bounding-sphere test
  std::uint64_t node_samples = 0;     ///< grid samples at nodes
  std::uint64_t band_limited = 0;     ///< samples whose cell left the stored band
  std::uint64_t sphere_fallbacks = 0; ///< sphere centre outside the band: nodes used instead
  std::uint64_t patch_merges = 0;     ///< patches beyond kLevelSetSlots merged into a kept one
  std::uint64_t list_builds = 0;      ///< node lists made (NODE LISTS), both directions counted
  LevelSetStats& operator+=(const LevelSetStats& o) {
    contacts += o.contacts;
    node_samples += o.node_samples;
    band_limited += o.band_limited;
    sphere_fallbacks += o.sphere_fallbacks;
    patch_merges += o.patch_merges;
    list_builds += o.list_builds;
    return *this;
  }
};

/// The patch radius rho of two bodies with curvature radii ra, rb: how far a patch's contact
/// point may move between steps and keep its slot (levelset_pairs.cpp).
inline double levelset_patch_radius(double ra, double rb) { return 0.5 * std::min(ra, rb); }
/// The largest gap between penetrating nodes of one patch: 1.5 times the larger node spacing.
inline double levelset_link_gap(const LevelSetGeometry& a, const LevelSetGeometry& b) {
  return 1.5 * std::max(a.node_spacing, b.node_spacing);
}

/// Level set A against level set B (n from B to A). True and out filled (out.n >= 1 patches)
/// when any node penetrates. With `lists` (the candidate's state, kept from step to step) the
/// node lists are used and kept; the result is the same bit for bit.
bool levelset_levelset(const PosedLevelSet& A, const PosedLevelSet& B, LevelSetContacts& out,
                       LevelSetStats& st, const LevelSetLists* lists = nullptr);
/// Sphere (c, r) as A against level set B (one patch from the centre; the node fallback groups).
bool sphere_levelset(const Vec3& c, double r, const PosedLevelSet& B, LevelSetContacts& out,
                     LevelSetStats& st);
/// Level set A against a wall (n from the wall to A).
bool levelset_wall(const PosedLevelSet& A, const Wall& w, LevelSetContacts& out,
                   LevelSetStats& st);

}  // namespace ss::pairs

namespace ss {
/// Process-wide totals of the level-set kernels (reset by reset_levelset_counters).
pairs::LevelSetStats levelset_counters();
void reset_levelset_counters();
}  // namespace ss
