// Geometry of a level-set particle as the contact kernels see it: no OpenVDB header here.
//
// The signed distance phi (< 0 inside) lives in an openvdb::FloatGrid built once per template
// (levelset_vdb.h). For sampling, its narrow band is copied into a flat dense float array over the
// grid's bounding box (voxel centres x = origin + h (i, j, k)); voxels outside the band keep the
// grid's saturated value +-background. Trilinear interpolation of that array gives phi and the
// exact gradient of the interpolant. We measured both (tests/shapes/levelset_shape_test.cpp,
// LevelSetShape.DenseSamplingMatchesOpenVdbAndIsFaster): the dense copy gives the same values as
// openvdb::tools::BoxSampler and is several times faster, and it keeps OpenVDB's headers out of
// the hot kernels; for one template per scene its memory (a few MB) does not matter.
//
// Frames: the grid is in its own "grid frame" (the input frame of the geometry); the body frame
// is the principal frame, x_grid = rot x_body + off. Surface nodes are stored in the body frame,
// grouped in clusters (a bounding sphere each) so that a pair tests whole clusters first.
#pragma once

#include "shapes/shape.h"
#include "core/types.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace ss {

/// The element kind of this representation: level set on a grid with surface nodes (LevelSetGeometry).
inline constexpr ElemKind kElemLevelSet = 2;

struct LevelSetSample {
  double phi = 0;           ///< interpolated signed distance
  Vec3 grad = Vec3::Zero(); ///< gradient of the interpolant (grid frame)
  bool saturated = false;   ///< a corner of the cell lies outside the stored band
};

struct DenseLevelSet {
  Vec3 origin = Vec3::Zero();  ///< centre of voxel (0, 0, 0), grid frame
  double h = 0;                ///< voxel size
  double inv_h = 0;            ///< 1 / h
  int nx = 0, ny = 0, nz = 0;
  float background = 0;        ///< saturated |phi| outside the band (= band half width)
  std::vector<float> phi;      ///< x fastest: index i + nx (j + ny k)
  /// Per cell (i, j, k) of the sampling box, one bit: some corner < 0. Index
  /// i + (nx - 1) (j + (ny - 1) k) (finish_cells; empty: not made). A bit per cell keeps the test
  /// in the first-level cache.
  std::vector<std::uint64_t> cell_negative;
  /// A Lipschitz constant of the trilinear interpolant inside the sampling box (finish_cells;
  /// negative: not known): sqrt(3) times the largest difference of two neighbouring samples over
  /// h. In a cell each component of the gradient is a convex combination of four differences
  /// along its axis, and the interpolant is continuous from cell to cell, so
  /// |phi(y) - phi(x)| <= lipschitz |y - x| for x and y in the box (the node lists'
  /// tightening, levelset_contact.h).
  double lipschitz = -1;

