// Overrun accounting of the daemon's RSI cycle, fixed size (no heap), readable at run time.
//   reply latency  = datagram readable (epoll wake) -> reply sent: the coprocessor's share of the
//                    robot's answer deadline. Above the budget it is a late cycle.
//   packet interval = between consecutive robot packets: more than 1.5 cycles is a gap (the robot,
//                    network or our scheduling lost a cycle); missed_cycles estimates how many.
// LoopTelemetry is a plain struct so the CAN telemetry can ship it as it is.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace bf::linuxrt {

// Upper bin edges in microseconds; the last bin is open.
inline constexpr std::array<std::uint32_t, 11> kLatencyEdgesUs{10, 20, 50, 100, 200, 500, 1000, 2000, 4000, 12000, UINT32_MAX};

struct LoopTelemetry {
  std::uint32_t cycles = 0;            // replies sent
  std::uint32_t late_replies = 0;      // reply latency above the budget
  std::uint32_t gaps = 0;              // packet interval above 1.5 cycles
  std::uint32_t missed_cycles = 0;     // cycles estimated lost in those gaps
  std::uint32_t latency_last_us = 0, latency_max_us = 0;
  std::uint32_t interval_min_us = UINT32_MAX, interval_max_us = 0;
  std::uint64_t latency_sum_us = 0;
  std::array<std::uint32_t, kLatencyEdgesUs.size()> histogram{};  // reply latency counts per bin
};

class LoopStats {
 public:
  LoopStats(std::uint32_t cycle_us, std::uint32_t budget_us) : cycle_us_(cycle_us), budget_us_(budget_us) {}

  void record_reply(std::uint64_t latency_ns);
  void record_packet(std::uint64_t t_ns);  // arrival (epoll wake) of a robot packet
  void new_session() { have_last_ = false; }

  const LoopTelemetry& telemetry() const { return t_; }
  // Smallest bin edge below which at least fraction q of the replies fell (an upper bound).
  std::uint32_t percentile_us(double q) const;
  // The multi-line report (SIGUSR1, the periodic status, the final figures) written into `out`
  // (NUL-terminated, cut to fit): no allocation, it runs on the real-time thread. kReportBytes holds it.
  static constexpr std::size_t kReportBytes = 1024;
  std::size_t report(std::span<char> out) const;

 private:
  std::uint32_t cycle_us_, budget_us_;
  LoopTelemetry t_{};
  std::uint64_t last_packet_ns_ = 0;
  bool have_last_ = false;
};

}  // namespace bf::linuxrt
