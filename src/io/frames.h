// Frames: the state of every body, element, touching contact and wall at a given time, for
// ParaView (XDMF beside the result file) and for any later analysis (docs/output.md, "Frames").
//
// During a run each frame is written to a file of its own in a folder beside the result (atomic,
// so a kill loses at most the frame being written, and a resumed run finds the earlier ones);
// the frames are copied into the result under /frames/NNNNN when the trial ends and the folder is
// removed.
#pragma once

#include "io/h5file.h"
#include "solver/world.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ss::io {

/// What the XDMF index needs of one frame.
struct FrameSummary {
  double time = 0;
  std::int64_t step = 0;
  double stage = 0;
  std::int64_t bodies = 0, elements = 0, contacts = 0, wall_vertices = 0, wall_triangles = 0;
  /// As doubles (for checkpoints) and back.
  std::vector<double> flat() const;
  static FrameSummary from_flat(const double* v);
  static constexpr std::size_t kFlatSize = 8;
};

/// Writes the frame of `w` (stage index `stage`) to `path` as its own HDF5 file, root "/":
///   attrs time, step, stage, representation
///   bodies/{position, quaternion (w,x,y,z), velocity, angular_velocity} (N x 3|4), alive,
///          template (N)
///   elements/{position (M x 3), radius, body, kind} of the live elements
///   contacts/{point, normal_force, tangential_force (C x 3), overlap, body_a, body_b (-1 - wall
///            index for a wall), line (2C x 3: centre of element a, then centre of element b or
///            the contact point on the wall)} of the touching contacts
///   walls/{vertices (V x 3), triangles (T x 3), wall (T)} every wall as triangles, at this time
/// `with_contacts` false leaves contacts out (smaller frames).
FrameSummary write_frame(const std::string& path, const World& w, int stage, bool with_contacts);

/// The XDMF 3 file that shows the frames of a result to ParaView as a time series: per frame a
/// spatial collection of the element spheres (points with radius, velocity, body), the contact
/// forces (lines, with the force magnitudes and overlap) and the walls (triangles). `h5_file` is
/// the result's file name as seen from the XDMF file's folder; `root` the trial's group ("/" or
/// "/trials/NNN").
void write_xdmf(const std::string& xdmf_path, const std::string& h5_file, const std::string& root,
                const std::vector<FrameSummary>& frames);

/// The XDMF file of the frames stored in a result under `root` (from their attributes and the
/// shapes of their datasets); nothing is written when the trial has no frames. Returns whether a
/// file was written.
bool write_xdmf_of_result(const std::string& result_path, const std::string& root,
                          const std::string& xdmf_path);

/// Triangles of a wall's surface (panels 2, disks and cylinders 64), appended to v and t.
void wall_triangles(const Wall& wall, std::vector<double>& v, std::vector<std::int64_t>& t);

}  // namespace ss::io
