// libFuzzer target: see mesh_input in fuzz_inputs.h.
#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ss::fuzz::mesh_input(data, size);
  return 0;
}
