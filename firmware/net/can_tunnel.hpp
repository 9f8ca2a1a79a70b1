// CAN frames tunnelled in UDP datagrams: the wire format between the emulated board (QEMU
// mps2-an500 has no CAN controller) and the host's bridge/tools. docs/emulated-mcu.md has the
// table. Portable, no heap; the same code encodes and decodes on the board and on the host.
//
// Datagram (version 1), every field big-endian:
//   offset 0  u8   version          1
//   offset 1  u8   flags            bit 0 = SessionStart (the sender's first datagram since it
//                                   started: the receiver takes its sequence as the new origin);
//                                   bits 1..2 = bus state (BusState below): from the bridge, the
//                                   state of the bus it emulates, as a controller reports it; from
//                                   a client, a request to put the bus in that state (a test's
//                                   fault injection); 0 = not reported;
//                                   bits 3..7 reserved, 0
//   offset 2  u16  sequence         +1 per datagram per sender (wraps); counts lost datagrams
//   offset 4  u8   count N          0..kMaxFrames; 0 = keep-alive (tells the receiver who we are)
//   offset 5  N x 13 bytes, per frame:
//             u32  id word          bit 31 extended, bit 30 RTR, bit 29 reserved 0, bits 28..0 id
//                                   (standard frames: id <= 0x7FF)
//             u8   dlc              0..8
//             u8[8] data            bytes at and after dlc are 0 (all 8 for RTR)
// The length must be exactly 5 + 13 N (at most kMaxDatagram = 213 bytes). A datagram that breaks
// any rule is malformed: it is dropped whole (no frame of it is delivered) and counted by kind.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/can.hpp"

namespace bf::net::cantunnel {

inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::uint8_t kFlagSessionStart = 0x01;
inline constexpr std::uint8_t kBusStateShift = 1, kBusStateMask = 0x06;

// The bus state field of the flags (bits 1..2).
enum class BusState : std::uint8_t { NotReported = 0, ErrorActive = 1, ErrorPassive = 2, BusOff = 3 };
constexpr BusState bus_state_of(std::uint8_t flags) { return static_cast<BusState>((flags & kBusStateMask) >> kBusStateShift); }
constexpr std::uint8_t with_bus_state(std::uint8_t flags, BusState s) {
  return static_cast<std::uint8_t>((flags & ~kBusStateMask) | (static_cast<std::uint8_t>(s) << kBusStateShift));
}
inline constexpr std::size_t kHeader = 5, kFrameBytes = 13, kMaxFrames = 16;
inline constexpr std::size_t kMaxDatagram = kHeader + kFrameBytes * kMaxFrames;  // 213

enum class [[nodiscard]] Malformed : std::uint8_t {
  None = 0,
  TooShort,  // fewer bytes than the header
  Version,   // not kVersion
  Flags,     // a reserved flag bit set
  Count,     // N > kMaxFrames
  Length,    // length != 5 + 13 N
  IdWord,    // reserved bit 29 set, or a standard id > 0x7FF
  Dlc,       // dlc > 8
  Padding,   // a data byte at or after dlc (or any, for RTR) not 0
};
inline constexpr std::size_t kMalformedKinds = 9;

struct Header {
  std::uint8_t flags = 0;
  std::uint16_t seq = 0;
  std::uint8_t count = 0;
};

// Writes a datagram of frames (at most kMaxFrames) into out: its length, 0 when there are too
// many frames, out is too small, or a frame is not encodable (dlc > 8, id out of range).
std::size_t encode(const Header& h, std::span<const hal::CanFrame> frames, std::span<std::uint8_t> out);

// Checks the whole datagram, then writes its frames into out (which must hold kMaxFrames, or at
// least N). Returns Malformed::None and fills h, or the first rule broken (out untouched then).
Malformed decode(std::span<const std::uint8_t> in, Header& h, std::span<hal::CanFrame> out);

// Per-sender sequence check. A datagram is delivered unless it is a duplicate or arrives late
// (sequence at most kStaleWindow behind the next expected one); a gap counts the datagrams lost;
// a jump farther back than the window, a SessionStart flag or the first datagram seen starts a
// new origin (the peer restarted).
class SeqTracker {
 public:
  static constexpr std::int32_t kStaleWindow = 8;
  enum class Verdict : std::uint8_t { Deliver, Stale };
  Verdict check(const Header& h);
  void reset() { have_ = false; }

  std::uint32_t lost = 0;      // datagrams never seen (sum of forward gaps)
  std::uint32_t stale = 0;     // duplicates / late arrivals, dropped
  std::uint32_t restarts = 0;  // new origins after the first

 private:
  bool have_ = false;
  std::uint16_t next_ = 0;
};

}  // namespace bf::net::cantunnel
