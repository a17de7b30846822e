// HDF5 reader/writer; the only place in shapestudy that uses the HDF5 C API.
//
// Only functions whose signatures are identical in HDF5 1.10, 1.12 and 1.14 are used (no
// H5Literate / H5Oget_info, which change with the API-compatibility macros), so the file builds
// unchanged against newer libraries and with any H5_USE_*_API_DEFAULT setting.
#include "io/h5file.h"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ss::io {

static_assert(std::is_same_v<hid_t, std::int64_t>,
              "h5file.h stores hid_t as std::int64_t (true for HDF5 >= 1.10)");
static_assert(sizeof(hsize_t) == sizeof(std::size_t), "hsize_t and size_t must have equal size");

namespace {

constexpr std::size_t kCompressAbove = 4096;   // elements; larger datasets are gzip-compressed
constexpr unsigned kDeflateLevel = 4;
constexpr hsize_t kChunkElements = 65536;     // target chunk size (512 KiB of float64)

// ---------------------------------------------------------------------------------------------
// Errors

/// Turns off HDF5's automatic printing of its error stack (once per process).
void silence_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* out) {
  // H5E_WALK_UPWARD starts with the most specific (deepest) error.
  if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(out) = err->desc;
  return 0;
}

/// The most specific message on HDF5's error stack (empty if none); clears the stack.
std::string hdf5_detail() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &s);
  H5Eclear2(H5E_DEFAULT);
  return s;
}

std::string message(const std::string& file, const std::string& where, const std::string& what) {
  std::string m = "HDF5 file '" + file + "'";
  if (!where.empty()) m += ", " + where;
  return m + ": " + what;
}

/// Throws for a failed check of our own (HDF5 reported nothing).
[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw RuntimeError(message(file, where, what));
}

/// Throws for a failed HDF5 call, appending HDF5's own innermost error message.
[[noreturn]] void fail_h5(const std::string& file, const std::string& where,
                          const std::string& what) {
  std::string m = message(file, where, what);
  const std::string d = hdf5_detail();
  if (!d.empty()) m += " (HDF5: " + d + ")";
  throw RuntimeError(m);
}

std::string obj_desc(const char* kind, const std::string& path) {
  return std::string(kind) + " '" + path + "'";
}

std::string attr_desc(const std::string& obj, const std::string& name) {
  return "attribute '" + name + "' of '" + obj + "'";
}

// ---------------------------------------------------------------------------------------------
// Handles

/// Owns one HDF5 identifier and closes it with the matching H5?close function.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      close_ = o.close_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }

 private:
  void reset() {
    if (id_ >= 0 && close_ != nullptr) close_(id_);
    id_ = -1;
  }
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

/// Wraps `id`, throwing (with HDF5's detail) if the call that produced it failed.
Handle checked(hid_t id, Handle::Closer close, const std::string& file, const std::string& where,
               const char* what) {
  if (id < 0) fail_h5(file, where, what);
  return Handle(id, close);
}

void check(herr_t rc, const std::string& file, const std::string& where, const char* what) {
  if (rc < 0) fail_h5(file, where, what);
}

// ---------------------------------------------------------------------------------------------
// Paths

/// Splits "/a//b/" into {"a", "b"}; the root is {}.
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t j = path.find('/', i);
    const std::size_t end = j == std::string::npos ? path.size() : j;
    if (end > i) out.push_back(path.substr(i, end - i));
    i = end + 1;
  }
  return out;
}

/// "/" followed by the first `n` components.
std::string join_path(const std::vector<std::string>& comps, std::size_t n) {
  if (n == 0) return "/";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += "/" + comps[i];
  return s;
}

std::string normalize(const std::string& path) {
  const auto c = split_path(path);
  return join_path(c, c.size());
}

