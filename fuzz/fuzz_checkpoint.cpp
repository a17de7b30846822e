// The checkpoint reader behind its checksum: each input is stamped as a valid checkpoint
// (tag, length, FNV-1a) of a small fixed case and resumed, so the validation of every field is
// what the fuzzer explores. An input whose first byte is odd is taken raw instead (the gate).
#include "fuzz_common.h"
#include "core/atomic_file.h"
#include "io/binary.h"
#include "scene/case.h"
#include "scene/runner.h"

#include <cstring>
#include <omp.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 << 20) return 0;
  omp_set_num_threads(1);
  static const ss::CaseSetup c = [] {
    ss::CaseOverrides o;
    o.device = "II";
    o.particles = 30;
    o.seed = 1;
    return ss::resolve_case(o);
  }();
  const std::string path = ss::fuzz::scratch("checkpoint");
  if (data[0] & 1) {
    ss::fuzz::write_bytes(path, data + 1, size - 1);
  } else {
    const std::string payload(reinterpret_cast<const char*>(data + 1), size - 1);
    std::string file(ss::io::kCheckpointTag, 8);
    const std::uint64_t n = payload.size(), h = ss::fnv1a64(payload.data(), payload.size());
    file.append(reinterpret_cast<const char*>(&n), 8);
    file += payload;
    file.append(reinterpret_cast<const char*>(&h), 8);
    ss::fuzz::write_bytes(path, reinterpret_cast<const std::uint8_t*>(file.data()), file.size());
  }
  return ss::fuzz::guarded([&] {
    ss::Trial t(c);
    t.resume(path);
  });
}
