// Emulator of an ATI F/T sensor behind a NETCANOEM board (manual 9610-05-1030, section 7): answers
// on any hal::CanPort (hal/virtual VirtualCanBus in tests, SocketCAN via `beltforce sim sensor`)
// exactly as the board does: response frame order and DLCs, big-endian payloads, base ID and bit
// rate changes that wait for a power cycle, a Reset that sends nothing and reverts the active
// calibration to slot 0, undefined or response-only opcodes ignored, and on the SG ID (shared by
// request and frame 1) only a 0-byte frame taken as a request.
//
// The wrench comes from the caller (a callback of time: contact force, tool gravity, ...). The
// emulator turns it into raw gages through the inverse of the active slot's calibration matrix and
// adds what a real gage bridge adds: a zero offset (what a tare removes), a linear zero drift,
// Gaussian noise (seeded, reproducible), rounding, and saturation at -32768 / +32767.
//
// Bus timing (optional, on by default): a response is due after the request's own bus time, a
// device turnaround and its frames' bus time at the configured bit rate, with exact bit stuffing;
// frames of consecutive answers queue behind each other, as on a real bus.
//
// Fault injection (faults()): no answer, wrong DLC, swapped SG frames, frame 2 missing, status bits,
// a saturated gage, frozen gages.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "firmware/sensing/ati_protocol.hpp"
#include "hal/can.hpp"

namespace bf::emulators {

using WrenchSi = std::array<double, 6>;  // Fx, Fy, Fz (N), Tx, Ty, Tz (N*m), sensor frame
using WrenchModel = std::function<WrenchSi(double t_s)>;
using MatrixF = std::array<std::array<float, 6>, 6>;  // [axis][gage], counts out per gage count

// Mini45-like calibration (ATI's hexapod pattern, scaled so each rated load - 290, 290, 580 N and
// 10, 10, 10 N*m - needs about 20000 counts on its largest gage; CpF = CpT = 1e6). Invertible,
// condition number ~ 3 on the force block.
MatrixF mini45_matrix();

struct AtiCalibrationSlot {
  bool calibrated = false;  // an uncalibrated active slot sets status bit 6 (bad calibration)
  MatrixF matrix{};
  std::uint32_t counts_force = 1'000'000, counts_torque = 1'000'000;
  std::uint8_t force_unit = 2, torque_unit = 3;  // N, N*m
};

struct AtiEmulatorConfig {
  std::uint8_t base_id = sensing::ati::kDefaultBaseId;      // at power-up
  std::uint8_t baud_code = 1;                               // at power-up (1 = 1 Mbit/s)
  std::string serial = "FT24018A";                          // 8 ASCII characters
  sensing::ati::FirmwareVersion firmware{3, 8, 12};
  // Slot 0: the Mini45 calibration in N, N*m. Slot 1: the same sensor in lbf, lbf-in.
  std::array<AtiCalibrationSlot, 16> slots = default_slots();
  std::array<double, 6> gage_offset{120.0, -340.0, 55.0, 410.0, -75.0, 230.0};  // counts at zero load
  std::array<double, 6> drift_counts_per_s{};
  double noise_rms_counts = 1.5;
  std::uint64_t seed = 1;
  bool model_bus_timing = true;
  std::uint32_t turnaround_ns = 100'000;  // undocumented; 0.1 ms assumed

  static std::array<AtiCalibrationSlot, 16> default_slots();
};

struct AtiFaultInjection {
  static constexpr std::uint32_t kForever = UINT32_MAX;
  std::uint32_t no_answer = 0;    // next N requests (any opcode) unanswered
  std::uint32_t wrong_dlc = 0;    // next N SG answers: frame 2 with DLC 5
  std::uint32_t swap_frames = 0;  // next N SG answers: frame 2 sent before frame 1
  std::uint32_t drop_frame2 = 0;  // next N SG answers: frame 1 only
  std::uint16_t status_bits = 0;  // ORed into every SG status word (bit 15 added, as the board does)
  int saturate_gage = -1;         // gage index held at +32767, -1 none
  bool stuck = false;             // gages frozen at their last values
};

struct AtiEmulatorStats {
  std::uint32_t requests = 0, sg_answers = 0, ignored = 0, resets = 0;
};

class AtiSensorEmulator {
 public:
  AtiSensorEmulator(AtiEmulatorConfig cfg, WrenchModel model);

  // One frame seen on the bus at now_ns (frames not addressed to this board are ignored).
  void on_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  // The next response whose bus time has come, if any.
  bool next_due(std::uint64_t now_ns, hal::CanFrame& out);

  template <hal::CanPort Port>
  void pump(Port& port, std::uint64_t now_ns) {
    hal::CanFrame f;
    while (port.receive(f) == hal::IoResult::Ok) on_frame(f, now_ns);
    while (next_due(now_ns, f))
      if (port.send(f) != hal::IoResult::Ok) {
        pending_.push_front({now_ns, f});  // bus busy: offered again next time
        break;
      }
  }

  // Power off/on: applies a pending base ID / baud code, active slot 0, queued answers lost.
  void power_cycle();

  AtiFaultInjection& faults() { return faults_; }
  const AtiEmulatorStats& stats() const { return stats_; }
  std::uint8_t base_id() const { return base_; }
  std::uint8_t baud_code() const { return baud_; }
  std::uint8_t pending_base_id() const { return pending_base_; }
  std::uint8_t pending_baud_code() const { return pending_baud_; }
  std::uint8_t active_slot() const { return slot_; }
  const std::array<std::int16_t, 6>& last_gages() const { return last_gages_; }
  // The gages the emulator would produce for `w` without noise, offset or drift (test oracle).
  std::array<double, 6> ideal_gages(const WrenchSi& w) const;

  // Bits of a classic 11-bit data frame on the wire, bit stuffing included (SOF to IFS).
  static std::uint32_t frame_bits(const hal::CanFrame& f);

 private:
  void answer_sg(std::uint64_t now_ns);
  void queue(std::uint64_t now_ns, const hal::CanFrame& request, std::initializer_list<hal::CanFrame> frames);
  hal::CanFrame frame(sensing::ati::Op op, std::uint8_t dlc) const;
  void rebuild_inverse();

  AtiEmulatorConfig cfg_;
  WrenchModel model_;
  std::uint8_t base_, baud_, pending_base_, pending_baud_, slot_ = 0;
  Eigen::Matrix<double, 6, 6> inverse_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  std::array<std::int16_t, 6> last_gages_{};
  bool have_last_ = false;
  struct Pending {
    std::uint64_t due_ns;
    hal::CanFrame frame;
  };
  std::deque<Pending> pending_;
  std::uint64_t bus_free_ns_ = 0;
  AtiFaultInjection faults_{};
  AtiEmulatorStats stats_{};
};

}  // namespace bf::emulators
