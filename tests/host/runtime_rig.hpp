// The runtime (firmware/runtime/cell_runtime.hpp) on the virtual HAL, end to end, as the host tests
// drive it: the real ATI driver on a VirtualCanBus talking to the NETCANOEM emulator, the CANopen
// node on the same bus with a PLC port beside it (SDO requests sent as a PLC sends them, every
// frame the node sends logged), the RSI link on a VirtualDatagramNet answering the KUKA robot
// emulator (lockstep, 4 ms cycles), the configuration loaded from a record in a virtual store.
// The contact is a spring between the robot's actual Z and a belt surface below the start pose.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "firmware/canopen/object_dictionary.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/runtime/cell_runtime.hpp"
#include "firmware/sensing/frames.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "hal/virtual/virtual_param_store.hpp"
#include "hal/virtual/virtual_watchdog.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

namespace bf::testrig {

using app::q16;

inline constexpr hal::Endpoint kRobot{0x0A000002, 49152};  // 10.0.0.2
inline constexpr hal::Endpoint kCell{0x0A000001, 49152};   // 10.0.0.1
inline constexpr std::uint64_t kSubstepNs = 100'000;       // main loop: poll every 0.1 ms
inline constexpr int kSubsteps = 40;                       // per 4 ms RSI cycle

using Runtime = runtime::CellRuntime<hal::VirtualCanPort, hal::VirtualDatagramPort, hal::VirtualClock,
                                     hal::VirtualParamStore, hal::VirtualWatchdog>;

struct World {
  double stiffness_n_per_mm = 15.0;
  double surface_z_mm = 799.0;  // the robot starts at Z 800, 1 mm above the belt
  double extra_n = 0.0;         // a disturbance force added to the contact (N)
  double contact_n(double z) const { return stiffness_n_per_mm * std::max(0.0, surface_z_mm - z) + (z < surface_z_mm ? extra_n : 0.0); }
};

struct LoggedFrame {
  std::uint64_t t_ns;
  hal::CanFrame f;
};

// The set a test starts from: the defaults with the robot's address and the spring's stiffness.
inline params::ParamSet rig_params(app::CellConfig cfg = app::default_cell_config()) {
  params::ParamSet p = params::default_param_set();
  cfg.rsi.robot = kRobot;
  cfg.contact_stiffness_n_per_mm = q16::from_int(15);
  p.cell = cfg;
  return p;
}

struct Rig {
  hal::VirtualClock clock;
  std::unique_ptr<hal::VirtualCanBus> bus = std::make_unique<hal::VirtualCanBus>();
  std::unique_ptr<hal::VirtualDatagramNet> net = std::make_unique<hal::VirtualDatagramNet>();
  hal::VirtualCanPort* cell_can = nullptr;
  hal::VirtualCanPort* sensor_can = nullptr;
  hal::VirtualCanPort* plc_can = nullptr;
  hal::VirtualDatagramPort* cell_udp = nullptr;
  hal::VirtualDatagramPort* robot_udp = nullptr;
  hal::VirtualParamStore store;
  hal::VirtualWatchdog wd{clock};
  World world;
  emu::RobotEmulator robot{emu::RobotEmulatorConfig{}};
  std::unique_ptr<emulators::AtiSensorEmulator> sensor;
  std::unique_ptr<Runtime> cell;
  std::vector<LoggedFrame> plc_log;  // every frame the PLC port received
  bool robot_sends = true;
  double true_force = 0;
  std::uint8_t node = 0x10;

  explicit Rig(const params::ParamSet& p = rig_params(), runtime::RuntimeOptions opt = {}) {
    cell_can = bus->attach();
    sensor_can = bus->attach();
    plc_can = bus->attach();
    cell_udp = net->bind(kCell);
    robot_udp = net->bind(kRobot);
    node = p.canopen.node_id;
    // The wrench the sensor sees: the belt pushes the blade along +Z of the base (Z_T = +Z here),
    // turned into the sensor frame of the robot's present orientation (R_s = R(A,B,C), R_fs = I).
    sensor = std::make_unique<emulators::AtiSensorEmulator>(emulators::AtiEmulatorConfig{}, [this](double) {
      const auto& a = robot.actual();
      true_force = world.contact_n(a[2]);
      const Rot3 r = sensing::rot_from_kuka_abc(q16::from_double(a[3]), q16::from_double(a[4]), q16::from_double(a[5]));
      emulators::WrenchSi w{};
      for (int i = 0; i < 3; ++i) w[static_cast<std::size_t>(i)] = r.m[2][static_cast<std::size_t>(i)].to_double() * true_force;
      return w;
    });
    std::array<std::uint8_t, params::kMaxRecord> rec{};
    const std::size_t n = params::encode_record(p, 1, std::span<std::uint8_t>(rec));
    (void)store.save(std::span<const std::uint8_t>(rec.data(), n));
    cell = std::make_unique<Runtime>(*cell_can, *cell_udp, clock, store, wd, opt);
    (void)cell->boot();
  }

