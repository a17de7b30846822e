#include "core/atomic_file.h"

#include "core/error.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ss {

namespace {

std::string parent_dir(const std::string& path) {
  const std::filesystem::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

void sync_dir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;  // best effort: the rename itself has happened
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  auto fail = [&](const std::string& what, int err) {
    ::unlink(tmp.c_str());
    throw RuntimeError("cannot write '" + path + "': " + what + ": " + std::strerror(err) +
                       (err == ENOSPC ? " (the disk is full; the previous file, if any, is intact)" : ""));
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail("it is a directory", EISDIR);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create " + tmp, errno);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail("write failed", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("fsync failed", err);
  }
  if (::close(fd) != 0) fail("close failed", errno);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename of " + tmp + " failed", errno);
  sync_dir(parent_dir(path));
}

std::string read_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw RuntimeError(what + " '" + path + "' is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RuntimeError("cannot open " + what + " '" + path + "': " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw RuntimeError("cannot read " + what + " '" + path + "'");
  return s.str();
}

std::uint64_t fnv1a64(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

void check_writable(const std::string& path, std::uintmax_t bytes, const std::string& option,
                    const std::string& what) {
  auto fail = [&](const std::string& why) { throw ConfigError(option, "", "'" + path + "'", why); };
  if (path.empty()) fail("an empty file name");
  if (path.find('\0') != std::string::npos) fail("a file name with a NUL character");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    fail("is a directory: give the " + what + "'s file name, e.g. " +
         (std::filesystem::path(path) / "run.h5").string());
  const std::string dir = parent_dir(path);
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir, ec))
    fail("its folder '" + dir + "' does not exist and cannot be created");
  // A probe file: the folder takes new files (permissions, a read-only file system).
  const std::string probe = path + ".probe";
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0 && errno != EEXIST)
    fail("cannot create files in '" + dir + "': " + std::strerror(errno));
  if (fd >= 0) {
    ::close(fd);
    ::unlink(probe.c_str());
  }
  const auto sp = std::filesystem::space(dir, ec);
  if (!ec && sp.available < bytes) {
    std::ostringstream m;
    m << "the file system of '" << dir << "' has " << sp.available / 1024 << " KiB free, less than "
      << "the " << bytes / 1024 << " KiB the " << what << " needs";
    fail(m.str());
  }
}

}  // namespace ss