  /// Fills cell_negative and lipschitz from phi.
  void finish_cells() {
    double dmax = 0;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const double v = at(i, j, k);
          if (i + 1 < nx) dmax = std::max(dmax, std::abs(static_cast<double>(at(i + 1, j, k)) - v));
          if (j + 1 < ny) dmax = std::max(dmax, std::abs(static_cast<double>(at(i, j + 1, k)) - v));
          if (k + 1 < nz) dmax = std::max(dmax, std::abs(static_cast<double>(at(i, j, k + 1)) - v));
        }
    lipschitz = std::sqrt(3.0) * dmax * inv_h * (1 + 1e-12);
    const std::size_t n = static_cast<std::size_t>(std::max(nx - 1, 0)) * static_cast<std::size_t>(std::max(ny - 1, 0)) *
                          static_cast<std::size_t>(std::max(nz - 1, 0));
    cell_negative.assign((n + 63) / 64, 0);
    std::size_t c = 0;
    for (int k = 0; k + 1 < nz; ++k)
      for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i, ++c) {
          bool neg = false;
          for (int q = 0; q < 8; ++q) neg = neg || at(i + (q & 1), j + ((q >> 1) & 1), k + ((q >> 2) & 1)) < 0;
          if (neg) cell_negative[c >> 6] |= std::uint64_t{1} << (c & 63);
        }
  }

  /// False when sample(x).phi cannot be negative: x outside the sampling box (the sample is
  /// +background) or every corner of its cell >= 0 (the interpolant, a convex combination of
  /// the corners, is then >= 0 also in floating point). One bit instead of eight loads.
  bool maybe_negative(const Vec3& x) const {
    if (cell_negative.empty()) return true;
    const double u = (x.x() - origin.x()) * inv_h, v = (x.y() - origin.y()) * inv_h,
                 w = (x.z() - origin.z()) * inv_h;
    if (!(u >= 0 && v >= 0 && w >= 0 && u < nx - 1 && v < ny - 1 && w < nz - 1)) return false;
    return cell_bit(static_cast<int>(u), static_cast<int>(v), static_cast<int>(w));
  }
  /// True when x lies in the sampling box (where sample interpolates, and lipschitz holds).
  bool in_box(const Vec3& x) const {
    const double u = (x.x() - origin.x()) * inv_h, v = (x.y() - origin.y()) * inv_h,
                 w = (x.z() - origin.z()) * inv_h;
    return u >= 0 && v >= 0 && w >= 0 && u < nx - 1 && v < ny - 1 && w < nz - 1;
  }
  /// The bit of cell (i, j, k) (inside the sampling box).
  bool cell_bit(int i, int j, int k) const {
    const std::size_t c = static_cast<std::size_t>(i) +
                          static_cast<std::size_t>(nx - 1) *
                              (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny - 1) * static_cast<std::size_t>(k));
    return (cell_negative[c >> 6] >> (c & 63)) & 1;
  }
  /// False when no point within `r` of x can have a negative sample: every cell that the box
  /// [x - r, x + r] meets has no negative corner or lies outside the sampling box.
  bool maybe_negative_near(const Vec3& x, double r) const {
    if (cell_negative.empty()) return true;
    const double cu[3] = {(x.x() - origin.x()) * inv_h, (x.y() - origin.y()) * inv_h, (x.z() - origin.z()) * inv_h};
    const int n[3] = {nx - 1, ny - 1, nz - 1};
    int lo[3], hi[3];
    const double rc = r * inv_h;
    for (int a = 0; a < 3; ++a) {
      // floor of both ends, clamped to the cells of the box (cells beyond it are never negative)
      const double l = std::floor(cu[a] - rc), u = std::floor(cu[a] + rc);
      if (!(u >= 0 && l <= n[a] - 1)) return false;
      lo[a] = static_cast<int>(std::max(l, 0.0));
      hi[a] = static_cast<int>(std::min(u, n[a] - 1.0));
    }
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int i = lo[0]; i <= hi[0]; ++i)
          if (cell_bit(i, j, k)) return true;
    return false;
  }
  float at(int i, int j, int k) const {
    return phi[static_cast<std::size_t>(i) +
               static_cast<std::size_t>(nx) * (static_cast<std::size_t>(j) +
                                                static_cast<std::size_t>(ny) * static_cast<std::size_t>(k))];
  }

  /// Trilinear phi (and, when `want_grad`, or when `grad_if_inside` and phi < 0, the gradient of
  /// the interpolant) at x, grid frame. Outside the box: +background, saturated.
  LevelSetSample sample(const Vec3& x, bool want_grad = true, bool grad_if_inside = false) const {
    LevelSetSample s;
    const double u = (x.x() - origin.x()) * inv_h, v = (x.y() - origin.y()) * inv_h,
                 w = (x.z() - origin.z()) * inv_h;
    if (!(u >= 0 && v >= 0 && w >= 0 && u < nx - 1 && v < ny - 1 && w < nz - 1)) {
      s.phi = background;
      s.saturated = true;
      return s;
    }
    const int i = static_cast<int>(u), j = static_cast<int>(v), k = static_cast<int>(w);
    const double tx = u - i, ty = v - j, tz = w - k;
    const std::size_t sy = static_cast<std::size_t>(nx),
                      sz = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
    const float* p = phi.data() + static_cast<std::size_t>(i) + sy * static_cast<std::size_t>(j) +
                     sz * static_cast<std::size_t>(k);
    const double c000 = p[0], c100 = p[1], c010 = p[sy], c110 = p[sy + 1];
    const double c001 = p[sz], c101 = p[sz + 1], c011 = p[sz + sy], c111 = p[sz + sy + 1];
    const double lim = 0.9999 * background;
    const double m = std::max({std::abs(c000), std::abs(c100), std::abs(c010), std::abs(c110),
                               std::abs(c001), std::abs(c101), std::abs(c011), std::abs(c111)});
    s.saturated = m >= lim;
    // Along x first, then y, then z.
    const double c00 = c000 + tx * (c100 - c000), c10 = c010 + tx * (c110 - c010);
    const double c01 = c001 + tx * (c101 - c001), c11 = c011 + tx * (c111 - c011);
    const double c0 = c00 + ty * (c10 - c00), c1 = c01 + ty * (c11 - c01);
    s.phi = c0 + tz * (c1 - c0);
    if (want_grad || (grad_if_inside && s.phi < 0)) {
      const double dx00 = c100 - c000, dx10 = c110 - c010, dx01 = c101 - c001, dx11 = c111 - c011;
      const double dx0 = dx00 + ty * (dx10 - dx00), dx1 = dx01 + ty * (dx11 - dx01);
      const double gx = dx0 + tz * (dx1 - dx0);
      const double gy = (c10 - c00) + tz * ((c11 - c01) - (c10 - c00));
      const double gz = c1 - c0;
      s.grad = Vec3(gx, gy, gz) * inv_h;
    }
    return s;
  }
  std::size_t bytes() const { return phi.size() * sizeof(float); }
};

