// Shared by the fuzz targets: the only exceptions a bad input may raise are the project's own
// (ConfigError, RuntimeError: a message for the user); anything else escapes and libFuzzer
// reports it as a finding, like a crash or a sanitizer error.
#pragma once

#include "core/error.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace ss::fuzz {

template <class F>
int guarded(F&& f) {
  try {
    f();
  } catch (const ss::ConfigError&) {
  } catch (const ss::RuntimeError&) {
  }
  return 0;
}

/// A scratch file of this process, rewritten for each input.
inline std::string scratch(const std::string& name) {
  return "/tmp/ss_fuzz_" + std::to_string(getpid()) + "_" + name;
}

inline void write_bytes(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace ss::fuzz
