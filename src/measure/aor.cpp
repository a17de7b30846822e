// Angle of repose measures of Device I (Eq. 1) and Device II (Eq. 2). See aor.h for the choices.
#include "measure/aor.h"

#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ss::measure {

namespace {

/// Throws std::invalid_argument naming `field` unless `v` is finite.
void require_finite(double v, const char* field) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("AOR: geometry field '") + field +
                                "' is not finite: " + std::to_string(v));
  }
}

/// Checks `centres` / `body_of` (equal sizes, finite centres, body indices >= 0) and returns
/// the number of body slots needed (largest index + 1; 0 for empty input).
std::size_t validate_points(const std::vector<Vec3>& centres, const std::vector<int>& body_of) {
  if (centres.size() != body_of.size()) {
    throw std::invalid_argument("AOR: 'body_of' has " + std::to_string(body_of.size()) +
                                " entries but 'centres' has " + std::to_string(centres.size()) +
                                "; they must be equal");
  }
  int max_body = -1;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    if (!centres[k].allFinite()) {
      throw std::invalid_argument("AOR: 'centres[" + std::to_string(k) + "]' is not finite");
    }
    if (body_of[k] < 0) {
      throw std::invalid_argument("AOR: 'body_of[" + std::to_string(k) +
                                  "]' is negative: " + std::to_string(body_of[k]));
    }
    if (body_of[k] > max_body) max_body = body_of[k];
  }
  return max_body < 0 ? 0 : static_cast<std::size_t>(max_body) + 1;
}

/// Mean of each body's centres into `centroid` (sized n_bodies); `count` gets the number of
/// centres per body (0 for unused indices).
void body_centroids(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
                    std::size_t n_bodies, std::vector<Vec3>& centroid, std::vector<int>& count) {
  centroid.assign(n_bodies, Vec3::Zero());
  count.assign(n_bodies, 0);
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const auto b = static_cast<std::size_t>(body_of[k]);
    centroid[b] += centres[k];
    ++count[b];
  }
  for (std::size_t b = 0; b < n_bodies; ++b) {
    if (count[b] > 0) centroid[b] /= static_cast<double>(count[b]);
  }
}

/// Fills apex fields of `r` with the highest centre whose body is flagged in `counted`
/// (first in input order on a tie). Returns false if no centre qualifies.
bool find_apex(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
               const std::vector<char>& counted, AorResult& r) {
  double best_z = -std::numeric_limits<double>::infinity();
  std::size_t best = centres.size();
  for (std::size_t k = 0; k < centres.size(); ++k) {
    if (!counted[static_cast<std::size_t>(body_of[k])]) continue;
    if (best == centres.size() || centres[k].z() > best_z) {
      best_z = centres[k].z();
      best = k;
    }
  }
  if (best == centres.size()) return false;
  r.apex = centres[best];
  r.apex_index = static_cast<int>(best);
  r.apex_body = body_of[best];
  return true;
}

/// body_of = identity for n points.
std::vector<int> identity_body_of(std::size_t n) {
  std::vector<int> ids(n);
  std::iota(ids.begin(), ids.end(), 0);
  return ids;
}

}  // namespace

Vec3 device_II_rim_point(const DeviceIIGeometry& g, int i) {
  const double a = deg2rad(static_cast<double>(i));
  return Vec3(g.axis_x + g.radius * std::cos(a), g.axis_y + g.radius * std::sin(a), g.plate_z);
}

