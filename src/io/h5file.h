// Small HDF5 reader/writer for shapestudy results. Only this header is seen by the rest of the
// code; the HDF5 C API stays inside h5file.cpp. Object paths are HDF5 paths ("/a/b/c"); a
// missing leading '/' is allowed and means the same thing (everything is relative to the root).
// Every failure throws ss::RuntimeError naming the file, the object path and what failed.
// Not thread-safe: use one writer or reader from one thread at a time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ss::io {

/// Writes one HDF5 file atomically. The file is built in memory; commit() stamps a checksum of it
/// into its 512-byte user block ("SSRESULT1", FNV-1a 64 of every byte after the block) and
/// writes it with write_file_atomic (core/atomic_file.h): "<path>.tmp", fsync, rename. A writer
/// destroyed without a successful commit() writes nothing, so a crashed or failed run, or a full
/// disk, never leaves a half-written result under the final name. H5Reader verifies the checksum
/// before HDF5 reads the file.
///
/// Datasets are stored little-endian (float64, int64, int32). Datasets with more than 4096
/// elements are chunked and gzip-compressed (level 4); smaller ones are contiguous.
/// Attributes are for metadata: each attribute must stay below about
/// 64 KiB (about 8000 doubles), otherwise attr() throws; put bulk data in datasets.
class H5Writer {
 public:
  /// Creates (truncates) "<path>.tmp". Throws ss::RuntimeError if it cannot be created.
  explicit H5Writer(std::string path);
  /// Closes the file; without a prior commit() also deletes the temporary file. Never throws.
  ~H5Writer();
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  /// Creates the group at `path` and any missing intermediate groups ("/a/b/c"). Existing
  /// groups are left as they are; throws if a component exists but is not a group.
  void group(const std::string& path);

  /// Sets a string attribute (scalar, variable-length, UTF-8; h5py reads it as str) on the
  /// group or dataset `obj` ("/" is the root). A missing `obj` is created as a group. An
  /// existing attribute of the same name is replaced. `value` must not contain '\0'.
  void attr(const std::string& obj, const std::string& name, const std::string& value);
  /// Sets a scalar float64 attribute; see the string overload for `obj` and replacement.
  void attr(const std::string& obj, const std::string& name, double value);
  /// Sets a scalar int64 attribute; see the string overload for `obj` and replacement.
  void attr(const std::string& obj, const std::string& name, std::int64_t value);
  /// Sets a 1-D float64 array attribute (may be empty); see the string overload.
  void attr(const std::string& obj, const std::string& name, const std::vector<double>& value);

  /// Writes a float64 dataset. `dims` is the row-major shape (empty = scalar, a 0 entry = empty
  /// dataset); `data` holds prod(dims) values (may be null when that is 0). Intermediate groups
  /// are created; throws if the dataset already exists.
  void dataset(const std::string& path, const std::vector<std::size_t>& dims, const double* data);
  /// Writes an int64 dataset; see the double overload.
  void dataset(const std::string& path, const std::vector<std::size_t>& dims,
               const std::int64_t* data);
  /// Writes an int32 dataset; see the double overload.
  void dataset(const std::string& path, const std::vector<std::size_t>& dims,
               const std::int32_t* data);

  /// Flushes and closes the temporary file and renames it to path(). After commit() no other
  /// member except path() may be called. Throws on failure (the temporary file is then removed
  /// by the destructor).
  /// Copies an object (group with everything below it, or dataset) from another HDF5 file.
  void copy_from(const std::string& src_file, const std::string& src_path,
                 const std::string& dst_path);
  void commit();

  /// The final file name (without ".tmp").
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string tmp_;
  std::int64_t file_ = -1;  // hid_t (int64_t in HDF5 >= 1.10), kept opaque here
  bool committed_ = false;
};

/// Read-only access to a result file written by H5Writer: its checksum is verified first, so a
/// truncated or corrupt file is refused with a message instead of reaching libhdf5.
class H5Reader {
 public:
  /// Opens `path` read-only; throws ss::RuntimeError naming the path if it cannot be opened.
  explicit H5Reader(const std::string& path);
  /// Closes the file. Never throws.
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;

  /// The file name given to the constructor.
  const std::string& path() const { return path_; }

  /// True if `path` names an existing group or dataset ("/" always exists).
  bool exists(const std::string& path) const;
  /// Names of the members (groups, datasets, ...) of `group`, sorted by byte value.
  std::vector<std::string> children(const std::string& group) const;

  /// Reads a string attribute (variable- or fixed-length; fixed-length padding is stripped).
  std::string attr_string(const std::string& obj, const std::string& name) const;
  /// Reads a single-element numeric attribute as double (integers are converted).
  double attr_double(const std::string& obj, const std::string& name) const;
  /// Reads a single-element integer attribute as int64 (floating-point attributes throw).
  std::int64_t attr_int(const std::string& obj, const std::string& name) const;
  /// Reads a numeric attribute of any shape as a flat list of doubles.
  std::vector<double> attr_doubles(const std::string& obj, const std::string& name) const;

  /// Reads a numeric dataset (float or integer) as doubles, row-major; stores its shape in
  /// `*dims` if given (empty for a scalar).
  std::vector<double> read_doubles(const std::string& path,
                                   std::vector<std::size_t>* dims = nullptr) const;
  /// Shape of a dataset (empty for a scalar), without reading it.
  std::vector<std::size_t> dims(const std::string& path) const;
  /// Reads an integer dataset (int32, int64 or any other integer type) as int64, row-major;
  /// stores its shape in `*dims` if given. Floating-point datasets throw.
  std::vector<std::int64_t> read_ints(const std::string& path,
                                      std::vector<std::size_t>* dims = nullptr) const;

 private:
  std::string path_;
  std::int64_t file_ = -1;  // hid_t
};

}  // namespace ss::io