/// True if every prefix of `comps` up to `n` components is an existing link that resolves to
/// an object. Never throws; HDF5 failures (e.g. a component that is a dataset) count as false.
bool path_exists(hid_t file, const std::vector<std::string>& comps, std::size_t n) {
  for (std::size_t i = 1; i <= n; ++i) {
    const std::string p = join_path(comps, i);
    if (H5Lexists(file, p.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  if (n == 0) return true;
  const htri_t o = H5Oexists_by_name(file, join_path(comps, n).c_str(), H5P_DEFAULT);
  if (o < 0) H5Eclear2(H5E_DEFAULT);
  return o > 0;
}

/// Link creation property list: UTF-8 link names.
Handle utf8_lcpl(const std::string& file) {
  Handle p = checked(H5Pcreate(H5P_LINK_CREATE), H5Pclose, file, "", "cannot create property list");
  check(H5Pset_char_encoding(p.get(), H5T_CSET_UTF8), file, "", "cannot set link name encoding");
  return p;
}

/// Opens the object at `path` and checks that it is a group.
Handle open_group(hid_t file, const std::string& fname, const std::string& path) {
  Handle o = checked(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose, fname,
                     obj_desc("group", path), "cannot open");
  if (H5Iget_type(o.get()) != H5I_GROUP) fail(fname, obj_desc("object", path), "is not a group");
  return o;
}

/// Creates the groups for the first `n` components of `comps` where missing.
void ensure_groups(hid_t file, const std::string& fname, const std::vector<std::string>& comps,
                   std::size_t n) {
  for (std::size_t i = 1; i <= n; ++i) {
    const std::string p = join_path(comps, i);
    const htri_t e = H5Lexists(file, p.c_str(), H5P_DEFAULT);
    if (e < 0) fail_h5(fname, obj_desc("group", p), "cannot check whether it exists");
    if (e > 0) {
      open_group(file, fname, p);  // throws if it is not a group
      continue;
    }
    Handle lcpl = utf8_lcpl(fname);
    checked(H5Gcreate2(file, p.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose, fname,
            obj_desc("group", p), "cannot create");
  }
}

// ---------------------------------------------------------------------------------------------
// Types and shapes

struct NumType {
  hid_t file;    // type stored in the file
  hid_t memory;  // type of the caller's buffer
};
NumType f64() { return {H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE}; }
NumType i64() { return {H5T_STD_I64LE, H5T_NATIVE_INT64}; }
NumType i32() { return {H5T_STD_I32LE, H5T_NATIVE_INT32}; }

/// Product of `dims` (1 for a scalar), throwing on overflow.
std::size_t element_count(const std::vector<std::size_t>& dims, const std::string& fname,
                          const std::string& where) {
  std::size_t n = 1;
  for (const std::size_t d : dims) {
    if (d == 0) return 0;
  }
  for (const std::size_t d : dims) {
    if (n > std::numeric_limits<std::size_t>::max() / d) fail(fname, where, "shape overflows");
    n *= d;
  }
  return n;
}

/// Chunk shape of at most ~kChunkElements elements made of whole trailing rows where possible
/// (chunk[i] <= dims[i] always). Requires all dims > 0.
std::vector<hsize_t> chunk_shape(const std::vector<hsize_t>& dims) {
  std::vector<hsize_t> c = dims;
  for (std::size_t i = 0; i < c.size(); ++i) {
    hsize_t rest = 1;
    for (std::size_t j = i + 1; j < c.size(); ++j) rest *= c[j];
    if (c[i] * rest <= kChunkElements) break;
    if (rest >= kChunkElements) {
      c[i] = 1;
      continue;
    }
    c[i] = std::max<hsize_t>(1, kChunkElements / rest);
    break;
  }
  return c;
}

/// Dataspace for a shape: scalar for {}, simple otherwise (zero-size dims allowed).
Handle make_space(const std::vector<hsize_t>& dims, const std::string& fname,
                  const std::string& where) {
  if (dims.empty())
    return checked(H5Screate(H5S_SCALAR), H5Sclose, fname, where, "cannot create dataspace");
  return checked(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                 fname, where, "cannot create dataspace");
}

/// Shape and element count of a dataspace (scalar: {} and 1; null: {} and 0).
std::size_t space_shape(hid_t space, std::vector<std::size_t>* dims, const std::string& fname,
                        const std::string& where) {
  if (dims != nullptr) dims->clear();
  const H5S_class_t cls = H5Sget_simple_extent_type(space);
  if (cls == H5S_SCALAR) return 1;
  if (cls == H5S_NULL) return 0;
  if (cls != H5S_SIMPLE) fail_h5(fname, where, "cannot read dataspace");
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail_h5(fname, where, "cannot read rank");
  std::vector<hsize_t> d(static_cast<std::size_t>(rank));
  if (H5Sget_simple_extent_dims(space, d.data(), nullptr) < 0)
    fail_h5(fname, where, "cannot read shape");
  std::size_t n = 1;
  for (const hsize_t x : d) n *= static_cast<std::size_t>(x);
  if (dims != nullptr) dims->assign(d.begin(), d.end());
  return n;
}

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "floating-point";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    case H5T_VLEN: return "variable-length";
    default: return "non-numeric";
  }
}

/// Reads all values of a dataset (is_attr = false) or attribute (true) into T, after checking
/// that its type class is integer or (when allow_float) floating-point.
template <class T>
std::vector<T> read_numeric(hid_t id, bool is_attr, bool allow_float, hid_t memtype,
                            std::vector<std::size_t>* dims, const std::string& fname,
                            const std::string& where) {
  Handle type = checked(is_attr ? H5Aget_type(id) : H5Dget_type(id), H5Tclose, fname, where,
                        "cannot read type");
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls < 0) fail_h5(fname, where, "cannot read type class");
  if (cls != H5T_INTEGER && !(allow_float && cls == H5T_FLOAT))
    fail(fname, where,
         std::string("has ") + class_name(cls) + " type, expected " +
             (allow_float ? "a numeric type" : "an integer type"));
  Handle space = checked(is_attr ? H5Aget_space(id) : H5Dget_space(id), H5Sclose, fname, where,
                         "cannot read dataspace");
  const std::size_t n = space_shape(space.get(), dims, fname, where);
  std::vector<T> out(n);
  if (n == 0) return out;
  const herr_t rc = is_attr ? H5Aread(id, memtype, out.data())
                            : H5Dread(id, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  check(rc, fname, where, "cannot read values");
  return out;
}

/// Opens attribute `name` of object `obj`, with clear messages if either is missing.
Handle open_attr(hid_t file, const std::string& fname, const std::string& obj,
                 const std::string& name) {
  const auto comps = split_path(obj);
  const std::string o = join_path(comps, comps.size());
  const std::string where = attr_desc(o, name);
  if (!path_exists(file, comps, comps.size()))
    fail(fname, where, "object '" + o + "' does not exist");
  const htri_t e = H5Aexists_by_name(file, o.c_str(), name.c_str(), H5P_DEFAULT);
  if (e < 0) fail_h5(fname, where, "cannot check whether it exists");
  if (e == 0) fail(fname, where, "does not exist");
  return checked(H5Aopen_by_name(file, o.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                 H5Aclose, fname, where, "cannot open");
}

/// Opens dataset `path`, with a clear message if it is missing or not a dataset.
Handle open_dataset(hid_t file, const std::string& fname, const std::string& path) {
  const auto comps = split_path(path);
  const std::string p = join_path(comps, comps.size());
  const std::string where = obj_desc("dataset", p);
  if (comps.empty() || !path_exists(file, comps, comps.size())) fail(fname, where, "does not exist");
  Handle o = checked(H5Oopen(file, p.c_str(), H5P_DEFAULT), H5Oclose, fname, where, "cannot open");
  if (H5Iget_type(o.get()) != H5I_DATASET) fail(fname, where, "is not a dataset");
  return o;
}

// ---------------------------------------------------------------------------------------------
// The checksum in the user block: "SSRESULT1\nfnv1a64 <16 hex digits>\nbytes <n>\n" then zeros,
// over bytes [kUserBlock, n) of the file.

constexpr std::size_t kUserBlock = 512;
constexpr char kSignature[] = "SSRESULT1\n";

void stamp_user_block(std::string& image) {
  const std::uint64_t h = fnv1a64(image.data() + kUserBlock, image.size() - kUserBlock);
  char head[128];
  const int len = std::snprintf(head, sizeof head, "%sfnv1a64 %016llx\nbytes %zu\n", kSignature,
                                static_cast<unsigned long long>(h), image.size());
  std::memcpy(image.data(), head, static_cast<std::size_t>(len));
}

void verify_user_block(const std::string& path, const std::string& file) {
  auto bad = [&](const std::string& why) {
    throw RuntimeError("result file '" + path + "' " + why);
  };
  if (file.size() <= kUserBlock || file.compare(0, sizeof kSignature - 1, kSignature) != 0)
    bad("is not a shapestudy result, or is corrupt (no SSRESULT1 checksum header; results of "
        "shapestudy before 0.2 lack it and are read by the Python scripts only)");
  unsigned long long h = 0;
  std::size_t n = 0;
  if (std::sscanf(file.c_str() + sizeof kSignature - 1, "fnv1a64 %16llx\nbytes %zu", &h, &n) != 2)
    bad("has a damaged checksum header");
  // The rest of the user block is zeros: a change there is damage too.
  const std::size_t head = file.find('\n', file.find("bytes ")) + 1;
  if (head == 0 || head > kUserBlock ||
      file.find_first_not_of('\0', head) < kUserBlock)
    bad("has a damaged checksum header");
  if (n != file.size()) bad("is truncated or has extra bytes (length " + std::to_string(file.size()) +
                            ", header says " + std::to_string(n) + ")");
  if (h != fnv1a64(file.data() + kUserBlock, file.size() - kUserBlock))
    bad("is corrupt (checksum mismatch)");
}

}  // namespace

// =============================================================================================
// H5Writer

H5Writer::H5Writer(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp") {
  silence_hdf5();
  if (path_.empty()) throw RuntimeError("HDF5 writer: empty file name");
  // The file is built in memory (core driver, no backing store): HDF5 never writes to the disk,
  // so a full disk cannot leave it with a half-written file open (which crashed in its exit
  // handler). commit() takes the image, stamps the checksum into the user block and writes it
  // atomically. Strong close: H5Fclose closes anything still open.
  Handle fapl = checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, tmp_, "", "cannot create property list");
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), tmp_, "", "cannot set close degree");
  check(H5Pset_fapl_core(fapl.get(), 1 << 20, 0), tmp_, "", "cannot set the in-memory driver");
  Handle fcpl = checked(H5Pcreate(H5P_FILE_CREATE), H5Pclose, tmp_, "", "cannot create property list");
  check(H5Pset_userblock(fcpl.get(), kUserBlock), tmp_, "", "cannot reserve the user block");
  file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
  if (file_ < 0) fail_h5(tmp_, "", "cannot create file");
}