AorResult aor_device_I(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
                       const DeviceIGeometry& g) {
  require_finite(g.x_back, "x_back");
  require_finite(g.x_front, "x_front");
  require_finite(g.y_min, "y_min");
  require_finite(g.y_max, "y_max");
  require_finite(g.floor_z, "floor_z");
  if (!(g.x_front > g.x_back)) {
    throw std::invalid_argument("AOR Device I: 'x_front' (" + std::to_string(g.x_front) +
                                ") must be greater than 'x_back' (" + std::to_string(g.x_back) +
                                ")");
  }
  if (!(g.y_max > g.y_min)) {
    throw std::invalid_argument("AOR Device I: 'y_max' (" + std::to_string(g.y_max) +
                                ") must be greater than 'y_min' (" + std::to_string(g.y_min) + ")");
  }
  const std::size_t n_bodies = validate_points(centres, body_of);

  std::vector<Vec3> centroid;
  std::vector<int> count;
  body_centroids(centres, body_of, n_bodies, centroid, count);

  AorResult r;
  std::vector<char> in_box(n_bodies, 0);
  for (std::size_t b = 0; b < n_bodies; ++b) {
    if (count[b] == 0) continue;
    const Vec3& c = centroid[b];
    if (c.x() >= g.x_back && c.x() <= g.x_front && c.y() >= g.y_min && c.y() <= g.y_max) {
      in_box[b] = 1;
      ++r.bodies_counted;
    }
  }
  if (!find_apex(centres, body_of, in_box, r)) {
    throw std::runtime_error(
        "AOR Device I: no particle left in the box (no particle centroid within x_back <= x <= "
        "x_front, y_min <= y <= y_max); got " +
        std::to_string(centres.size()) + " centres");
  }

  r.z_apex_height = r.apex.z() - g.floor_z;
  r.horizontal_distance = g.x_front - r.apex.x();
  r.theta_deg = r.horizontal_distance > 0.0
                    ? rad2deg(std::atan(r.z_apex_height / r.horizontal_distance))
                    : 90.0;  // apex at or past the toe: vertical face
  return r;
}

AorResult aor_device_I(const std::vector<Vec3>& body_centres, const DeviceIGeometry& g) {
  return aor_device_I(body_centres, identity_body_of(body_centres.size()), g);
}

AorResult aor_device_II(const std::vector<Vec3>& centres, const std::vector<int>& body_of,
                        const DeviceIIGeometry& g) {
  require_finite(g.axis_x, "axis_x");
  require_finite(g.axis_y, "axis_y");
  require_finite(g.radius, "radius");
  require_finite(g.plate_z, "plate_z");
  if (!(g.radius > 0.0)) {
    throw std::invalid_argument("AOR Device II: 'radius' must be > 0, got " +
                                std::to_string(g.radius));
  }
  const std::size_t n_bodies = validate_points(centres, body_of);

  std::vector<Vec3> centroid;
  std::vector<int> count;
  body_centroids(centres, body_of, n_bodies, centroid, count);

  AorResult r;
  const double r2 = g.radius * g.radius;
  std::vector<char> on_plate(n_bodies, 0);
  for (std::size_t b = 0; b < n_bodies; ++b) {
    if (count[b] == 0) continue;
    const double dx = centroid[b].x() - g.axis_x;
    const double dy = centroid[b].y() - g.axis_y;
    if (dx * dx + dy * dy <= r2) {
      on_plate[b] = 1;
      ++r.bodies_counted;
    }
  }
  if (!find_apex(centres, body_of, on_plate, r)) {
    throw std::runtime_error(
        "AOR Device II: no particle on the bottom plate (no particle centroid within 'radius' "
        "of the axis); got " +
        std::to_string(centres.size()) + " centres");
  }

  r.z_apex_height = r.apex.z() - g.plate_z;
  r.horizontal_distance = std::hypot(r.apex.x() - g.axis_x, r.apex.y() - g.axis_y);

  r.theta_i_deg.resize(kDeviceIIRimPoints);
  double th_max = -std::numeric_limits<double>::infinity();
  double th_min = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDeviceIIRimPoints; ++i) {
    const Vec3 p = device_II_rim_point(g, i);
    const double d = std::hypot(r.apex.x() - p.x(), r.apex.y() - p.y());
    // atan2 equals atan(h / d) for d > 0 and stays defined (+-90 deg) for d == 0.
    const double th = rad2deg(std::atan2(r.z_apex_height, d));
    r.theta_i_deg[static_cast<std::size_t>(i)] = th;
    if (th > th_max) th_max = th;
    if (th < th_min) th_min = th;
  }
  r.theta_deg = 0.5 * (th_max + th_min);
  return r;
}

AorResult aor_device_II(const std::vector<Vec3>& body_centres, const DeviceIIGeometry& g) {
  return aor_device_II(body_centres, identity_body_of(body_centres.size()), g);
}

}  // namespace ss::measure
