#include "hal/virtual/virtual_param_store.hpp"

#include <algorithm>

namespace bf::hal {

std::int32_t VirtualParamStore::load(std::span<std::uint8_t> out) const {
  if (unreadable_ || len_ > out.size()) return -1;
  std::copy_n(bytes_.begin(), len_, out.begin());
  return static_cast<std::int32_t>(len_);
}

IoResult VirtualParamStore::save(std::span<const std::uint8_t> rec) {
  if (rec.size() > kCapacity || fail_saves_ != 0) {
    if (fail_saves_ != 0) --fail_saves_;
    ++saves_failed_;
    return IoResult::Error;
  }
  if (cut_armed_) {
    cut_armed_ = false;
    ++saves_failed_;
    if (torn_) {
      const std::size_t k = std::min(cut_at_, rec.size());
      std::copy_n(rec.begin(), k, bytes_.begin());
      std::fill(bytes_.begin() + static_cast<std::ptrdiff_t>(k), bytes_.begin() + static_cast<std::ptrdiff_t>(rec.size()),
                std::uint8_t{0xFF});
      len_ = rec.size();
    }
    return IoResult::Error;
  }
  std::copy(rec.begin(), rec.end(), bytes_.begin());
  len_ = rec.size();
  ++saves_ok_;
  return IoResult::Ok;
}

bool VirtualParamStore::corrupt(std::size_t offset, std::uint8_t xor_mask) {
  if (offset >= len_) return false;
  bytes_[offset] = static_cast<std::uint8_t>(bytes_[offset] ^ xor_mask);
  return true;
}

}  // namespace bf::hal
