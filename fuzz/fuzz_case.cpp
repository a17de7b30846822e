// The case reader and scene validation: TOML text -> resolved case (every table checked, the
// sphere template built: the cheapest, so inputs run fast) -> for small scenes the trial's world
// (custom scenes: walls, placed and generated bodies, their start checks).
#include "fuzz_common.h"
#include "scene/case.h"
#include "scene/runner.h"

#include <omp.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  omp_set_num_threads(1);
  return ss::fuzz::guarded([&] {
    ss::CaseOverrides o;
    o.case_text.assign(reinterpret_cast<const char*>(data), size);
    o.case_text_source = "fuzz input";
    if (o.case_text.empty()) return;
    o.shape = "sphere";
    const ss::CaseSetup c = ss::resolve_case(o);
    if (c.particles <= 200) ss::Trial t(c);
  });
}
