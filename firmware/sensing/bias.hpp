// Tare: the host-side bias of the six raw strain gages. The NETCANOEM has no bias command, so the
// driver captures the mean of N raw samples on command and subtracts it before the matrix.
//
// The bias keeps 8 fraction bits (raw gage counts in Q23.8, int32): the mean of N samples has
// sub-count resolution, and dropping it would leave up to half a count (~5 mN on a Mini45 force
// axis) of offset. Refused while the caller reports contact: a tare under load would hide it.
#pragma once

#include <array>
#include <cstdint>

namespace bf::sensing {

using RawGages = std::array<std::int16_t, 6>;

inline constexpr int kBiasFracBits = 8;

struct GageBias {
  std::array<std::int32_t, 6> q8{};  // gage counts * 2^8
  bool captured = false;             // false: zero bias, never tared
};

struct BiasCaptureConfig {
  std::uint32_t samples = 256;  // 1 .. kMaxSamples; 256 at 1 kHz = 0.26 s
};
inline constexpr std::uint32_t kMaxBiasSamples = 65536;

enum class [[nodiscard]] TareResult : std::uint8_t { Started, RefusedInContact, RefusedBusy, RefusedNotReady, InvalidConfig };

class BiasCapture {
 public:
  TareResult start(const BiasCaptureConfig& cfg, bool in_contact);
  // Feeds one trustworthy raw sample. Returns true when this sample completed the capture; the
  // mean (rounded to nearest, ties away from zero) is then written to `out`.
  bool add(const RawGages& g, GageBias& out);
  void cancel() { active_ = false; }
  bool busy() const { return active_; }
  std::uint32_t collected() const { return n_; }

 private:
  std::array<std::int64_t, 6> sum_{};
  std::uint32_t n_ = 0, target_ = 0;
  bool active_ = false;
};

}  // namespace bf::sensing
