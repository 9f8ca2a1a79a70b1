// The emulated board's parameter store: the NUCLEO image's params::TwoSectorStore over two
// emulated 4 KiB sectors in a host file (file_flash.hpp on semihost_file.hpp). Use:
//   static mps2::SemihostFile file;  file.open("path/on/host");   (false: no semihosting)
//   static mps2::BoardFlash flash(file, mps2::kParamSectorSize);
//   static mps2::BoardStore store(flash);                          // hal::ParamStore
#pragma once

#include <cstdint>

#include "boards/qemu-mps2-an500/file_flash.hpp"
#include "boards/qemu-mps2-an500/semihost_file.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/params/two_sector_store.hpp"
#include "hal/param_store.hpp"

namespace bf::mps2 {

inline constexpr std::uint32_t kParamSectorSize = 4096;  // the H7's are 128 KiB; a record is < 1 KiB
static_assert(params::kMaxRecord <= kParamSectorSize);

using BoardFlash = FileSectorFlash<SemihostFile>;
using BoardStore = params::TwoSectorStore<BoardFlash>;
static_assert(params::SectorFlash<BoardFlash>);
static_assert(hal::ParamStore<BoardStore>);

}  // namespace bf::mps2
