#include "io/libversions.h"

#include <CGAL/version.h>
#include <Eigen/Core>
#include <fcl/config.h>
#include <openvdb/version.h>

#include <sstream>

namespace ss {

std::string library_versions() {
  std::ostringstream s;
  s << "Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "." << EIGEN_MINOR_VERSION
    << ", CGAL " << CGAL_VERSION_STR << ", FCL " << FCL_VERSION << ", OpenVDB "
    << OPENVDB_LIBRARY_VERSION_STRING;
  return s.str();
}

}  // namespace ss
