// Tests of ss::io::H5Writer / H5Reader: round trips, atomic commit, error messages.
#include "io/h5file.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace fs = std::filesystem;
using ss::RuntimeError;
using ss::io::H5Reader;
using ss::io::H5Writer;

namespace {

/// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = fs::temp_directory_path() /
            ("ss_h5file_test_" + std::to_string(stamp) + "_" + std::to_string(rd()) + "_" +
             std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

/// Runs `f`, expects an ss::RuntimeError and returns its message.
template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const RuntimeError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "unexpected exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception thrown";
  return {};
}

}  // namespace

TEST(H5File, AttributeRoundTrip) {
  TempDir dir;
  const std::string f = dir.file("attrs.h5");
  {
    H5Writer w(f);
    w.attr("/", "title", std::string("shape study: ellipsoids \xc3\xa9\xe2\x82\xac"));  // UTF-8
    w.attr("/", "empty_string", std::string());
    w.attr("/", "dt", 1.25e-6);
    w.attr("/", "steps", std::int64_t{-9007199254740993});  // not exact as a double
    w.attr("/", "gravity", std::vector<double>{0.0, 0.0, -9.81});
    w.attr("/", "none", std::vector<double>{});
    w.attr("/run/params", "mu", 0.5);  // creates the groups
    w.attr("/run/params", "mu", 0.7);  // replaces
    w.commit();
  }
  H5Reader r(f);
  EXPECT_EQ(r.attr_string("/", "title"), "shape study: ellipsoids \xc3\xa9\xe2\x82\xac");
  EXPECT_EQ(r.attr_string("/", "empty_string"), "");
  EXPECT_EQ(r.attr_double("/", "dt"), 1.25e-6);
  EXPECT_EQ(r.attr_int("/", "steps"), std::int64_t{-9007199254740993});
  EXPECT_EQ(r.attr_double("/", "steps"), -9007199254740992.0);  // integers convert to double
  EXPECT_EQ(r.attr_doubles("/", "gravity"), (std::vector<double>{0.0, 0.0, -9.81}));
  EXPECT_TRUE(r.attr_doubles("/", "none").empty());
  EXPECT_EQ(r.attr_doubles("/", "dt"), std::vector<double>{1.25e-6});
  EXPECT_TRUE(r.exists("/run/params"));
  EXPECT_EQ(r.attr_double("run/params", "mu"), 0.7);
  // type mismatches are errors, not silent conversions
  EXPECT_NE(error_message([&] { r.attr_int("/", "dt"); }).find("integer"), std::string::npos);
  EXPECT_NE(error_message([&] { r.attr_string("/", "dt"); }).find("string"), std::string::npos);
  EXPECT_NE(error_message([&] { r.attr_double("/", "gravity"); }).find("3 values"),
            std::string::npos);
  EXPECT_NE(error_message([&] { r.attr_double("/", "title"); }).find("title"), std::string::npos);
}

TEST(H5File, DatasetRoundTrip) {
  TempDir dir;
  const std::string f = dir.file("data.h5");
  const std::vector<double> d = {1.0, -2.5, 3.25, 1e-300, 1e300, -0.0};  // 2 x 3
  const std::vector<std::int64_t> l = {std::int64_t{1} << 62, -1, 0, 7};  // 4
  std::vector<std::int32_t> i(2 * 3 * 4);                                  // 2 x 3 x 4
  for (std::size_t k = 0; k < i.size(); ++k) i[k] = static_cast<std::int32_t>(k) - 5;
  const double scalar = 42.0;
  {
    H5Writer w(f);
    w.dataset("/particles/pos", {2, 3}, d.data());
    w.dataset("particles/id", {4}, l.data());
    w.dataset("/grid/cells", {2, 3, 4}, i.data());
    w.dataset("/scalar", {}, &scalar);
    w.attr("/particles/pos", "units", std::string("m"));  // attribute on a dataset
    w.commit();
  }
  H5Reader r(f);
  std::vector<std::size_t> dims;
  EXPECT_EQ(r.read_doubles("/particles/pos", &dims), d);
  EXPECT_EQ(dims, (std::vector<std::size_t>{2, 3}));
  EXPECT_TRUE(std::signbit(r.read_doubles("/particles/pos")[5]));
  EXPECT_EQ(r.read_ints("/particles/id", &dims), l);
  EXPECT_EQ(dims, std::vector<std::size_t>{4});
  const std::vector<std::int64_t> got = r.read_ints("/grid/cells", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{2, 3, 4}));
  ASSERT_EQ(got.size(), i.size());
  for (std::size_t k = 0; k < i.size(); ++k) EXPECT_EQ(got[k], i[k]) << k;
  EXPECT_EQ(r.read_doubles("/grid/cells")[0], -5.0);  // integer datasets read as doubles too
  EXPECT_EQ(r.read_doubles("/scalar", &dims), std::vector<double>{42.0});
  EXPECT_TRUE(dims.empty());
  EXPECT_EQ(r.attr_string("/particles/pos", "units"), "m");
  EXPECT_NE(error_message([&] { r.read_ints("/particles/pos"); }).find("integer"),
            std::string::npos);
  EXPECT_NE(error_message([&] { r.read_doubles("/particles"); }).find("not a dataset"),
            std::string::npos);
}

