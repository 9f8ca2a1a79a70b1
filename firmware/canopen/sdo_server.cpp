#include "firmware/canopen/sdo_server.hpp"

namespace bf::canopen {

bool SdoServer::reply(hal::CanFrame& tx, std::uint8_t cs, std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
  tx = hal::CanFrame{};
  tx.id = tx_cob_id();
  tx.dlc = 8;
  tx.data[0] = cs;
  tx.data[1] = static_cast<std::uint8_t>(index & 0xFFu);
  tx.data[2] = static_cast<std::uint8_t>(index >> 8);
  tx.data[3] = sub;
  put_le(std::span<std::uint8_t>(tx.data.data() + 4, 4), value);
  return true;
}

bool SdoServer::abort(hal::CanFrame& tx, std::uint16_t index, std::uint8_t sub, Abort code) {
  ++aborts_;
  last_abort_ = code;
  return reply(tx, 0x80, index, sub, static_cast<std::uint32_t>(code));
}

bool SdoServer::upload_segment(const hal::CanFrame& rx, hal::CanFrame& tx) {
  if (state_ != State::Upload) {
    state_ = State::Idle;
    return abort(tx, index_, sub_, Abort::BadCommand);
  }
  const std::uint8_t t = static_cast<std::uint8_t>((rx.data[0] >> 4) & 1u);
  if (t != toggle_) {
    state_ = State::Idle;
    return abort(tx, index_, sub_, Abort::ToggleBit);
  }
  const std::uint32_t left = size_ - pos_;
  const std::uint32_t n = left < 7 ? left : 7u;
  const bool last = pos_ + n == size_;
  tx = hal::CanFrame{};
  tx.id = tx_cob_id();
  tx.dlc = 8;
  tx.data[0] = static_cast<std::uint8_t>((static_cast<unsigned>(t) << 4) | ((7u - n) << 1) | (last ? 1u : 0u));
  for (std::uint32_t i = 0; i < n; ++i) tx.data[1 + i] = buf_[pos_ + i];
  pos_ += n;
  toggle_ ^= 1u;
  if (last) state_ = State::Idle;
  return true;
}

bool SdoServer::poll(std::uint64_t now_ns, hal::CanFrame& tx) {
  if (state_ == State::Idle) return false;
  if (now_ns - last_ns_ <= std::uint64_t{timeout_ms_} * 1000000u) return false;
  state_ = State::Idle;
  return abort(tx, index_, sub_, Abort::Timeout);
}

}  // namespace bf::canopen
