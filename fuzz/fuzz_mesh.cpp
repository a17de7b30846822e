// The mesh readers: the first byte picks the format (OBJ, OFF, STL) and whether a closed
// surface is required; the rest is the file.
#include "fuzz_common.h"
#include "shapes/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 256 * 1024) return 0;
  static const char* const ext[3] = {"obj", "off", "stl"};
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  return ss::fuzz::guarded([&] {
    ss::MeshNeeds needs;
    needs.closed = (data[0] & 4) != 0;
    const ss::Mesh m = ss::parse_mesh(bytes, "fuzz input", ext[data[0] % 3], needs);
    (void)m.signed_volume();
  });
}
