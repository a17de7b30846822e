// Versions of the third-party libraries this build links, for `info` and result files.
#pragma once
#include <string>
namespace ss {
std::string library_versions();
}  // namespace ss