H5Writer::~H5Writer() {
  if (file_ >= 0) H5Fclose(file_);  // in memory: nothing reaches the disk
  file_ = -1;
}

void H5Writer::group(const std::string& path) {
  if (file_ < 0) fail(tmp_, obj_desc("group", path), "writer already committed");
  const auto comps = split_path(path);
  ensure_groups(file_, tmp_, comps, comps.size());
}

namespace {

/// Opens `obj` (group or dataset) for attribute writing, creating it as a group if missing.
Handle open_or_create_object(hid_t file, const std::string& fname, const std::string& obj) {
  const auto comps = split_path(obj);
  const std::string o = join_path(comps, comps.size());
  if (!path_exists(file, comps, comps.size())) ensure_groups(file, fname, comps, comps.size());
  return checked(H5Oopen(file, o.c_str(), H5P_DEFAULT), H5Oclose, fname, obj_desc("object", o),
                 "cannot open");
}

/// Creates attribute `name` on `obj` (replacing an existing one) and writes `data` with
/// memory type `memtype` (skipped for zero elements).
void write_attr(hid_t file, const std::string& fname, const std::string& obj,
                const std::string& name, hid_t filetype, hid_t memtype, hid_t space,
                const void* data) {
  const std::string where = attr_desc(normalize(obj), name);
  if (name.empty()) fail(fname, where, "attribute name is empty");
  Handle o = open_or_create_object(file, fname, obj);
  const htri_t e = H5Aexists(o.get(), name.c_str());
  if (e < 0) fail_h5(fname, where, "cannot check whether it exists");
  if (e > 0) check(H5Adelete(o.get(), name.c_str()), fname, where, "cannot replace");
  Handle acpl = checked(H5Pcreate(H5P_ATTRIBUTE_CREATE), H5Pclose, fname, where,
                        "cannot create property list");
  check(H5Pset_char_encoding(acpl.get(), H5T_CSET_UTF8), fname, where, "cannot set name encoding");
  Handle a = checked(H5Acreate2(o.get(), name.c_str(), filetype, space, acpl.get(), H5P_DEFAULT),
                     H5Aclose, fname, where, "cannot create");
  if (H5Sget_simple_extent_npoints(space) > 0)
    check(H5Awrite(a.get(), memtype, data), fname, where, "cannot write");
}

void write_dataset(hid_t file, const std::string& fname, const std::string& path,
                   const std::vector<std::size_t>& dims, NumType type, const void* data) {
  const auto comps = split_path(path);
  const std::string p = join_path(comps, comps.size());
  const std::string where = obj_desc("dataset", p);
  if (comps.empty()) fail(fname, where, "a dataset cannot be the root group");
  const std::size_t n = element_count(dims, fname, where);
  if (n > 0 && data == nullptr) fail(fname, where, "data pointer is null");
  ensure_groups(file, fname, comps, comps.size() - 1);
  const htri_t e = H5Lexists(file, p.c_str(), H5P_DEFAULT);
  if (e < 0) fail_h5(fname, where, "cannot check whether it exists");
  if (e > 0) fail(fname, where, "already exists");

  const std::vector<hsize_t> hdims(dims.begin(), dims.end());
  Handle space = make_space(hdims, fname, where);
  Handle dcpl = checked(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, fname, where,
                        "cannot create property list");
  if (n > kCompressAbove) {
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
      fail(fname, where, "gzip (deflate) filter is not available in this HDF5 library");
    const std::vector<hsize_t> chunk = chunk_shape(hdims);
    check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), fname, where,
          "cannot set chunking");
    check(H5Pset_deflate(dcpl.get(), kDeflateLevel), fname, where, "cannot set gzip compression");
  }
  Handle lcpl = utf8_lcpl(fname);
  Handle d = checked(H5Dcreate2(file, p.c_str(), type.file, space.get(), lcpl.get(), dcpl.get(),
                                H5P_DEFAULT),
                     H5Dclose, fname, where, "cannot create");
  if (n > 0)
    check(H5Dwrite(d.get(), type.memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), fname, where,
          "cannot write");
}

}  // namespace

