// Basic math types of shapestudy. Everything is SI (m, kg, s, N).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

namespace ss {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

constexpr double kPi = 3.14159265358979323846;

inline double deg2rad(double d) { return d * kPi / 180.0; }
inline double rad2deg(double r) { return r * 180.0 / kPi; }

}  // namespace ss

namespace ss {
/// Loops over fewer items than this run on one thread: forking threads for a few hundred
/// contacts costs more than it saves (used as `#pragma omp parallel for if(n > kOmpMinItems)`).
constexpr long kOmpMinItems = 2048;
}  // namespace ss
