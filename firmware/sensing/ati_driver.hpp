// Driver for an ATI F/T sensor behind a NETCANOEM board. Never blocks: the owner calls
// poll(now_ns) often (every 50-100 us is plenty); each call drains the received frames, checks
// timeouts and sends at most one request.
//
// Sequence: firmware version -> set active calibration (echo checked) -> six matrix rows (three
// frames each, in order) -> serial number -> counts per unit and unit codes (fw >= 3.7; older
// firmware: 1e6 and the configured units) -> poll SG data every poll_period. The version is read
// first because it decides which of the later requests the board answers.
//
// Every SG answer is checked (ID, DLC, standard data frame, frame 1 before frame 2, exactly one of
// each per request). A sample is delivered whole or not at all:
//   wrong DLC / format / unpaired frame  -> SensorBadFrame (counted), sample dropped
//   frame 2 before frame 1, duplicates   -> SensorFrameOrder (counted), sample dropped
//   no frame at all within the timeout   -> SensorNoAnswer (counted); after lost_after consecutive
//                                           requests without a complete answer: SensorTimeout, then
//                                           the start-up sequence is retried every restart_interval
//   critical status bit (1-7, 11, 12)    -> SensorCriticalStatus, sample delivered untrusted
//   other status bits (rising edge)      -> SensorStatusWarning (counted)
//   a gage at -32768 / +32767            -> GageSaturated, sample delivered untrusted
//   gages bit-identical for stuck_samples samples -> SensorStuck (once), untrusted until they move
// A watchdog-reset status bit means the board rebooted and fell back to calibration slot 0, so a
// driver configured for another slot re-runs its start-up.
//
// The protocol logic is AtiDriverCore (plain class, in ati_driver.cpp); AtiDriver<Port> only moves
// frames between it and any hal::CanPort, so there is no virtual call on the sample path.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "firmware/common/types.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_calibration.hpp"
#include "firmware/sensing/ati_protocol.hpp"
#include "firmware/sensing/bias.hpp"
#include "hal/can.hpp"

namespace bf::sensing::ati {

struct AtiDriverConfig {
  std::uint8_t base_id = kDefaultBaseId;
  std::uint8_t baud_code = 1;           // bus bit rate the port runs at (1 = 1 Mbit/s); bounds the poll rate
  std::uint8_t calibration_slot = 0;    // 0..15
  std::uint32_t poll_period_ns = 1'000'000;       // 1 kHz
  std::uint32_t response_timeout_ns = 2'000'000;  // per request
  std::uint8_t startup_attempts = 3;              // per start-up request before SensorStartupFailed
  std::uint16_t lost_after = 10;                  // consecutive SG requests without a complete answer
  // ... and no complete answer for this long (the cell's limits.sensor_timeout_us, set by the
  // runtime): the one sensor-timeout rule in every state, IDLE included. 0: lost_after alone.
  std::uint64_t lost_timeout_ns = 0;
  std::uint32_t stuck_samples = 200;              // identical raw gages -> SensorStuck (0 disables)
  std::uint64_t restart_interval_ns = 500'000'000;  // start-up retry after failure or loss
  UnitCodes units_before_3_7{};                     // units of a board too old to report them
  BiasCaptureConfig bias{};
};

// Bus time of one SG sample (0-byte request, 8-byte and 6-byte responses) with worst-case bit
// stuffing: 305 bits. The configured poll period must leave at least that much time.
inline constexpr std::uint32_t kSgSampleBitsWorstCase = 305;
constexpr std::uint64_t min_poll_period_ns(std::uint8_t baud_code) {
  return std::uint64_t{kSgSampleBitsWorstCase} * 1'000'000'000u / bit_rate_of(baud_code);
}
// False (the caller raises InvalidParameter) for out-of-range fields or a rate the bus cannot carry.
bool validate(const AtiDriverConfig& cfg);

// Commissioning -> Commissioned: a new base ID / bit rate was acknowledged by the board; it takes
// effect at the board's next power-up, so the driver stops and waits for a restart with the new config.
enum class AtiState : std::uint8_t { Idle, Startup, Running, Lost, Failed, Commissioning, Commissioned };

struct AtiSample {
  Wrench6 wrench{};         // sensor frame, N and N*m (Q15.16), bias subtracted
  RawGages gages{};         // sg0..sg5 in gage order
  std::uint16_t status = 0;
  std::uint64_t t_ns = 0;   // poll time at which frame 2 was taken from the port
  std::uint32_t seq = 0;    // counts delivered samples
  bool trusted = false;     // false: critical status, saturation or stuck
  bool tared = false;       // a captured bias (not zero) was subtracted
};

struct AtiDriverStats {
  std::uint32_t requests = 0, samples = 0, untrusted = 0, dropped = 0, startups = 0, fifo_overruns = 0;
};

struct BoardInfo {
  FirmwareVersion version{};
  std::array<char, 9> serial{};  // 8 ASCII + NUL
  CountsPerUnit counts{};
  UnitCodes units{};
};

class AtiDriverCore {
 public:
  AtiDriverCore(const AtiDriverConfig& cfg, FaultLog& log) : cfg_(cfg), log_(log) {}

  // Begins (or restarts) the start-up sequence. Refused (Failed + InvalidParameter) for a bad config.
  void start(std::uint64_t now_ns);
  void on_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  // Timeouts and scheduling. Returns true with a frame to send when one is due.
  bool next_tx(std::uint64_t now_ns, hal::CanFrame& out);
  // The port refused the frame from next_tx: it is offered again on the next call.
  void tx_refused();

