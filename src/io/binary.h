// Minimal binary serialisation for checkpoints: little-endian PODs and vectors, each vector with
// its length. A checkpoint is written to a temporary name and renamed, like every output.
#pragma once

#include "core/error.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

namespace ss::io {

class BinWriter {
 public:
  explicit BinWriter(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp"),
                                         out_(tmp_, std::ios::binary | std::ios::trunc) {
    if (!out_) throw RuntimeError("cannot write checkpoint " + tmp_);
  }
  template <class T>
  void pod(const T& v) {
    // PODs and Eigen fixed-size vectors (plain arrays of doubles)
    out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty()) out_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  /// Symmetric names for transfer functions written once for writing and reading.
  template <class T>
  void io(const T& v) { pod(v); }
  template <class T>
  void io(const std::vector<T>& v) { vec(v); }
  void io(const std::string& s) { str(s); }

  /// Flushes and renames the temporary file to the final name.
  void commit() {
    out_.flush();
    if (!out_) throw RuntimeError("error while writing checkpoint " + tmp_);
    out_.close();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
      throw RuntimeError("cannot rename " + tmp_ + " to " + path_);
  }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
};

class BinReader {
 public:
  explicit BinReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw RuntimeError("cannot open checkpoint " + path);
  }
  template <class T>
  T pod() {
    T v{};
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in_) throw RuntimeError("checkpoint " + path_ + " is truncated or corrupt");
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (1ULL << 34)) throw RuntimeError("checkpoint " + path_ + " is corrupt");
    std::vector<T> v(n);
    if (n) in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in_) throw RuntimeError("checkpoint " + path_ + " is truncated or corrupt");
    return v;
  }
  template <class T>
  void io(T& v) { v = pod<T>(); }
  template <class T>
  void io(std::vector<T>& v) { v = vec<T>(); }
  void io(std::string& s) { s = str(); }

  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > (1ULL << 30)) throw RuntimeError("checkpoint " + path_ + " is corrupt");
    std::string s(n, '\0');
    in_.read(s.data(), static_cast<std::streamsize>(n));
    if (!in_) throw RuntimeError("checkpoint " + path_ + " is truncated or corrupt");
    return s;
  }

 private:
  std::string path_;
  std::ifstream in_;
};

}  // namespace ss::io
