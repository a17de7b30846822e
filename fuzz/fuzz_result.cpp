// The result reader: bytes as a result file, read as `shapestudy report` reads it (the checksum
// gate, then the layout checks of the sphere export).
#include "fuzz_common.h"
#include "io/results.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4 << 20) return 0;
  const std::string in = ss::fuzz::scratch("result.h5"), out = ss::fuzz::scratch("spheres.csv");
  ss::fuzz::write_bytes(in, data, size);
  return ss::fuzz::guarded([&] { ss::io::export_spheres_csv(in, out); });
}
