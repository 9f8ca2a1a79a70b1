#include "hal/linux/file_param_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <limits>

namespace bf::hal {

namespace {
std::string why(const std::string& what, int e) { return what + ": " + std::strerror(e); }

bool write_all(int fd, const std::uint8_t* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

std::string dir_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}
}  // namespace

std::int32_t FileParamStore::load(std::span<std::uint8_t> out) const {
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return 0;  // never saved: empty store
    error_ = why("open " + path_, errno);
    return -1;
  }
  struct stat st{};
  if (fstat(fd, &st) < 0 || st.st_size < 0 || static_cast<std::uint64_t>(st.st_size) > out.size() ||
      st.st_size > std::numeric_limits<std::int32_t>::max()) {
    error_ = path_ + ": larger than the record buffer or unreadable";
    ::close(fd);
    return -1;
  }
  std::size_t got = 0;
  const auto want = static_cast<std::size_t>(st.st_size);
  while (got < want) {
    const ssize_t r = ::read(fd, out.data() + got, want - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      error_ = why("read " + path_, r < 0 ? errno : EIO);
      ::close(fd);
      return -1;
    }
    got += static_cast<std::size_t>(r);
  }
  ::close(fd);
  return static_cast<std::int32_t>(got);
}

IoResult FileParamStore::save(std::span<const std::uint8_t> rec) {
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    error_ = why("create " + tmp, errno);
    return IoResult::Error;
  }
  if (!write_all(fd, rec.data(), rec.size()) || ::fsync(fd) < 0) {
    error_ = why("write " + tmp, errno);
    ::close(fd);
    ::unlink(tmp.c_str());
    return IoResult::Error;
  }
  if (::close(fd) < 0) {
    error_ = why("close " + tmp, errno);
    ::unlink(tmp.c_str());
    return IoResult::Error;
  }
  if (::rename(tmp.c_str(), path_.c_str()) < 0) {
    error_ = why("rename " + tmp + " -> " + path_, errno);
    ::unlink(tmp.c_str());
    return IoResult::Error;
  }
  const int dfd = ::open(dir_of(path_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0 || ::fsync(dfd) < 0) {
    error_ = why("fsync directory of " + path_, errno);
    if (dfd >= 0) ::close(dfd);
    return IoResult::Error;  // the new record is in place but may not survive a power cut
  }
  ::close(dfd);
  error_.clear();
  return IoResult::Ok;
}

}  // namespace bf::hal
