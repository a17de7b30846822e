// What each fuzz target does with one input, shared by the libFuzzer targets (fuzz/fuzz_*.cpp)
// and by the regression test that replays every finding (tests/io/fuzz_findings_test.cpp). The
// only exceptions a bad input may raise are the project's own (ConfigError, RuntimeError: a
// message for the user); anything else escapes, and libFuzzer reports it like a crash.
#pragma once

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/binary.h"
#include "io/results.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "shapes/mesh_io.h"

#include <omp.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

namespace ss::fuzz {

template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const ss::ConfigError&) {
  } catch (const ss::RuntimeError&) {
  }
}

/// A scratch file of this process, rewritten for each input.
inline std::string scratch(const std::string& name) {
  return "/tmp/ss_fuzz_" + std::to_string(getpid()) + "_" + name;
}

inline void write_bytes(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

/// The case reader and scene validation: TOML text -> resolved case (every table checked, the
/// sphere template built: the cheapest, so inputs run fast) -> for small scenes the trial's
/// world (custom scenes: walls, placed and generated bodies, their start checks).
inline void case_input(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > 64 * 1024) return;
  omp_set_num_threads(1);
  guarded([&] {
    ss::CaseOverrides o;
    o.case_text.assign(reinterpret_cast<const char*>(data), size);
    o.case_text_source = "fuzz input";
    o.shape = "sphere";
    const ss::CaseSetup c = ss::resolve_case(o);
    if (c.particles <= 200) ss::Trial t(c);
  });
}

/// The mesh readers: the first byte picks the format (OBJ, OFF, STL) and whether a closed
/// surface is required; the rest is the file.
inline void mesh_input(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 256 * 1024) return;
  static const char* const ext[3] = {"obj", "off", "stl"};
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  guarded([&] {
    ss::MeshNeeds needs;
    needs.closed = (data[0] & 4) != 0;
    const ss::Mesh m = ss::parse_mesh(bytes, "fuzz input", ext[data[0] % 3], needs);
    (void)m.signed_volume();
  });
}

/// The checkpoint reader behind its checksum: an input whose first byte is even is stamped as a
/// valid checkpoint (tag, length, FNV-1a) of a small fixed case, so that the check of every field
/// is what is explored; an odd first byte takes the rest raw (the gate).
inline void checkpoint_input(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > (1 << 20)) return;
  omp_set_num_threads(1);
  static const ss::CaseSetup c = [] {
    ss::CaseOverrides o;
    o.device = "II";
    o.particles = 30;
    o.seed = 1;
    return ss::resolve_case(o);
  }();
  const std::string path = scratch("checkpoint");
  if (data[0] & 1) {
    write_bytes(path, data + 1, size - 1);
  } else {
    const std::string payload(reinterpret_cast<const char*>(data + 1), size - 1);
    std::string file(ss::io::kCheckpointTag, 8);
    const std::uint64_t n = payload.size(), h = ss::fnv1a64(payload.data(), payload.size());
    file.append(reinterpret_cast<const char*>(&n), 8);
    file += payload;
    file.append(reinterpret_cast<const char*>(&h), 8);
    write_bytes(path, reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  }
  guarded([&] {
    ss::Trial t(c);
    t.resume(path);
  });
}

/// The result reader: bytes as a result file, read as `shapestudy report` reads it (the
/// checksum gate, then the layout checks of the sphere export).
inline void result_input(const std::uint8_t* data, std::size_t size) {
  if (size > (4 << 20)) return;
  const std::string in = scratch("result.h5"), out = scratch("spheres.csv");
  write_bytes(in, data, size);
  guarded([&] { ss::io::export_spheres_csv(in, out); });
}

}  // namespace ss::fuzz
