// beltforced's event loop: one thread, one epoll set serving
//   the SocketCAN port (shared bus)       -> each frame to the CANopen parameter node (NMT, SDO:
//                                            parameters, commands, store) or else the ATI driver
//   the RSI UDP socket                    -> one cell step per robot packet, reply at once
//   the tick at the sensor poll period    -> driver requests and timeouts, node timers (heartbeat,
//     (epoll timeout, tick_schedule.hpp)     telemetry TPDOs, EMCY), RSI gap check, watchdog
//   a signalfd                            -> SIGTERM/SIGINT safe stop, SIGUSR1 statistics
// Nothing on this path allocates after start-up (ports, driver, link and cell are fixed size).
//
// Safe stop: on SIGTERM/SIGINT the next robot packet (if one comes within 250 ms) is answered
// with a zero correction (and <Stop>1</Stop> unless disabled), then the daemon exits 0; it exits
// without a reply when the robot is silent.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "boards/linux-rt/loop_stats.hpp"
#include "boards/linux-rt/options.hpp"
#include "boards/linux-rt/tick_schedule.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/params/param_node.hpp"
#include "firmware/params/param_set.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "hal/linux/file_param_store.hpp"
#include "hal/linux/linux_watchdog.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_port.hpp"
#include "hal/linux/udp_link.hpp"

namespace bf::linuxrt {

class Daemon;

// The parameter node's view of the cell (params::CellLink): commands in, status out.
struct CellGlue {
  Daemon* d = nullptr;
  bool command(const app::Command& cmd);
  params::CellStatus status() const;
};
static_assert(params::CellLink<CellGlue>);

class Daemon {
 public:
  explicit Daemon(const Options& o);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Opens everything; false (with a message on stderr) when the daemon cannot run.
  bool start();
  // Serves until a safe stop; returns the process exit code.
  int run();

  const LoopTelemetry& telemetry() const { return stats_.telemetry(); }

 private:
  friend struct CellGlue;
  bool apply_parameters(const params::ParamSet& p, bool first);
  void pump_can(std::uint64_t now);
  void on_signals();
  void on_timer(std::uint64_t now);
  void on_rsi(std::uint64_t t_wake);
  void on_new_session(rsi::SessionTrigger why);
  rsi::SessionConfig session_config() const;
  void print_status() const;

  Options opt_;
  hal::MonotonicClock clock_;
  params::ParamSet params_ = params::default_param_set();
  app::CellModel model_{};
  sensing::GravityModel gravity_{};
  app::CellLoopState cell_{};
  hal::SocketCanPort can_;
  hal::UdpLink udp_;
  hal::FileParamStore store_;
  hal::LinuxWatchdog watchdog_;
  sensing::ati::AtiDriverConfig ati_cfg_{};
  std::optional<sensing::ati::AtiDriverCore> ati_;
  CellGlue glue_{this};
  std::optional<params::ParamNode<hal::SocketCanPort, hal::FileParamStore, CellGlue>> node_;
  std::uint32_t applied_generation_ = 0;
  hal::CanStatus last_can_{};
  app::CellOutputs last_out_{};
  q16 correction_mm_{};  // along the force axis, this session
  std::optional<rsi::RsiLink<hal::UdpLink>> link_;
  LoopStats stats_;

  sensing::ati::AtiSample sample_{};
  bool have_sample_ = false;
  std::uint64_t last_packet_ns_ = 0, next_stats_ns_ = 0;
  std::uint32_t gap_cycles_reported_ = 0;
  bool stopping_ = false, done_ = false;
  std::uint64_t stop_deadline_ns_ = 0;
  TickSchedule tick_{};
  Fault last_latched_ = Fault::None;
  int epoll_fd_ = -1, signal_fd_ = -1;
};

}  // namespace bf::linuxrt
