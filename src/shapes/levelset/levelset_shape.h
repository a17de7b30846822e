// Level-set particle (Kawamoto et al. 2016; Duriez and Bonelli 2021): the signed distance to the
// surface on an OpenVDB grid in the body frame, one grid per template, plus surface nodes on its
// zero level set. Built from the union of spheres (TC105: the exact distance of the union
// outside, min_i |x - c_i| - r_i) or from a closed triangle mesh (OBJ / OFF / ASCII STL,
// openvdb::tools::meshToSignedDistanceField). Mass properties integrated from the grid.
#pragma once

#include <functional>

#include "core/config.h"
#include "shapes/levelset/levelset_geometry.h"
#include "shapes/shape.h"

#include <string>
#include <vector>

namespace ss {

struct LevelSetSpec {
  /// Union of spheres (used when mesh_path is empty), input ("grid") frame.
  std::vector<Vec3> centres;
  std::vector<double> radii;
  std::string mesh_path;   ///< closed triangle mesh instead of spheres
  double mesh_scale = 1;   ///< mesh units to metres
  double h = 0;            ///< voxel size, m
  double band_in = 0;      ///< stored depth below the surface, m (>= 3 h)
  double band_out = 0;     ///< stored distance above the surface, m (>= 3 h)
  int nodes = 2000;        ///< surface node count
  double max_overlap = 0;  ///< largest overlap expected: refused unless band_in >= it + sqrt(3) h
  double curvature_radius = 0;  ///< R* of the particle (0: smallest sphere / equivalent radius)
};

/// Grid-integrated mass properties with an error estimate.
struct LevelSetMass {
  SolidProperties solid;  ///< grid frame, inertia / density
  double rel_error = 0;   ///< |Q(h) - Q(2h)| / 3 relative, the larger of volume and inertia
};

/// Volume, centroid and inertia of {phi <= 0} from the dense samples: sum over voxels of
/// H_eps(-phi) (smoothed Heaviside of half width eps = 1.5 `stride` h) times h^3 and moments;
/// `stride` 2 uses every other voxel (spacing 2 h).
SolidProperties levelset_solid(const DenseLevelSet& g, int stride = 1);
/// Richardson extrapolation of levelset_solid at h and 2 h; error = the correction's size.
LevelSetMass levelset_mass(const DenseLevelSet& g);

/// Fibonacci-spiral directions from `centre` cast onto the zero level set of the interpolant
/// (outermost crossing, bisection); grid frame.
std::vector<Vec3> levelset_surface_nodes(const DenseLevelSet& g, const Vec3& centre, int n);

/// The template of `spec` with density rho; reference points given in the input frame.
ShapeTemplate levelset_template(const LevelSetSpec& spec, double rho, double iso_tol,
                                const std::vector<Vec3>& reference_points_input);

/// Builds the template from [shape.levelset] (and [particle]).
ShapeTemplate build_levelset(Config& cfg);
/// Reads and checks the same keys without building; returns the builder (registry.h).
std::function<ShapeTemplate()> prepare_levelset(Config& cfg);

/// One paragraph for `shapestudy info`: grid size, voxel, band, nodes, memory.
std::string describe_levelset(const ShapeTemplate& t);

}  // namespace ss
