// params::SectorFlash over a byte-addressed file: the emulated board's two parameter "sectors"
// live in one host file (sector s at byte s * sector_size), so params::TwoSectorStore, the
// NUCLEO image's store, runs unchanged and a save survives a restart of the emulated board.
// Flash rules kept, so the store is exercised as on the STM32H7: erase sets a sector to 0xFF;
// program writes one aligned unit and is refused on a unit that is not erased (flash cannot
// turn 0 bits back to 1 without an erase); bytes past the end of the file read as erased (a new,
// empty file is blank flash). Portable (header-only): tests/target/file_flash_test.cpp runs it
// on an in-memory file on host and target; semihost_file.hpp is the board's file.
#pragma once

#include <array>
#include <concepts>
#include <cstdint>
#include <span>

namespace bf::mps2 {

// read_at fills out from offset (bytes past the end of the file as 0xFF); write_at writes in at
// offset (extending the file). false on an I/O error.
template <class F>
concept ByteFile = requires(F& f, std::uint32_t off, std::span<std::uint8_t> out, std::span<const std::uint8_t> in) {
  { f.read_at(off, out) } -> std::same_as<bool>;
  { f.write_at(off, in) } -> std::same_as<bool>;
};

template <ByteFile File>
class FileSectorFlash {
 public:
  static constexpr std::uint32_t kUnit = 32;  // the STM32H7's 256-bit flash word

  FileSectorFlash(File& file, std::uint32_t sector_size) : file_(file), size_(sector_size) {}

  std::uint32_t sector_size() const { return size_; }
  std::uint32_t program_unit() const { return kUnit; }

  bool erase(std::uint8_t sector) {
    if (sector > 1) return false;
    std::array<std::uint8_t, kUnit> ff{};
    ff.fill(0xFF);
    for (std::uint32_t off = 0; off < size_; off += kUnit)
      if (!file_.write_at(base(sector) + off, ff)) return false;
    return true;
  }

  bool program(std::uint8_t sector, std::uint32_t offset, std::span<const std::uint8_t> in) {
    if (sector > 1 || in.size() != kUnit || offset % kUnit != 0 || offset + kUnit > size_) return false;
    std::array<std::uint8_t, kUnit> now{};
    if (!file_.read_at(base(sector) + offset, now)) return false;
    for (const std::uint8_t b : now)
      if (b != 0xFF) return false;
    return file_.write_at(base(sector) + offset, in);
  }

  bool read(std::uint8_t sector, std::uint32_t offset, std::span<std::uint8_t> out) const {
    if (sector > 1 || offset > size_ || out.size() > size_ - offset) return false;
    return file_.read_at(base(sector) + offset, out);
  }

 private:
  std::uint32_t base(std::uint8_t sector) const { return static_cast<std::uint32_t>(sector) * size_; }
  File& file_;
  std::uint32_t size_;
};

}  // namespace bf::mps2
