// The only door to OpenVDB (library ss_levelset_vdb, OpenVDB linked PRIVATE): builds the
// openvdb::FloatGrid of a level-set template and copies its narrow band into the flat dense array
// the kernels sample (levelset_geometry.h). Its headers (~12 s per translation unit for
// meshToVolume) stay in levelset_vdb.cpp.
#pragma once

#include "shapes/levelset/levelset_geometry.h"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ss {

struct VdbLevelSet {
  DenseLevelSet dense;                ///< the band copied to a dense box (grid frame)
  std::shared_ptr<const void> grid;   ///< the openvdb::FloatGrid
  std::size_t active_voxels = 0;
  std::size_t bytes = 0;              ///< FloatGrid::memUsage()
};

/// Grid of voxel size h from a signed distance function (grid frame), over the box [lo, hi]
/// grown by the bands: voxels with -band_in < phi < band_out are active (stored), the others take
/// the saturated value -+max(band_in, band_out) (openvdb::tools::signedFloodFill for the sign).
VdbLevelSet vdb_from_function(const std::function<double(const Vec3&)>& phi, const Vec3& lo,
                              const Vec3& hi, double h, double band_in, double band_out);

/// Grid of a closed triangle mesh (openvdb::tools::meshToSignedDistanceField), bands in metres.
VdbLevelSet vdb_from_mesh(const std::vector<Vec3>& vertices,
                          const std::vector<std::array<int, 3>>& triangles, double h,
                          double band_in, double band_out);

/// openvdb::tools::BoxSampler (trilinear, world space) on the grid at each point: the reference
/// for the dense copy and for the timing that chose it.
void vdb_sample(const void* grid, const std::vector<Vec3>& points, std::vector<double>& phi);

}  // namespace ss