void H5Writer::attr(const std::string& obj, const std::string& name, const std::string& value) {
  const std::string where = attr_desc(normalize(obj), name);
  if (file_ < 0) fail(tmp_, where, "writer already committed");
  if (value.find('\0') != std::string::npos) fail(tmp_, where, "string value contains '\\0'");
  Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, tmp_, where, "cannot create string type");
  check(H5Tset_size(type.get(), H5T_VARIABLE), tmp_, where, "cannot create string type");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), tmp_, where, "cannot create string type");
  Handle space = make_space({}, tmp_, where);
  const char* s = value.c_str();
  write_attr(file_, tmp_, obj, name, type.get(), type.get(), space.get(), &s);
}

void H5Writer::attr(const std::string& obj, const std::string& name, double value) {
  const std::string where = attr_desc(normalize(obj), name);
  if (file_ < 0) fail(tmp_, where, "writer already committed");
  Handle space = make_space({}, tmp_, where);
  write_attr(file_, tmp_, obj, name, f64().file, f64().memory, space.get(), &value);
}

void H5Writer::attr(const std::string& obj, const std::string& name, std::int64_t value) {
  const std::string where = attr_desc(normalize(obj), name);
  if (file_ < 0) fail(tmp_, where, "writer already committed");
  Handle space = make_space({}, tmp_, where);
  write_attr(file_, tmp_, obj, name, i64().file, i64().memory, space.get(), &value);
}

