// libFuzzer: the ATI NETCANOEM driver (firmware/sensing/ati_driver.hpp: start-up sequence,
// calibration decoding, SG sample pairing and checks, timeouts, restarts) with the decoder
// (ati_protocol.hpp, ati_calibration.hpp) behind it, fed frame sequences on a virtual clock: what
// a sensor board, a broken one or any other node on the bus could send.
//
// Input: up to 64 records of 10 bytes (a shorter tail and further records are ignored: the
// start-up takes 24 frames, the rest are samples; the cap keeps the target fast):
//   [0] bits 0-3 the opcode (ID = base << 4 | opcode), bit 4 RTR, bit 5 another board's base
//       (0x21), bits 6-7 the clock advance before it (0, 100 us, 1 ms, 3 ms: beyond the timeout)
//   [1] bits 0-3 DLC (above 8: 8), bit 4 the frame waits with the next ones (up to 8) before the
//       driver polls, bit 5 toggles the port's bus-off state, bit 6 asks for a tare (bit 7: in contact)
//   [2..9] the data bytes
// Driver configuration: the defaults, with short limits so the fuzzer reaches them
// (lost_after 3, stuck_samples 4, startup_attempts 2, restart_interval 20 ms, bias 4 samples).
// Invariants after every poll (a break is a crash):
//   * a sample delivered as trusted has no critical status bit, no gage at -32768/+32767, a
//     wrench not at the Q15.16 limits (saturation there is a broken calibration, never a load:
//     docs/ati-sensor.md) and equal to the calibration applied to its gages (with the bias of
//     its time); samples come in
//     sequence, stamped no later than now;
//   * faults are latched as documented (docs/ati-sensor.md, faults.hpp): a critical status or a
//     saturated gage gives an untrusted sample and a latched fault; Lost only after 101
//     SensorTimeout, Failed only after 106 SensorStartupFailed (or 401 for a bad configuration);
//     a latched fault never changes; Running only with a valid calibration.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "firmware/sensing/ati_driver.hpp"

namespace {

using namespace bf;
using namespace bf::sensing;
using namespace bf::sensing::ati;
using hal::CanFrame;

struct Port {
  std::array<CanFrame, 8> q{};
  std::size_t n = 0, head = 0;
  bool bus_off = false;
  hal::IoResult send(const CanFrame& f) {
    if (f.extended || f.dlc > 8 || base_of(f.id) != kDefaultBaseId) __builtin_trap();  // the driver asks its board only
    return hal::IoResult::Ok;
  }
  hal::IoResult receive(CanFrame& f) {
    if (head == n) return hal::IoResult::WouldBlock;
    f = q[head++];
    return hal::IoResult::Ok;
  }
  hal::IoResult set_filters(std::span<const hal::CanFilter>) { return hal::IoResult::Ok; }
  hal::CanStatus status() const {
    hal::CanStatus s;
    if (bus_off) s.state = hal::CanBusState::BusOff;
    return s;
  }
};

AtiDriverConfig config() {
  AtiDriverConfig c;
  c.lost_after = 3;
  c.stuck_samples = 4;
  c.startup_attempts = 2;
  c.restart_interval_ns = 20'000'000;
  c.bias.samples = 4;
  return c;
}

constexpr std::uint64_t kAdvance[4] = {0, 100'000, 1'000'000, 3'000'000};

bool saturated(const Wrench6& w) {
  for (const auto& q : w.v)
    if (q == fx::q16::max() || q == fx::q16::min()) return true;
  return false;
}

struct Watch {
  std::uint32_t next_seq = 0;
  Fault latched = Fault::None;
  GageBias bias{};  // the bias at the previous poll: a tare that completes during a poll takes
                    // effect after the sample that completed it
};

void check(AtiDriver<Port>& drv, const FaultLog& log, Watch& c, std::uint64_t now) {
  const AtiDriverCore& core = drv.core();
  AtiSample s;
  while (drv.pop(s)) {
    if (s.seq < c.next_seq || s.t_ns > now) __builtin_trap();
    c.next_seq = s.seq + 1;
    const bool critical = (s.status & status::kCritical) != 0;
    bool gage_limit = false;
    for (const std::int16_t g : s.gages) gage_limit = gage_limit || g == kGageMax || g == kGageMin;
    if ((critical || gage_limit) && (s.trusted || log.latched() == Fault::None)) __builtin_trap();
    if (critical && log.count(Fault::SensorCriticalStatus) == 0) __builtin_trap();
    if (gage_limit && log.count(Fault::GageSaturated) == 0) __builtin_trap();
    if (!s.trusted) continue;
    if (saturated(s.wrench)) __builtin_trap();
    if (!(s.wrench == gages_to_wrench(core.calibration(), s.gages, core.bias())) &&
        !(s.wrench == gages_to_wrench(core.calibration(), s.gages, c.bias)))
      __builtin_trap();
  }
  c.bias = core.bias();
  if (c.latched != Fault::None && log.latched() != c.latched) __builtin_trap();
  c.latched = log.latched();
  switch (core.state()) {
    case AtiState::Lost:
      if (log.count(Fault::SensorTimeout) == 0 || log.latched() == Fault::None) __builtin_trap();
      break;
    case AtiState::Failed:
      if (log.count(Fault::SensorStartupFailed) == 0 && log.count(Fault::InvalidParameter) == 0) __builtin_trap();
      break;
    case AtiState::Running:
      if (!core.calibration().valid) __builtin_trap();
      break;
    default: break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Port port;
  static FaultLog log;
  static std::optional<AtiDriver<Port>> drv;
  port = Port{};
  log = FaultLog{};
  drv.emplace(port, config(), log);
  std::uint64_t now = 1'000'000'000;
  drv->start(now);
  drv->poll(now);
  Watch c;
  check(*drv, log, c, now);
  for (std::size_t at = 0; at + 10 <= size && at < 640; at += 10) {
    const std::uint8_t* r = data + at;
    now += kAdvance[r[0] >> 6];
    CanFrame f;
    const std::uint8_t base = (r[0] & 0x20) != 0 ? kDefaultBaseId + 1 : kDefaultBaseId;
    f.id = can_id(base, static_cast<Op>(r[0] & 0x0F));
    f.rtr = (r[0] & 0x10) != 0;
    f.dlc = static_cast<std::uint8_t>((r[1] & 0x0F) > 8 ? 8 : (r[1] & 0x0F));
    for (std::size_t k = 0; k < 8; ++k) f.data[k] = r[2 + k];
    if (port.head == port.n) port.head = port.n = 0;
    if (port.n < port.q.size()) port.q[port.n++] = f;
    if ((r[1] & 0x20) != 0) port.bus_off = !port.bus_off;
    if ((r[1] & 0x40) != 0) (void)drv->tare((r[1] & 0x80) != 0);  // refused or started: both are fine here
    if ((r[1] & 0x10) != 0 && port.n < port.q.size()) continue;
    drv->poll(now);
    check(*drv, log, c, now);
  }
  // The clock runs on with the bus silent: timeouts, loss, restart.
  for (int k = 0; k < 8; ++k) {
    now += 3'000'000;
    drv->poll(now);
    check(*drv, log, c, now);
  }
  return 0;
}
