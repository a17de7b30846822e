#pragma once
namespace ss {
/// Code version: project version and git description at configure time.
const char* code_version();
}  // namespace ss