void H5Writer::attr(const std::string& obj, const std::string& name,
                    const std::vector<double>& value) {
  const std::string where = attr_desc(normalize(obj), name);
  if (file_ < 0) fail(tmp_, where, "writer already committed");
  Handle space = make_space({static_cast<hsize_t>(value.size())}, tmp_, where);
  write_attr(file_, tmp_, obj, name, f64().file, f64().memory, space.get(), value.data());
}

void H5Writer::dataset(const std::string& path, const std::vector<std::size_t>& dims,
                       const double* data) {
  if (file_ < 0) fail(tmp_, obj_desc("dataset", normalize(path)), "writer already committed");
  write_dataset(file_, tmp_, path, dims, f64(), data);
}

void H5Writer::dataset(const std::string& path, const std::vector<std::size_t>& dims,
                       const std::int64_t* data) {
  if (file_ < 0) fail(tmp_, obj_desc("dataset", normalize(path)), "writer already committed");
  write_dataset(file_, tmp_, path, dims, i64(), data);
}

void H5Writer::dataset(const std::string& path, const std::vector<std::size_t>& dims,
                       const std::int32_t* data) {
  if (file_ < 0) fail(tmp_, obj_desc("dataset", normalize(path)), "writer already committed");
  write_dataset(file_, tmp_, path, dims, i32(), data);
}