  // Oldest undelivered sample (FIFO of kFifo; overruns drop the oldest and are counted).
  bool pop(AtiSample& out);

  // Programs a new base ID (0..0x7F) and baud code (0..15) into the board (opcodes 0xD, 0xE, each
  // acknowledged with a 0-byte frame). Refused (false, InvalidParameter) for out-of-range values or
  // while a start-up runs. The board keeps answering on the old ID until it is power-cycled.
  bool commission(std::uint8_t new_base, std::uint8_t new_baud, std::uint64_t now_ns);

  TareResult tare(bool in_contact);
  bool tare_busy() const { return capture_.busy(); }
  const GageBias& bias() const { return bias_; }
  void set_bias(const GageBias& b);  // e.g. restored from storage; entries are clamped to the gage range

  AtiState state() const { return state_; }
  const BoardInfo& board() const { return board_; }
  const Calibration& calibration() const { return cal_; }
  const AtiDriverStats& stats() const { return stats_; }
  const AtiDriverConfig& config() const { return cfg_; }
  // The one setting taken while running (the cell's sensor timeout): no restart needed.
  void set_lost_timeout_ns(std::uint64_t ns) { cfg_.lost_timeout_ns = ns; }

  static constexpr std::size_t kFifo = 8;

 private:
  enum class Step : std::uint8_t { Version, SetCal, Matrix0, Matrix5 = Matrix0 + 5, Serial, Counts, Units, Done,
                                   SetBase, SetBaud, Commissioned };
  void begin_step(Step s);
  void advance_step(std::uint64_t now_ns);
  void fail_attempt(std::uint64_t now_ns);
  void on_startup_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  void on_sg_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  void end_transaction(std::uint64_t now_ns);
  void deliver(std::uint64_t now_ns);
  void enter_running(std::uint64_t now_ns);
  void push(const AtiSample& s);
  hal::CanFrame step_request() const;

  AtiDriverConfig cfg_;
  FaultLog& log_;
  AtiState state_ = AtiState::Idle;

  // start-up
  Step step_ = Step::Version;
  std::uint8_t attempts_ = 0;
  std::uint8_t frames_got_ = 0;  // frames of the current multi-frame answer
  std::uint8_t new_base_ = 0, new_baud_ = 0;  // commissioning targets
  RawCalibration raw_cal_{};
  BoardInfo board_{};
  Calibration cal_{};

  // request bookkeeping (start-up and SG)
  bool want_send_ = false;
  bool outstanding_ = false;
  std::uint64_t sent_at_ = 0;
  std::uint64_t next_poll_ = 0;
  std::uint64_t restart_at_ = 0;

  // the SG transaction in flight
  bool have_f1_ = false, have_f2_ = false, poisoned_ = false;
  SgFrame1 f1_{};
  SgFrame2 f2_{};
  std::uint16_t consecutive_failures_ = 0;
  std::uint64_t last_answer_ns_ = 0;  // last complete SG answer (or entering Running)
  std::uint16_t prev_warn_ = 0;
  bool prev_watchdog_ = false;
  RawGages prev_gages_{};
  std::uint32_t same_count_ = 0;
  bool stuck_ = false;

  GageBias bias_{};
  BiasCapture capture_{};

  std::array<AtiSample, kFifo> fifo_{};
  std::size_t head_ = 0, count_ = 0;
  AtiDriverStats stats_{};
};

template <hal::CanPort Port>
class AtiDriver {
 public:
  AtiDriver(Port& port, const AtiDriverConfig& cfg, FaultLog& log) : port_(port), log_(log), core_(cfg, log) {}

  void start(std::uint64_t now_ns) {
    const hal::CanFilter filter = base_filter(core_.config().base_id);
    // A port that keeps its old filters still delivers the sensor's frames (the core checks every
    // ID): counted, not fatal.
    if (port_.set_filters(std::span<const hal::CanFilter>(&filter, 1)) != hal::IoResult::Ok) ++filter_failures_;
    core_.start(now_ns);
  }
  std::uint32_t filter_failures() const { return filter_failures_; }

  // Bounded work per call: at most kMaxRxPerPoll frames, one transmission.
  void poll(std::uint64_t now_ns) {
    hal::CanFrame f;
    for (int i = 0; i < kMaxRxPerPoll && port_.receive(f) == hal::IoResult::Ok; ++i) core_.on_frame(f, now_ns);
    hal::CanFrame tx;
    if (core_.next_tx(now_ns, tx) && port_.send(tx) != hal::IoResult::Ok) core_.tx_refused();
    const bool bus_off = port_.status().state == hal::CanBusState::BusOff;
    if (bus_off && !bus_off_) log_.raise(Fault::CanBusOff);
    bus_off_ = bus_off;
  }

  bool pop(AtiSample& out) { return core_.pop(out); }
  TareResult tare(bool in_contact) { return core_.tare(in_contact); }
  AtiDriverCore& core() { return core_; }
  const AtiDriverCore& core() const { return core_; }

  static constexpr int kMaxRxPerPoll = 32;

 private:
  std::uint32_t filter_failures_ = 0;
  Port& port_;
  FaultLog& log_;
  AtiDriverCore core_;
  bool bus_off_ = false;
};

}  // namespace bf::sensing::ati
