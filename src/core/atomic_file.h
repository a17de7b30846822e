// Files written so that a crash, a kill or a full disk never leaves a half-written file under the
// final name: the bytes go to "<path>.tmp", which is flushed to the disk (fsync) and then renamed
// over <path>; the directory is synced too, so the rename survives a power loss. Every failure
// (no space, no permission, a directory in the way) is a RuntimeError naming the file and the
// reason, with the temporary file removed and any old file at <path> left as it was.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ss {

/// Writes `bytes` to `path` atomically (see above).
void write_file_atomic(const std::string& path, const std::string& bytes);

/// The whole file; RuntimeError (naming `what` and the path) if it cannot be read.
std::string read_file(const std::string& path, const std::string& what = "file");

/// FNV-1a 64-bit hash: the checksum of checkpoints and result files.
std::uint64_t fnv1a64(const char* data, std::size_t n);

/// Checks, before a run, that `path` can be written: not a directory, its folder exists (or can
/// be created) and takes a new file, and the file system has at least `bytes` free. `what` names
/// the output in messages ("result file", "checkpoint"). Throws ConfigError with `option`
/// ("--out") as its source.
void check_writable(const std::string& path, std::uintmax_t bytes, const std::string& option,
                    const std::string& what);

}  // namespace ss
