// beltforced's event loop: one thread, one epoll set serving
//   the SocketCAN port of the ATI board   -> the ATI driver (samples into its FIFO)
//   the RSI UDP socket                    -> one cell step per robot packet, reply at once
//   a timerfd at the sensor poll period   -> driver requests and timeouts, RSI gap check, watchdog
//   a signalfd                            -> SIGTERM/SIGINT safe stop, SIGUSR1 statistics
// Nothing on this path allocates after start-up (ports, driver, link and cell are fixed size).
//
// Safe stop: on SIGTERM/SIGINT the next robot packet (if one comes within two cycles) is answered
// with a zero correction (and <Stop>1</Stop> unless disabled), then the daemon exits 0; it exits
// without a reply when the robot is silent.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "boards/linux-rt/loop_stats.hpp"
#include "boards/linux-rt/options.hpp"
#include "firmware/app/cell_loop.hpp"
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
  void load_parameters();
  void on_signals();
  void on_timer(std::uint64_t now);
  void on_rsi(std::uint64_t t_wake);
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
  std::optional<sensing::ati::AtiDriver<hal::SocketCanPort>> ati_;
  std::optional<rsi::RsiLink<hal::UdpLink>> link_;
  LoopStats stats_;

  sensing::ati::AtiSample sample_{};
  bool have_sample_ = false;
  std::uint64_t last_packet_ns_ = 0, next_stats_ns_ = 0;
  std::uint32_t gap_cycles_reported_ = 0;
  bool stopping_ = false, done_ = false;
  std::uint64_t stop_deadline_ns_ = 0;
  int epoll_fd_ = -1, timer_fd_ = -1, signal_fd_ = -1;
};

}  // namespace bf::linuxrt