TEST(H5File, NestedGroupsAndChildren) {
  TempDir dir;
  const std::string f = dir.file("groups.h5");
  const std::int32_t one = 1;
  {
    H5Writer w(f);
    w.group("/a/b/c");
    w.group("/a/b");  // existing: no-op
    w.group("a//b/d/");
    w.group("/zeta");
    w.dataset("/a/b/x", {1}, &one);
    w.dataset("/a/B", {1}, &one);
    // a dataset cannot be used as a group, and cannot be written twice
    EXPECT_NE(error_message([&] { w.group("/a/b/x/y"); }).find("/a/b/x"), std::string::npos);
    EXPECT_NE(error_message([&] { w.dataset("/a/b/x", {1}, &one); }).find("already exists"),
              std::string::npos);
    w.commit();
  }
  H5Reader r(f);
  EXPECT_TRUE(r.exists("/"));
  EXPECT_TRUE(r.exists("/a/b/c"));
  EXPECT_TRUE(r.exists("a/b/d"));
  EXPECT_TRUE(r.exists("/a/b/x"));
  EXPECT_FALSE(r.exists("/a/b/missing"));
  EXPECT_FALSE(r.exists("/missing/deeper/still"));
  EXPECT_FALSE(r.exists("/a/b/x/not_a_group"));
  EXPECT_EQ(r.children("/"), (std::vector<std::string>{"a", "zeta"}));
  EXPECT_EQ(r.children("/a"), (std::vector<std::string>{"B", "b"}));
  EXPECT_EQ(r.children("/a/b"), (std::vector<std::string>{"c", "d", "x"}));
  EXPECT_TRUE(r.children("/a/b/c").empty());
  EXPECT_NE(error_message([&] { r.children("/nope"); }).find("/nope"), std::string::npos);
  EXPECT_NE(error_message([&] { r.children("/a/b/x"); }).find("not a group"), std::string::npos);
}

TEST(H5File, DestroyedWithoutCommitLeavesNothing) {
  TempDir dir;
  const std::string f = dir.file("aborted.h5");
  const double v = 1.0;
  {
    H5Writer w(f);
    w.dataset("/x", {1}, &v);
    // The file is built in memory: nothing is on the disk before commit().
    EXPECT_FALSE(fs::exists(f + ".tmp"));
    EXPECT_FALSE(fs::exists(f));
  }
  EXPECT_FALSE(fs::exists(f));
  EXPECT_FALSE(fs::exists(f + ".tmp"));
  // also when an exception unwinds through the writer
  try {
    H5Writer w(f);
    w.dataset("/x", {1}, &v);
    w.dataset("/x", {1}, &v);  // throws: already exists
    FAIL() << "expected an exception";
  } catch (const RuntimeError&) {
  }
  EXPECT_FALSE(fs::exists(f));
  EXPECT_FALSE(fs::exists(f + ".tmp"));
}

TEST(H5File, CommitRenames) {
  TempDir dir;
  const std::string f = dir.file("result.h5");
  {
    std::ofstream old(f);  // an older result under the final name is replaced
    old << "not hdf5";
  }
  const double v = 3.0;
  H5Writer w(f);
  EXPECT_EQ(w.path(), f);
  w.dataset("/x", {1}, &v);
  w.commit();
  EXPECT_TRUE(fs::exists(f));
  EXPECT_FALSE(fs::exists(f + ".tmp"));
  EXPECT_NE(error_message([&] { w.attr("/", "late", 1.0); }).find("committed"), std::string::npos);
  EXPECT_NE(error_message([&] { w.commit(); }).find("committed"), std::string::npos);
  H5Reader r(f);
  EXPECT_EQ(r.read_doubles("/x"), std::vector<double>{3.0});
}

TEST(H5File, WriterInMissingDirectoryThrows) {
  TempDir dir;
  const std::string f = dir.file("no/such/dir/out.h5");
  const std::string msg = error_message([&] {
    H5Writer w(f);
    w.commit();
  });
  EXPECT_NE(msg.find(f), std::string::npos) << msg;
  EXPECT_NE(msg.find("No such file or directory"), std::string::npos) << msg;
}