  void substep() {
    clock.advance_ns(kSubstepNs);
    sensor->pump(*sensor_can, clock.now_ns());
    cell->poll();
    hal::CanFrame f;
    while (plc_can->receive(f) == hal::IoResult::Ok) plc_log.push_back({clock.now_ns(), f});
  }

  // One 4 ms RSI cycle: the robot's packet, 40 main-loop passes, the reply, the robot's cycle end.
  void cycle() {
    if (robot_sends && robot.running()) {
      const std::string pkt = robot.next_packet();
      (void)robot_udp->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()), kCell);
    }
    for (int i = 0; i < kSubsteps; ++i) substep();
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint from{};
    std::int32_t n;
    while ((n = robot_udp->receive(std::span<std::uint8_t>(buf), from)) > 0)
      robot.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
    if (robot_sends && robot.running()) robot.end_cycle();
  }
  void run_ms(int ms) {
    for (int i = 0; i < ms / 4; ++i) cycle();
  }
  template <class Pred>
  int run_until(Pred pred, int max_cycles) {
    int n = 0;
    while (!pred() && n < max_cycles) {
      cycle();
      ++n;
    }
    return n;
  }
  app::CellState state() const { return cell->loop_state().sm.state; }

  // An expedited SDO download as a PLC sends it; runs whole cycles until the node answered (at
  // most 2). Returns the abort code (0: accepted), 0xFFFFFFFF when no answer came.
  std::uint32_t sdo_write(std::uint16_t index, std::uint8_t sub, std::int64_t value, std::uint32_t size) {
    hal::CanFrame f;
    f.id = 0x600u + node;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(0x23u | ((4u - size) << 2));
    f.data[1] = static_cast<std::uint8_t>(index);
    f.data[2] = static_cast<std::uint8_t>(index >> 8);
    f.data[3] = sub;
    for (std::uint32_t i = 0; i < size; ++i) f.data[4 + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(value) >> (8 * i));
    return sdo_exchange(f, nullptr);
  }
  std::uint32_t sdo_write_q16(std::uint16_t index, double v) { return sdo_write(index, 0, q16::from_double(v).raw(), 4); }
  // An expedited upload; the value (sign-extended from 32 bits) in *out.
  std::uint32_t sdo_read(std::uint16_t index, std::uint8_t sub, std::int64_t* out) {
    hal::CanFrame f;
    f.id = 0x600u + node;
    f.dlc = 8;
    f.data[0] = 0x40;
    f.data[1] = static_cast<std::uint8_t>(index);
    f.data[2] = static_cast<std::uint8_t>(index >> 8);
    f.data[3] = sub;
    return sdo_exchange(f, out);
  }
  std::uint32_t nmt(std::uint8_t cmd) {
    hal::CanFrame f;
    f.id = 0x000;
    f.dlc = 2;
    f.data[0] = cmd;
    f.data[1] = node;
    return plc_can->send(f) == hal::IoResult::Ok ? 0u : 1u;
  }

  // Frames the node sent with this COB-ID since `t0_ns`.
  std::vector<LoggedFrame> frames(std::uint32_t id, std::uint64_t t0_ns = 0) const {
    std::vector<LoggedFrame> v;
    for (const auto& l : plc_log)
      if (l.f.id == id && l.t_ns >= t0_ns) v.push_back(l);
    return v;
  }

  // Start-up, tare, enable, approach, contact (commands over SDO, as the PLC sends them).
  bool to_force() {
    run_ms(300);
    if (cell->driver().state() != sensing::ati::AtiState::Running) return false;
    if (sdo_write(0x2014, 0, 1, 1) != 0) return false;  // tare
    run_ms(400);
    if (!cell->driver().bias().captured) return false;
    if (sdo_write(0x2010, 0, 1, 1) != 0) return false;  // enable
    if (sdo_write(0x2011, 0, 1, 1) != 0) return false;  // approach
    run_until([&] { return state() == app::CellState::Force; }, 1000);
    return state() == app::CellState::Force;
  }

 private:
  std::uint32_t sdo_exchange(const hal::CanFrame& f, std::int64_t* out) {
    const std::size_t seen = plc_log.size();
    if (plc_can->send(f) != hal::IoResult::Ok) return 0xFFFFFFFF;
    for (int c = 0; c < 2; ++c) {
      cycle();
      for (std::size_t i = seen; i < plc_log.size(); ++i) {
        const hal::CanFrame& r = plc_log[i].f;
        if (r.id != 0x580u + node) continue;
        const std::uint32_t v = static_cast<std::uint32_t>(r.data[4]) | (static_cast<std::uint32_t>(r.data[5]) << 8) |
                                (static_cast<std::uint32_t>(r.data[6]) << 16) | (static_cast<std::uint32_t>(r.data[7]) << 24);
        if (r.data[0] == 0x80) return v;
        if (out != nullptr) {
          const unsigned n = 4u - ((r.data[0] >> 2) & 3u);
          std::int64_t x = v;
          if (n == 4) x = static_cast<std::int32_t>(v);
          *out = x;
        }
        return 0;
      }
    }
    return 0xFFFFFFFF;
  }
};

}  // namespace bf::testrig
