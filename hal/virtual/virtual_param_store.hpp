// In-memory parameter store with the failure modes of real storage, for firmware/params tests.
// Default behaviour is the contract's: a save is atomic (old or new record, never a mix).
// Hooks:
//   fail_next_saves(n)          the next n saves return Error and change nothing (full disk, flash
//                               program error).
//   cut_power_in_next_save(k)   the next save loses power after k bytes of the new record were
//                               written: it returns Error; atomic mode keeps the old record, torn
//                               mode (set_torn_writes(true): a single flash sector, erased then
//                               programmed) leaves the first k new bytes followed by 0xFF.
//   corrupt(offset, xor_mask)   flips stored bits (retention loss), visible to the next load().
//   set_unreadable(true)        load() reports -1 (read error).
// No heap; capacity kCapacity bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/param_store.hpp"

namespace bf::hal {

class VirtualParamStore {
 public:
  static constexpr std::size_t kCapacity = 4096;

  std::int32_t load(std::span<std::uint8_t> out) const;
  IoResult save(std::span<const std::uint8_t> rec);

  void fail_next_saves(std::uint32_t n) { fail_saves_ = n; }
  void cut_power_in_next_save(std::size_t bytes_written) { cut_at_ = bytes_written; cut_armed_ = true; }
  void set_torn_writes(bool torn) { torn_ = torn; }
  bool corrupt(std::size_t offset, std::uint8_t xor_mask);
  void set_unreadable(bool u) { unreadable_ = u; }
  void erase() { len_ = 0; }

  std::span<const std::uint8_t> stored() const { return {bytes_.data(), len_}; }
  std::uint32_t saves_ok() const { return saves_ok_; }
  std::uint32_t saves_failed() const { return saves_failed_; }

 private:
  std::array<std::uint8_t, kCapacity> bytes_{};
  std::size_t len_ = 0;
  std::uint32_t fail_saves_ = 0, saves_ok_ = 0, saves_failed_ = 0;
  std::size_t cut_at_ = 0;
  bool cut_armed_ = false, torn_ = false, unreadable_ = false;
};
static_assert(ParamStore<VirtualParamStore>);

}  // namespace bf::hal