TEST(H5File, MissingFileDatasetAttributeThrow) {
  TempDir dir;
  const std::string missing = dir.file("does_not_exist.h5");
  std::string msg = error_message([&] { H5Reader r(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;

  const std::string garbage = dir.file("garbage.h5");
  {
    std::ofstream g(garbage);
    g << "this is not an HDF5 file";
  }
  msg = error_message([&] { H5Reader r(garbage); });
  EXPECT_NE(msg.find(garbage), std::string::npos) << msg;

  const std::string f = dir.file("some.h5");
  const double v = 1.0;
  {
    H5Writer w(f);
    w.dataset("/g/x", {1}, &v);
    w.attr("/g", "a", 1.0);
    w.commit();
  }
  H5Reader r(f);
  msg = error_message([&] { r.read_doubles("/g/missing_dataset"); });
  EXPECT_NE(msg.find("/g/missing_dataset"), std::string::npos) << msg;
  EXPECT_NE(msg.find(f), std::string::npos) << msg;
  msg = error_message([&] { r.read_ints("/nogroup/x"); });
  EXPECT_NE(msg.find("/nogroup/x"), std::string::npos) << msg;
  msg = error_message([&] { r.attr_double("/g", "missing_attr"); });
  EXPECT_NE(msg.find("missing_attr"), std::string::npos) << msg;
  EXPECT_NE(msg.find("/g"), std::string::npos) << msg;
  EXPECT_NE(msg.find(f), std::string::npos) << msg;
  msg = error_message([&] { r.attr_string("/no_object", "a"); });
  EXPECT_NE(msg.find("/no_object"), std::string::npos) << msg;
}

TEST(H5File, EmptyDatasetRoundTrip) {
  TempDir dir;
  const std::string f = dir.file("empty.h5");
  {
    H5Writer w(f);
    w.dataset("/e1", {0}, static_cast<const double*>(nullptr));
    w.dataset("/e2", {0, 3}, static_cast<const std::int64_t*>(nullptr));
    const std::vector<std::int32_t> none;
    w.dataset("/e3", {5, 0}, none.data());
    w.commit();
  }
  H5Reader r(f);
  std::vector<std::size_t> dims;
  EXPECT_TRUE(r.read_doubles("/e1", &dims).empty());
  EXPECT_EQ(dims, std::vector<std::size_t>{0});
  EXPECT_TRUE(r.read_ints("/e2", &dims).empty());
  EXPECT_EQ(dims, (std::vector<std::size_t>{0, 3}));
  EXPECT_TRUE(r.read_ints("/e3", &dims).empty());
  EXPECT_EQ(dims, (std::vector<std::size_t>{5, 0}));
}

TEST(H5File, LargeCompressedDatasetRoundTrip) {
  TempDir dir;
  const std::string f = dir.file("large.h5");
  const std::size_t n = 100000;
  std::vector<double> d(n);
  for (std::size_t k = 0; k < n; ++k) d[k] = std::sin(0.001 * static_cast<double>(k));
  std::vector<std::int64_t> ids(n);
  for (std::size_t k = 0; k < n; ++k) ids[k] = static_cast<std::int64_t>(k % 17);  // compressible
  std::vector<std::int32_t> grid(300 * 400);
  for (std::size_t k = 0; k < grid.size(); ++k) grid[k] = static_cast<std::int32_t>(k / 1000);
  {
    H5Writer w(f);
    w.dataset("/big/values", {n}, d.data());
    w.dataset("/big/ids", {n / 4, 4}, ids.data());
    w.dataset("/big/grid", {300, 400}, grid.data());
    w.commit();
  }
  // the compressible int datasets are gzip-compressed (raw size: 800 kB + 480 kB + 800 kB)
  EXPECT_LT(fs::file_size(f), 800000u + 480000u + 100000u);
  H5Reader r(f);
  std::vector<std::size_t> dims;
  EXPECT_EQ(r.read_doubles("/big/values", &dims), d);
  EXPECT_EQ(dims, std::vector<std::size_t>{n});
  EXPECT_EQ(r.read_ints("/big/ids", &dims), ids);
  EXPECT_EQ(dims, (std::vector<std::size_t>{n / 4, 4}));
  const auto g = r.read_ints("/big/grid", &dims);
  EXPECT_EQ(dims, (std::vector<std::size_t>{300, 400}));
  ASSERT_EQ(g.size(), grid.size());
  for (std::size_t k = 0; k < g.size(); ++k) ASSERT_EQ(g[k], grid[k]) << k;
}
