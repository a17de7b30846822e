// Minimal binary serialisation for checkpoints: little-endian PODs and vectors, each vector with
// its length, in a file with a checksum, written atomically like every output.
#pragma once

#include "core/atomic_file.h"
#include "core/error.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace ss::io {

/// Checkpoint files: an 8-byte tag "SSCKPT02", the payload length (u64), the payload, and the
/// payload's FNV-1a 64 checksum (u64). A file is written whole, atomically (write_file_atomic),
/// and verified whole before anything of it is read.
constexpr char kCheckpointTag[9] = "SSCKPT02";

class BinWriter {
 public:
  explicit BinWriter(std::string path) : path_(std::move(path)) {}
  template <class T>
  void pod(const T& v) {
    // PODs and Eigen fixed-size vectors (plain arrays of doubles)
    buf_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    buf_.append(s);
  }
  /// Symmetric names for transfer functions written once for writing and reading.
  template <class T>
  void io(const T& v) { pod(v); }
  void io(bool v) { pod<std::uint8_t>(v ? 1 : 0); }
  template <class T>
  void io(const std::vector<T>& v) { vec(v); }
  void io(const std::string& s) { str(s); }

  /// Writes the file (tag, length, payload, checksum) atomically.
  void commit() {
    std::string file(kCheckpointTag, 8);
    const std::uint64_t n = buf_.size(), h = fnv1a64(buf_.data(), buf_.size());
    file.append(reinterpret_cast<const char*>(&n), 8);
    file.append(buf_);
    file.append(reinterpret_cast<const char*>(&h), 8);
    write_file_atomic(path_, file);
  }

 private:
  std::string path_;
  std::string buf_;
};

class BinReader {
 public:
  /// Reads and verifies the whole file; a missing, truncated or altered file is refused here.
  explicit BinReader(const std::string& path) : path_(path) {
    std::string file = read_file(path, "checkpoint");
    if (file.size() < 24 || file.compare(0, 8, kCheckpointTag, 8) != 0)
      bad("is not a shapestudy checkpoint (no SSCKPT02 header)");
    std::uint64_t n = 0, h = 0;
    std::memcpy(&n, file.data() + 8, 8);
    if (n != file.size() - 24) bad("is truncated or has extra bytes (length mismatch)");
    std::memcpy(&h, file.data() + 16 + n, 8);
    if (h != fnv1a64(file.data() + 16, n)) bad("is corrupt (checksum mismatch)");
    data_ = file.substr(16, n);
  }
  template <class T>
  T pod() {
    T v{};
    take(reinterpret_cast<char*>(&v), sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (data_.size() - pos_) / sizeof(T)) bad("is inconsistent (a list longer than the file)");
    std::vector<T> v(n);
    if (n) take(reinterpret_cast<char*>(v.data()), n * sizeof(T));
    return v;
  }
  template <class T>
  void io(T& v) { v = pod<T>(); }
  /// A bool is one byte that must be 0 or 1 (another value is not a bool: undefined behaviour).
  void io(bool& v) {
    const auto b = pod<std::uint8_t>();
    if (b > 1) bad("is inconsistent (a flag that is neither 0 nor 1)");
    v = b != 0;
  }
  template <class T>
  void io(std::vector<T>& v) { v = vec<T>(); }
  void io(std::string& s) { s = str(); }

  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > data_.size() - pos_) bad("is inconsistent (a string longer than the file)");
    std::string s = data_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  /// True when every byte has been read.
  bool at_end() const { return pos_ == data_.size(); }
  /// Throws a RuntimeError naming the checkpoint.
  [[noreturn]] void bad(const std::string& why) const {
    throw RuntimeError("checkpoint '" + path_ + "' " + why);
  }

 private:
  void take(char* out, std::size_t n) {
    if (n > data_.size() - pos_) bad("is inconsistent (ends early)");
    std::memcpy(out, data_.data() + pos_, n);
    pos_ += n;
  }
  std::string path_;
  std::string data_;
  std::size_t pos_ = 0;
};

}  // namespace ss::io