void H5Writer::copy_from(const std::string& src_file, const std::string& src_path,
                         const std::string& dst_path) {
  if (file_ < 0) fail(tmp_, obj_desc("object", normalize(dst_path)), "writer already committed");
  const auto comps = split_path(dst_path);
  if (comps.size() > 1) ensure_groups(file_, tmp_, comps, comps.size() - 1);
  verify_user_block(src_file, read_file(src_file, "result file"));
  const hid_t src = H5Fopen(src_file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (src < 0) fail_h5(src_file, "", "cannot open file for copying");
  const herr_t rc = H5Ocopy(src, normalize(src_path).c_str(), file_,
                            join_path(comps, comps.size()).c_str(), H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(src);
  check(rc, tmp_, obj_desc("object", normalize(dst_path)), "cannot copy from another file");
}

void H5Writer::commit() {
  if (file_ < 0) fail(tmp_, "", "writer already committed");
  check(H5Fflush(file_, H5F_SCOPE_LOCAL), tmp_, "", "cannot flush");
  const ssize_t n = H5Fget_file_image(file_, nullptr, 0);
  if (n <= static_cast<ssize_t>(kUserBlock)) fail_h5(tmp_, "", "cannot get the file image");
  std::string image(static_cast<std::size_t>(n), '\0');
  if (H5Fget_file_image(file_, image.data(), image.size()) != n)
    fail_h5(tmp_, "", "cannot get the file image");
  const herr_t rc = H5Fclose(file_);
  file_ = -1;
  check(rc, tmp_, "", "cannot close");
  // The image starts at the superblock (without the reserved user block): prepend the block.
  if (image.compare(0, 8, "\x89HDF\r\n\x1a\n", 8) == 0) image.insert(0, kUserBlock, '\0');
  stamp_user_block(image);
  write_file_atomic(path_, image);
  committed_ = true;
}

// =============================================================================================
// H5Reader

H5Reader::H5Reader(const std::string& path) : path_(path) {
  silence_hdf5();
  // Verified before HDF5 parses a byte of it: a corrupt file cannot crash the library.
  verify_user_block(path_, read_file(path_, "result file"));
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) fail_h5(path_, "", "cannot open file for reading");
}

H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(file_);
}

bool H5Reader::exists(const std::string& path) const {
  const auto comps = split_path(path);
  return path_exists(file_, comps, comps.size());
}

