#include "boards/qemu-mps2-an500/semihost_file.hpp"

#include "boards/cortex-m/semihost.hpp"

namespace bf::mps2 {

namespace {
constexpr std::uint32_t kModeReadWrite = 3 /* "r+b" */, kModeCreate = 7 /* "w+b" */;
}

bool SemihostFile::open(const char* path) {
  handle_ = semihost::open_file(path, kModeReadWrite);
  if (handle_ < 0) handle_ = semihost::open_file(path, kModeCreate);  // "w+b" only when missing: it truncates
  return handle_ >= 0;
}

bool SemihostFile::read_at(std::uint32_t offset, std::span<std::uint8_t> out) {
  if (handle_ < 0) return false;
  const std::int32_t len = semihost::file_length(handle_);
  if (len < 0) return false;
  std::uint32_t got = 0;
  if (offset < static_cast<std::uint32_t>(len)) {
    if (!semihost::seek_file(handle_, offset)) return false;
    got = semihost::read_file(handle_, out.data(), static_cast<std::uint32_t>(out.size()));
  }
  for (std::size_t i = got; i < out.size(); ++i) out[i] = 0xFF;  // past the end: blank flash
  return true;
}

bool SemihostFile::write_at(std::uint32_t offset, std::span<const std::uint8_t> in) {
  if (handle_ < 0) return false;
  const std::int32_t len = semihost::file_length(handle_);
  if (len < 0) return false;
  // A write past the end first fills the gap with 0xFF, so the file never holds bytes a flash
  // could not (the host would fill a sparse gap with zeros).
  static constexpr std::uint8_t kFF[32] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
                                           0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
                                           0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  std::uint32_t end = static_cast<std::uint32_t>(len);
  if (end < offset) {
    if (!semihost::seek_file(handle_, end)) return false;
    while (end < offset) {
      const std::uint32_t n = offset - end < sizeof kFF ? offset - end : static_cast<std::uint32_t>(sizeof kFF);
      if (semihost::write_file(handle_, kFF, n) != n) return false;
      end += n;
    }
  }
  if (!semihost::seek_file(handle_, offset)) return false;
  return semihost::write_file(handle_, in.data(), static_cast<std::uint32_t>(in.size())) == in.size();
}

}  // namespace bf::mps2
