// A host file through ARM semihosting (QEMU -semihosting-config enable=on,target=native), as
// the ByteFile of file_flash.hpp: the emulated board's parameter flash. The path is the host's
// (relative to QEMU's working directory). open() keeps an existing file and creates a missing
// one (empty: reads as blank flash).
#pragma once

#include <cstdint>
#include <span>

namespace bf::mps2 {

class SemihostFile {
 public:
  bool open(const char* path);
  bool is_open() const { return handle_ >= 0; }
  bool read_at(std::uint32_t offset, std::span<std::uint8_t> out);
  bool write_at(std::uint32_t offset, std::span<const std::uint8_t> in);

 private:
  int handle_ = -1;
};

}  // namespace bf::mps2
