#include "firmware/net/can_tunnel.hpp"

namespace bf::net::cantunnel {

namespace {

constexpr std::uint32_t kExt = 1u << 31, kRtr = 1u << 30, kReserved = 1u << 29, kIdMask = 0x1FFFFFFFu;

bool id_ok(std::uint32_t id, bool extended) { return extended ? id <= kIdMask : id <= 0x7FFu; }

}  // namespace

std::size_t encode(const Header& h, std::span<const hal::CanFrame> frames, std::span<std::uint8_t> out) {
  const std::size_t len = kHeader + kFrameBytes * frames.size();
  if (frames.size() > kMaxFrames || out.size() < len) return 0;
  for (const auto& f : frames)
    if (f.dlc > 8 || !id_ok(f.id, f.extended)) return 0;
  std::uint8_t* p = out.data();
  p[0] = kVersion;
  p[1] = static_cast<std::uint8_t>(h.flags & (kFlagSessionStart | kBusStateMask));
  p[2] = static_cast<std::uint8_t>(h.seq >> 8);
  p[3] = static_cast<std::uint8_t>(h.seq);
  p[4] = static_cast<std::uint8_t>(frames.size());
  p += kHeader;
  for (const auto& f : frames) {
    const std::uint32_t w = f.id | (f.extended ? kExt : 0u) | (f.rtr ? kRtr : 0u);
    p[0] = static_cast<std::uint8_t>(w >> 24);
    p[1] = static_cast<std::uint8_t>(w >> 16);
    p[2] = static_cast<std::uint8_t>(w >> 8);
    p[3] = static_cast<std::uint8_t>(w);
    p[4] = f.dlc;
    // Bytes past dlc are sent as 0 whatever the caller left there, so the receiver's padding rule
    // holds for every frame we encode.
    for (std::size_t i = 0; i < 8; ++i) p[5 + i] = (!f.rtr && i < f.dlc) ? f.data[i] : std::uint8_t{0};
    p += kFrameBytes;
  }
  return len;
}

Malformed decode(std::span<const std::uint8_t> in, Header& h, std::span<hal::CanFrame> out) {
  if (in.size() < kHeader) return Malformed::TooShort;
  if (in[0] != kVersion) return Malformed::Version;
  if ((in[1] & ~(kFlagSessionStart | kBusStateMask)) != 0) return Malformed::Flags;
  const std::size_t n = in[4];
  if (n > kMaxFrames || n > out.size()) return Malformed::Count;
  if (in.size() != kHeader + kFrameBytes * n) return Malformed::Length;
  // Validate every frame before writing any: a malformed datagram delivers nothing.
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t* p = &in[kHeader + kFrameBytes * k];
    const std::uint32_t w = static_cast<std::uint32_t>(p[0]) << 24 | static_cast<std::uint32_t>(p[1]) << 16 |
                            static_cast<std::uint32_t>(p[2]) << 8 | p[3];
    if ((w & kReserved) != 0 || !id_ok(w & kIdMask, (w & kExt) != 0)) return Malformed::IdWord;
    if (p[4] > 8) return Malformed::Dlc;
    const std::size_t used = (w & kRtr) != 0 ? 0 : p[4];
    for (std::size_t i = used; i < 8; ++i)
      if (p[5 + i] != 0) return Malformed::Padding;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t* p = &in[kHeader + kFrameBytes * k];
    const std::uint32_t w = static_cast<std::uint32_t>(p[0]) << 24 | static_cast<std::uint32_t>(p[1]) << 16 |
                            static_cast<std::uint32_t>(p[2]) << 8 | p[3];
    hal::CanFrame& f = out[k];
    f.id = w & kIdMask;
    f.extended = (w & kExt) != 0;
    f.rtr = (w & kRtr) != 0;
    f.dlc = p[4];
    for (std::size_t i = 0; i < 8; ++i) f.data[i] = p[5 + i];
  }
  h.flags = in[1];
  h.seq = static_cast<std::uint16_t>(in[2] << 8 | in[3]);
  h.count = static_cast<std::uint8_t>(n);
  return Malformed::None;
}

SeqTracker::Verdict SeqTracker::check(const Header& h) {
  const auto diff = static_cast<std::int16_t>(static_cast<std::uint16_t>(h.seq - next_));
  if (!have_ || (h.flags & kFlagSessionStart) != 0 || diff < -kStaleWindow) {
    if (have_ && diff != 0) ++restarts;  // a SessionStart repeated in order is no restart
    have_ = true;
  } else if (diff < 0) {
    ++stale;
    return Verdict::Stale;
  } else {
    lost += static_cast<std::uint32_t>(diff);
  }
  next_ = static_cast<std::uint16_t>(h.seq + 1);
  return Verdict::Deliver;
}

}  // namespace bf::net::cantunnel
