// Angle of repose (AOR) measures of the TC105 round robin, as pure functions of final positions.
//
// Both devices take the "reference sphere" centres of every particle: for a clump, its member
// sphere centres in world coordinates (every tetrahedral 4-sphere particle carries 4), given as a
// flat list `centres` plus `body_of` (the index of the particle owning each centre). To measure
// from body centres only (one point per particle), pass the body centres as `centres` with
// `body_of` = identity, or call the two-argument overloads, which do exactly that.
//
// Choices made here (the paper leaves them open):
//  * Which particles count is decided per particle, by the centroid (plain mean) of its reference
//    centres; a particle then contributes all of its centres to the apex search, including any
//    that stick out past the boundary. Boundaries are inclusive.
//  * The apex is the single highest reference centre (max z) among the counted particles; on a
//    tie the one that comes first in `centres` wins.
//  * Body indices must be >= 0 and should be dense (0..n_bodies-1): the work arrays are sized by
//    the largest index. Indices that own no centre are simply unused.
#pragma once

#include <vector>

#include "core/types.h"

namespace ss::measure {

/// Number of rim points of Device II (one degree apart, i = 0..359, point 0 toward +x).
inline constexpr int kDeviceIIRimPoints = 360;

/// Outcome of one AOR measure.
struct AorResult {
  /// The angle of repose, in degrees (Device I: Eq. 1; Device II: Eq. 2, mean of max and min).
  double theta_deg = 0.0;
  /// World position of the apex (the highest counted reference centre).
  Vec3 apex = Vec3::Zero();
  /// Index of the particle that owns the apex (a value from `body_of`).
  int apex_body = -1;
  /// Index of the apex in `centres`.
  int apex_index = -1;
  /// Number of distinct particles that passed the in-box / on-plate test.
  int bodies_counted = 0;
  /// Device II only: theta_i in degrees for rim point i = 0..359; empty for Device I.
  std::vector<double> theta_i_deg;
  /// Apex height above the floor (Device I) or the bottom plate (Device II), Z in the paper.
  double z_apex_height = 0.0;
  /// Device I: L = x_front - apex.x, measured along the flow direction x (may be <= 0, see
  /// aor_device_I). Device II: horizontal distance from the apex to the cylinder axis.
  double horizontal_distance = 0.0;
};

/// Geometry of Device I, the plane strain box. Flow is toward +x.
struct DeviceIGeometry {
  /// x of the back wall.
  double x_back = 0.0;
  /// x of the front edge of the floor (the toe, where the front panel stood); must be > x_back.
  double x_front = 0.0;
  /// Lower bound of the box depth in y.
  double y_min = 0.0;
  /// Upper bound of the box depth in y; must be > y_min.
  double y_max = 0.0;
  /// z of the box floor.
  double floor_z = 0.0;
};

/// Geometry of Device II, the lifted cylinder on a bottom plate.
struct DeviceIIGeometry {
  /// x of the cylinder axis.
  double axis_x = 0.0;
  /// y of the cylinder axis.
  double axis_y = 0.0;
  /// Radius R of the bottom plate (where the cylinder wall ended); must be > 0.
  double radius = 0.0;
  /// z of the bottom plate surface.
  double plate_z = 0.0;
};

/// Rim point i of Device II: (axis_x + R cos(i deg), axis_y + R sin(i deg), plate_z).
/// Does not validate `g`; any integer i is accepted (the angle is simply i degrees).
Vec3 device_II_rim_point(const DeviceIIGeometry& g, int i);

/// Device I (Eq. 1): theta_I = atan(Z / L) in degrees, Z = apex.z - floor_z,
/// L = x_front - apex.x. A particle counts when its centroid lies in
/// x_back <= x <= x_front and y_min <= y <= y_max; particles that left the box (past the toe,
/// on the floor in front, or outside the depth) are ignored however high they are.
/// If L <= 0 (apex at or past the toe) the result is 90 degrees.
/// Throws std::invalid_argument (naming the field) on bad geometry, non-finite centres, size
/// mismatch or a negative body index; std::runtime_error if no particle is in the box.
AorResult aor_device_I(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
                       const DeviceIGeometry& g);

/// Device I from body centres only: one point per particle, i.e. body_of = identity.
AorResult aor_device_I(const std::vector<Vec3>& body_centres, const DeviceIGeometry& g);

/// Device II (Eq. 2): for the 360 rim points p_i (see device_II_rim_point),
/// theta_i = atan((apex.z - plate_z) / |xy(apex) - xy(p_i)|) in degrees and
/// theta_II = (max_i theta_i + min_i theta_i) / 2. A particle counts when its centroid is within
/// (<=) radius R of the axis in xy; particles that fell off the plate are ignored however high
/// they are. If the apex lies exactly above a rim point, that theta_i is +-90 degrees (atan2).
/// Throws std::invalid_argument (naming the field) on bad geometry, non-finite centres, size
/// mismatch or a negative body index; std::runtime_error if no particle is on the plate.
AorResult aor_device_II(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
                        const DeviceIIGeometry& g);

/// Device II from body centres only: one point per particle, i.e. body_of = identity.
AorResult aor_device_II(const std::vector<Vec3>& body_centres, const DeviceIIGeometry& g);

}  // namespace ss::measure
