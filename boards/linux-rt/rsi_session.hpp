// When does a robot packet belong to a new RSI session? The robot ends a session with RSI_OFF (or
// stops on a fault) and starts the next with RSI_ON; between them it sends nothing. A silence
// longer than the reconnect gap therefore starts a new session, which means for the daemon:
//   * before reading the next datagram, the RSI link is restarted, so old RSI's (<= 2.3) short
//     greeting is accepted once more instead of counted as fault 203 (rsi_missing_ipoc);
//   * the first good packet resets the cell's session state (app::restart_session) and the
//     loop statistics' packet interval;
//   * the robot's <Delay D> counter restarts at 0 with RSI_ON: the late cycles it counted in the
//     finished session are added to a total.
// Pure (time is the caller's), so the daemon's session logic is unit-tested without sockets.
#pragma once

#include <cstdint>

namespace bf::linuxrt {

class RsiSession {
 public:
  // 1 s: far above any cycle gap a running session has (the robot stops RSI after Timeout late
  // cycles, 100 x 4 ms by default), well below the time RSI_OFF + RSI_ON takes in a program.
  static constexpr std::uint64_t kReconnectGapNs = 1'000'000'000;

  explicit RsiSession(std::uint64_t gap_ns = kReconnectGapNs) : gap_ns_(gap_ns) {}

  // Before datagrams are read at t: true when the link must be restarted (first datagram ever
  // or a silence longer than the gap). Idempotent until the next good packet.
  bool restart_link_due(std::uint64_t t_ns) const { return last_ns_ == 0 || t_ns - last_ns_ > gap_ns_; }

  // A good packet at t. Returns true when it opens a new session (the first one included).
  bool on_packet(std::uint64_t t_ns) {
    const bool fresh = restart_link_due(t_ns);
    if (fresh) {
      if (sessions_ > 0) delay_done_ += delay_;
      ++sessions_;
      delay_ = 0;
    }
    last_ns_ = t_ns;
    return fresh;
  }

  // The robot's <Delay D> of that packet (cumulative since its RSI_ON).
  void on_delay(std::uint32_t d) { delay_ = d; }

  std::uint32_t sessions() const { return sessions_; }
  bool first_session() const { return sessions_ <= 1; }
  std::uint32_t delay_this_session() const { return delay_; }
  std::uint32_t delay_total() const { return delay_done_ + delay_; }
  std::uint64_t last_packet_ns() const { return last_ns_; }

 private:
  std::uint64_t gap_ns_;
  std::uint64_t last_ns_ = 0;
  std::uint32_t sessions_ = 0, delay_ = 0, delay_done_ = 0;
};

}  // namespace bf::linuxrt
