#include "shapes/levelset/levelset_vdb.h"

#include "core/error.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace ss {

namespace {

void init_once() {
  static std::once_flag f;
  std::call_once(f, [] { openvdb::initialize(); });
}

/// Dense copy of the grid over the index box [lo, hi]; inactive voxels get +-bg by their sign.
VdbLevelSet finish(openvdb::FloatGrid::Ptr grid, const openvdb::Coord& lo,
                   const openvdb::Coord& hi, double h, double bg) {
  VdbLevelSet out;
  DenseLevelSet& d = out.dense;
  d.h = h;
  d.inv_h = 1.0 / h;
  d.origin = Vec3(lo.x() * h, lo.y() * h, lo.z() * h);
  d.nx = hi.x() - lo.x() + 1;
  d.ny = hi.y() - lo.y() + 1;
  d.nz = hi.z() - lo.z() + 1;
  d.background = static_cast<float>(bg);
  d.phi.resize(static_cast<std::size_t>(d.nx) * static_cast<std::size_t>(d.ny) *
               static_cast<std::size_t>(d.nz));
  auto acc = grid->getConstAccessor();
  std::size_t n = 0;
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const openvdb::Coord c(i, j, k);
        const float v = acc.getValue(c);
        d.phi[n++] = acc.isValueOn(c) ? std::clamp(v, -d.background, d.background)
                                      : (v < 0 ? -d.background : d.background);
      }
  d.finish_cells();
  out.active_voxels = static_cast<std::size_t>(grid->activeVoxelCount());
  out.bytes = static_cast<std::size_t>(grid->memUsage());
  out.grid = std::shared_ptr<const void>(grid, grid.get());
  return out;
}

}  // namespace

VdbLevelSet vdb_from_function(const std::function<double(const Vec3&)>& phi, const Vec3& lo,
                              const Vec3& hi, double h, double band_in, double band_out) {
  init_once();
  if (!(h > 0) || !(band_in > 0) || !(band_out > 0))
    throw RuntimeError("level set: voxel size and bands must be positive");
  const double bg = std::max(band_in, band_out);
  auto grid = openvdb::FloatGrid::create(static_cast<float>(bg));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("phi");
  const double pad = band_out + 2 * h;
  const openvdb::Coord ilo(static_cast<int>(std::floor((lo.x() - pad) / h)),
                           static_cast<int>(std::floor((lo.y() - pad) / h)),
                           static_cast<int>(std::floor((lo.z() - pad) / h)));
  const openvdb::Coord ihi(static_cast<int>(std::ceil((hi.x() + pad) / h)),
                           static_cast<int>(std::ceil((hi.y() + pad) / h)),
                           static_cast<int>(std::ceil((hi.z() + pad) / h)));
  auto acc = grid->getAccessor();
  for (int k = ilo.z(); k <= ihi.z(); ++k)
    for (int j = ilo.y(); j <= ihi.y(); ++j)
      for (int i = ilo.x(); i <= ihi.x(); ++i) {
        const double v = phi(Vec3(i * h, j * h, k * h));
        if (v > -band_in && v < band_out) acc.setValue(openvdb::Coord(i, j, k), static_cast<float>(v));
      }
  openvdb::tools::signedFloodFill(grid->tree());
  return finish(grid, ilo, ihi, h, bg);
}

VdbLevelSet vdb_from_mesh(const std::vector<Vec3>& vertices,
                          const std::vector<std::array<int, 3>>& triangles, double h,
                          double band_in, double band_out) {
  init_once();
  if (vertices.empty() || triangles.empty()) throw RuntimeError("level set: empty mesh");
  std::vector<openvdb::Vec3s> pts;
  pts.reserve(vertices.size());
  for (const Vec3& v : vertices)
    pts.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
  std::vector<openvdb::Vec3I> tris;
  for (const auto& t : triangles) {
    for (int q : t)
      if (q < 0 || q >= static_cast<int>(vertices.size()))
        throw RuntimeError("level set: mesh face refers to vertex " + std::to_string(q));
    tris.emplace_back(static_cast<unsigned>(t[0]), static_cast<unsigned>(t[1]),
                      static_cast<unsigned>(t[2]));
  }
  const std::vector<openvdb::Vec4I> quads;
  auto xform = openvdb::math::Transform::createLinearTransform(h);
  auto grid = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
      *xform, pts, tris, quads, static_cast<float>(band_out / h), static_cast<float>(band_in / h));
  if (grid->activeVoxelCount() == 0) throw RuntimeError("level set: the mesh gave an empty grid");
  openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
  box.expand(2);
  return finish(grid, box.min(), box.max(), h, std::max(band_in, band_out));
}

void vdb_sample(const void* g, const std::vector<Vec3>& points, std::vector<double>& phi) {
  const auto& grid = *static_cast<const openvdb::FloatGrid*>(g);
  // The sampler keeps a reference to the accessor: the accessor must outlive it (a temporary
  // here was a stack-use-after-scope).
  const openvdb::FloatGrid::ConstAccessor acc = grid.getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> s(
      acc, grid.transform());
  phi.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    phi[i] = s.wsSample(openvdb::Vec3R(points[i].x(), points[i].y(), points[i].z()));
}

}  // namespace ss