std::vector<std::string> H5Reader::children(const std::string& group) const {
  const std::string g = normalize(group);
  const std::string where = obj_desc("group", g);
  if (!exists(g)) fail(path_, where, "does not exist");
  Handle h = open_group(file_, path_, g);
  H5G_info_t info;
  check(H5Gget_info(h.get(), &info), path_, where, "cannot read group info");
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(info.nlinks));
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len =
        H5Lget_name_by_idx(h.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail_h5(path_, where, "cannot read member name");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(h.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                           H5P_DEFAULT) < 0)
      fail_h5(path_, where, "cannot read member name");
    name.resize(static_cast<std::size_t>(len));
    names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string H5Reader::attr_string(const std::string& obj, const std::string& name) const {
  const std::string where = attr_desc(normalize(obj), name);
  Handle a = open_attr(file_, path_, obj, name);
  Handle ftype = checked(H5Aget_type(a.get()), H5Tclose, path_, where, "cannot read type");
  const H5T_class_t cls = H5Tget_class(ftype.get());
  if (cls != H5T_STRING)
    fail(path_, where, std::string("has ") + class_name(cls) + " type, expected a string");
  Handle space = checked(H5Aget_space(a.get()), H5Sclose, path_, where, "cannot read dataspace");
  const std::size_t n = space_shape(space.get(), nullptr, path_, where);
  if (n != 1) fail(path_, where, "has " + std::to_string(n) + " strings, expected 1");

  const htri_t vlen = H5Tis_variable_str(ftype.get());
  if (vlen < 0) fail_h5(path_, where, "cannot read string type");
  if (vlen > 0) {
    Handle mtype = checked(H5Tcopy(H5T_C_S1), H5Tclose, path_, where, "cannot create string type");
    check(H5Tset_size(mtype.get(), H5T_VARIABLE), path_, where, "cannot create string type");
    check(H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())), path_, where,
          "cannot create string type");
    char* s = nullptr;
    check(H5Aread(a.get(), mtype.get(), &s), path_, where, "cannot read");
    std::string out = s != nullptr ? std::string(s) : std::string();
    if (s != nullptr) H5free_memory(s);
    return out;
  }
  const std::size_t size = H5Tget_size(ftype.get());
  if (size == 0) fail_h5(path_, where, "cannot read string size");
  std::string buf(size, '\0');
  check(H5Aread(a.get(), ftype.get(), buf.data()), path_, where, "cannot read");
  const std::size_t nul = buf.find('\0');
  if (nul != std::string::npos) buf.resize(nul);
  if (H5Tget_strpad(ftype.get()) == H5T_STR_SPACEPAD) {
    const std::size_t last = buf.find_last_not_of(' ');
    buf.resize(last == std::string::npos ? 0 : last + 1);
  }
  return buf;
}

double H5Reader::attr_double(const std::string& obj, const std::string& name) const {
  const std::string where = attr_desc(normalize(obj), name);
  Handle a = open_attr(file_, path_, obj, name);
  const auto v = read_numeric<double>(a.get(), true, true, H5T_NATIVE_DOUBLE, nullptr, path_, where);
  if (v.size() != 1) fail(path_, where, "has " + std::to_string(v.size()) + " values, expected 1");
  return v[0];
}

std::int64_t H5Reader::attr_int(const std::string& obj, const std::string& name) const {
  const std::string where = attr_desc(normalize(obj), name);
  Handle a = open_attr(file_, path_, obj, name);
  const auto v =
      read_numeric<std::int64_t>(a.get(), true, false, H5T_NATIVE_INT64, nullptr, path_, where);
  if (v.size() != 1) fail(path_, where, "has " + std::to_string(v.size()) + " values, expected 1");
  return v[0];
}

std::vector<double> H5Reader::attr_doubles(const std::string& obj, const std::string& name) const {
  const std::string where = attr_desc(normalize(obj), name);
  Handle a = open_attr(file_, path_, obj, name);
  return read_numeric<double>(a.get(), true, true, H5T_NATIVE_DOUBLE, nullptr, path_, where);
}

std::vector<double> H5Reader::read_doubles(const std::string& path,
                                           std::vector<std::size_t>* dims) const {
  Handle d = open_dataset(file_, path_, path);
  return read_numeric<double>(d.get(), false, true, H5T_NATIVE_DOUBLE, dims, path_,
                              obj_desc("dataset", normalize(path)));
}

std::vector<std::size_t> H5Reader::dims(const std::string& path) const {
  Handle d = open_dataset(file_, path_, path);
  Handle sp = checked(H5Dget_space(d.get()), H5Sclose, path_, obj_desc("dataset", normalize(path)),
                      "cannot get its dataspace");
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  if (rank < 0) fail_h5(path_, obj_desc("dataset", normalize(path)), "cannot get its rank");
  std::vector<hsize_t> h(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(sp.get(), h.data(), nullptr);
  return std::vector<std::size_t>(h.begin(), h.end());
}

std::vector<std::int64_t> H5Reader::read_ints(const std::string& path,
                                              std::vector<std::size_t>* dims) const {
  Handle d = open_dataset(file_, path_, path);
  return read_numeric<std::int64_t>(d.get(), false, false, H5T_NATIVE_INT64, dims, path_,
                                    obj_desc("dataset", normalize(path)));
}

}  // namespace ss::io
