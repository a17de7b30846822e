// Every finding of the fuzzers (scripts/fuzz.sh) is kept in tests/data/fuzz/<target>/ and replayed
// here through the target's own code (fuzz/fuzz_inputs.h): it must end with the project's own
// error, never a crash, a sanitizer report (preset asan) or a foreign exception.
#include "../../fuzz/fuzz_inputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace ss {
namespace {

void replay(const std::string& target, void (*input)(const std::uint8_t*, std::size_t)) {
  const std::filesystem::path dir = std::filesystem::path(SS_SOURCE_DIR) / "tests/data/fuzz" / target;
  if (!std::filesystem::exists(dir)) return;
  for (const auto& f : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(f.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    SCOPED_TRACE(f.path().string());
    EXPECT_NO_THROW(input(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  }
}

TEST(FuzzFindings, Case) { replay("case", &fuzz::case_input); }
TEST(FuzzFindings, Mesh) { replay("mesh", &fuzz::mesh_input); }
TEST(FuzzFindings, Checkpoint) { replay("checkpoint", &fuzz::checkpoint_input); }
TEST(FuzzFindings, Result) { replay("result", &fuzz::result_input); }

}  // namespace
}  // namespace ss