/// A lower bound of the distance from a point (grid frame) to the region where the interpolated phi
/// can be negative: the union S of the dense cells with a negative corner (trilinear
/// interpolation is negative only there). Stored at the nodes p of a coarse lattice around the
/// body as D(p) = dist(p, S) rounded down (0 inside S); since a distance to a set is
/// 1-Lipschitz, dist(x, S) >= D(p) - |x - p| for the nearest node p, also beyond the stored band
/// and beyond the lattice. A node cluster whose sphere (c, rho) has lower(c) > rho holds no node
/// with phi < 0: the contact kernels skip it without changing any result.
struct DistanceBound {
  Vec3 origin = Vec3::Zero();  ///< lattice node (0, 0, 0), grid frame
  double s = 0, inv_s = 0;     ///< lattice spacing
  int nx = 0, ny = 0, nz = 0;
  double unit = 0;                 ///< D(p) >= D[p] unit (rounded down to a byte: 64 KB in all)
  std::vector<std::uint8_t> D;     ///< x fastest
  double lower(const Vec3& x) const {
    if (D.empty()) return -1e300;
    // The nearest lattice node (any node gives a valid bound; clamped to the lattice).
    const Vec3 u = (x - origin) * inv_s;
    const int i = static_cast<int>(std::clamp(u.x(), 0.0, nx - 1.0) + 0.5);
    const int j = static_cast<int>(std::clamp(u.y(), 0.0, ny - 1.0) + 0.5);
    const int k = static_cast<int>(std::clamp(u.z(), 0.0, nz - 1.0) + 0.5);
    const Vec3 p = origin + s * Vec3(i, j, k);
    return unit * D[static_cast<std::size_t>(i) +
                                 static_cast<std::size_t>(nx) *
                                     (static_cast<std::size_t>(j) +
                                      static_cast<std::size_t>(ny) * static_cast<std::size_t>(k))] -
           (x - p).norm();
  }
};

/// The bound of `grid` on a lattice of spacing s covering the cube of half-width `half` about
/// `centre` (grid frame); distances beyond `cap` are stored as cap.
DistanceBound make_distance_bound(const DenseLevelSet& grid, const Vec3& centre, double half, double s,
                                  double cap);

/// A group of surface nodes [begin, end) with a bounding sphere (body frame).
struct NodeCluster {
  Vec3 centre = Vec3::Zero();
  double radius = 0;
  std::uint32_t begin = 0, end = 0;
};

struct LevelSetGeometry {
  DenseLevelSet grid;
  Mat3 rot = Mat3::Identity();  ///< x_grid = rot x_body + off
  Vec3 off = Vec3::Zero();
  std::vector<Vec3> nodes;       ///< surface nodes, body frame, ordered by cluster
  std::vector<NodeCluster> clusters;
  DistanceBound bound;           ///< culls clusters far from the body (grid frame)
  /// The clusters' centres and radii and the nodes again, one array per coordinate (body frame),
  /// for the kernels' branch-free bounding-sphere loops (finish_arrays).
  std::vector<double> cl_x, cl_y, cl_z, cl_r, nd_x, nd_y, nd_z;
  std::vector<std::uint32_t> node_cluster;  ///< the cluster of each node
  void finish_arrays() {
    cl_x.clear(); cl_y.clear(); cl_z.clear(); cl_r.clear(); nd_x.clear(); nd_y.clear(); nd_z.clear();
    node_cluster.assign(nodes.size(), 0);
    for (std::size_t ci = 0; ci < clusters.size(); ++ci)
      for (std::uint32_t i = clusters[ci].begin; i < clusters[ci].end; ++i)
        node_cluster[i] = static_cast<std::uint32_t>(ci);
    for (const NodeCluster& c : clusters) {
      cl_x.push_back(c.centre.x()); cl_y.push_back(c.centre.y()); cl_z.push_back(c.centre.z());
      cl_r.push_back(c.radius);
    }
    for (const Vec3& p : nodes) {
      nd_x.push_back(p.x()); nd_y.push_back(p.y()); nd_z.push_back(p.z());
    }
  }
  double bound_radius = 0;       ///< encloses the body and its nodes about the centre of mass
  double curvature_radius = 0;   ///< R* used by the contact law for this particle
  double node_spacing = 0;       ///< mean distance from a node to its nearest neighbour
  double band_inside = 0;        ///< depth below the surface up to which phi is stored, m
  double band_outside = 0;       ///< distance above the surface up to which phi is stored, m
  // Bookkeeping for `shapestudy info`.
  std::size_t vdb_active_voxels = 0;
  std::size_t vdb_bytes = 0;     ///< memory of the openvdb::FloatGrid (memUsage)
  std::shared_ptr<const void> vdb_grid;  ///< the openvdb::FloatGrid (opaque here)

  /// phi and gradient at a body-frame point; the gradient is returned in the body frame.
  LevelSetSample sample_body(const Vec3& xb) const {
    LevelSetSample s = grid.sample(rot * xb + off);
    s.grad = rot.transpose() * s.grad;
    return s;
  }
};

}  // namespace ss
