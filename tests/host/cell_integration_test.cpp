// The whole cell on the virtual HAL, end to end: app::Cell with the real ATI driver on a
// VirtualCanBus talking to the NETCANOEM emulator, the real RSI link on a VirtualDatagramNet
// answering the KUKA robot emulator (lockstep, 4 ms cycles), gravity compensation in between.
// The contact is a spring between the robot's actual Z and a belt surface below the start pose;
// the emulator turns the resulting wrench into raw gages (offset, noise, rounding) in the sensor
// frame of the robot's orientation, so the force the cell sees went through every layer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "firmware/app/cell.hpp"
#include "firmware/sensing/frames.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;

namespace {

constexpr hal::Endpoint kRobot{0x0A000002, 49152};  // 10.0.0.2
constexpr hal::Endpoint kCell{0x0A000001, 49152};   // 10.0.0.1
constexpr std::uint64_t kSubstepNs = 100'000;       // main loop: poll every 0.1 ms
constexpr int kSubsteps = 40;                       // per 4 ms RSI cycle

using TheCell = Cell<hal::VirtualCanPort, hal::VirtualDatagramPort, hal::VirtualClock>;

struct World {
  double stiffness_n_per_mm = 15.0;
  double surface_z_mm = 799.0;  // the robot starts at Z 800, 1 mm above the belt
  double extra_n = 0.0;         // a disturbance force added to the contact (N)
  double contact_n(double z) const { return stiffness_n_per_mm * std::max(0.0, surface_z_mm - z) + (z < surface_z_mm ? extra_n : 0.0); }
};

struct Rig {
  hal::VirtualClock clock;
  std::unique_ptr<hal::VirtualCanBus> bus = std::make_unique<hal::VirtualCanBus>();
  std::unique_ptr<hal::VirtualDatagramNet> net = std::make_unique<hal::VirtualDatagramNet>();
  hal::VirtualCanPort* cell_can = nullptr;
  hal::VirtualCanPort* sensor_can = nullptr;
  hal::VirtualDatagramPort* cell_udp = nullptr;
  hal::VirtualDatagramPort* robot_udp = nullptr;
  World world;
  emu::RobotEmulator robot{emu::RobotEmulatorConfig{}};
  std::unique_ptr<emulators::AtiSensorEmulator> sensor;
  std::unique_ptr<TheCell> cell;
  bool robot_sends = true;
  double true_force = 0;

  explicit Rig(CellConfig cfg = default_cell_config()) {
    cell_can = bus->attach();
    sensor_can = bus->attach();
    cell_udp = net->bind(kCell);
    robot_udp = net->bind(kRobot);
    cfg.rsi.robot = kRobot;
    cfg.contact_stiffness_n_per_mm = q16::from_double(world.stiffness_n_per_mm);
    // The wrench the sensor sees: the belt pushes the blade along +Z of the base (Z_T = +Z here),
    // turned into the sensor frame of the robot's present orientation (R_s = R(A,B,C), R_fs = I).
    sensor = std::make_unique<emulators::AtiSensorEmulator>(emulators::AtiEmulatorConfig{}, [this](double) {
      const auto& p = robot.actual();
      true_force = world.contact_n(p[2]);
      const Rot3 r = sensing::rot_from_kuka_abc(q16::from_double(p[3]), q16::from_double(p[4]), q16::from_double(p[5]));
      emulators::WrenchSi w{};
      for (int i = 0; i < 3; ++i) w[static_cast<std::size_t>(i)] = r.m[2][static_cast<std::size_t>(i)].to_double() * true_force;  // R^T (0,0,F)
      return w;
    });
    CHECK(validate(cfg) == Fault::None);
    cell = std::make_unique<TheCell>(*cell_can, *cell_udp, clock, cfg);
    cell->start();
  }

  // One 4 ms RSI cycle: the robot's packet, 40 main-loop passes, the reply, the robot's cycle end.
  void cycle() {
    if (robot_sends && robot.running()) {
      const std::string pkt = robot.next_packet();
      robot_udp->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()), kCell);
    }
    for (int i = 0; i < kSubsteps; ++i) {
      clock.advance_ns(kSubstepNs);
      sensor->pump(*sensor_can, clock.now_ns());
      cell->poll();
      cell->on_datagram();
    }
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
  CellState state() const { return cell->loop_state().sm.state; }

  // Start-up, tare, enable, approach, contact.
  void to_force() {
    run_ms(300);
    CHECK(cell->driver().core().state() == sensing::ati::AtiState::Running);
    CHECK(cell->command({CommandKind::Tare, {}}));
    run_ms(400);
    CHECK(cell->driver().core().bias().captured);
    CHECK(cell->command({CommandKind::Enable, q16::one()}));
    CHECK(cell->command({CommandKind::Approach, {}}));
    run_until([&] { return state() == CellState::Force; }, 1000);
    CHECK(state() == CellState::Force);
  }
};

struct Band {
  double min = 1e9, max = -1e9, sq = 0;
  int n = 0;
  void add(double e) { min = std::min(min, e); max = std::max(max, e); sq += e * e; ++n; }
  double rms() const { return n ? std::sqrt(sq / n) : 0.0; }
};

}  // namespace

TEST_GROUP(CellIntegration){};

TEST(CellIntegration, EndToEndApproachForceRetractOnVirtualHal) {
  Rig r;
  r.to_force();
  const double z_contact = r.robot.actual()[2];
  r.run_ms(1500);  // ramp 2 -> 15 N at 20 N/s and settle
  Band b;
  for (int i = 0; i < 250; ++i) {
    r.cycle();
    b.add(r.true_force - 15.0);
  }
  std::printf("\n[cell_integration] virtual HAL, emulated ATI + KUKA, F_ref 15 N, 1 s steady: true force error "
              "%.3f..%.3f N, rms %.3f N; cell's compensated F_n %.3f N; packets %u, late %llu, loop max %u us\n",
              b.min, b.max, b.rms(), r.cell->last_output().f_normal_n.to_double(), r.cell->counters().packets,
              static_cast<unsigned long long>(r.robot.counters().late), r.cell->counters().loop_max_us);
  CHECK(b.max < 0.5 && b.min > -0.5);
  CHECK(r.robot.running());
  CHECK_EQUAL(0u, r.robot.counters().late);
  CHECK(r.cell->faults().latched() == Fault::None);
  CHECK(z_contact < 800.0);
  // The robot's integrated correction and the cell's limiter total agree (RELATIVE RKorr).
  CHECK(std::abs(r.robot.total_correction()[2] - r.cell->loop_state().limiter.total.z.to_double()) < 1e-3);
  CHECK(std::abs(r.cell->status().correction_mm.to_double() + r.robot.total_correction()[2]) < 1e-3);

  CHECK(r.cell->command({CommandKind::Retract, {}}));
  r.run_until([&] { return r.state() == CellState::Idle; }, 1000);
  CHECK(r.state() == CellState::Idle);
  CHECK(r.true_force == 0.0);
  CHECK(r.robot.running());
}

TEST(CellIntegration, ReferenceChangeRampsAndOutOfRangeIsRefused) {
  Rig r;
  r.to_force();
  r.run_ms(1500);
  CHECK(!r.cell->command({CommandKind::SetForceRef, q16::from_int(35)}));
  CHECK_EQUAL(1u, r.cell->faults().count(Fault::ReferenceOutOfRange));
  CHECK(r.cell->command({CommandKind::SetForceRef, q16::from_int(20)}));
  r.run_ms(100);
  const double mid = r.cell->status().f_ref_now_n.to_double();
  CHECK(mid > 15.5 && mid < 18.0);  // 20 N/s: 2 N in 100 ms
  r.run_ms(1200);
  CHECK(std::abs(r.true_force - 20.0) < 0.5);
}

TEST(CellIntegration, SilentSensorInForceRetracts) {
  Rig r;
  r.to_force();
  r.run_ms(500);
  r.sensor->faults().no_answer = emulators::AtiFaultInjection::kForever;
  const double z0 = r.robot.actual()[2];
  r.run_until([&] { return r.state() == CellState::Fault; }, 100);
  CHECK(r.state() == CellState::Fault);
  CHECK(r.cell->faults().latched() == Fault::SensorTimeout);
  CHECK(r.cell->loop_state().sm.fault_retracting);
  r.run_ms(100);
  CHECK(r.robot.actual()[2] > z0);  // moving away from the belt
  CHECK(r.cell->faults().count(Fault::SensorNoAnswer) > 0);
}

TEST(CellIntegration, CriticalStatusAndSaturationRetract) {
  {
    Rig r;
    r.to_force();
    r.sensor->faults().status_bits = sensing::ati::status::kSupplyLow;
    r.run_until([&] { return r.state() == CellState::Fault; }, 100);
    CHECK(r.cell->faults().latched() == Fault::SensorCriticalStatus);
    CHECK(r.cell->loop_state().sm.fault_retracting);
  }
  {
    Rig r;
    r.to_force();
    r.sensor->faults().saturate_gage = 2;
    r.run_until([&] { return r.state() == CellState::Fault; }, 100);
    CHECK(r.cell->faults().latched() == Fault::GageSaturated);
    CHECK(r.cell->loop_state().sm.fault_retracting);
  }
}

TEST(CellIntegration, ForceAboveLimitRetractsOffTheBelt) {
  Rig r;
  r.to_force();
  r.run_ms(1000);
  r.world.extra_n = 40.0;  // a knock: 15 + 40 N
  r.run_until([&] { return r.state() == CellState::Fault; }, 100);
  CHECK(r.cell->faults().latched() == Fault::ForceAboveLimit);
  r.world.extra_n = 0.0;
  r.run_until([&] { return !r.cell->loop_state().sm.fault_retracting; }, 2000);
  CHECK(r.true_force == 0.0);
  CHECK(r.cell->last_output().stop);
  // <Stop>1</Stop> reached the robot: it ended the sensor-guided motion.
  r.run_ms(20);
  CHECK(r.robot.stop_reason() == emu::StopReason::StopRequested);
}

TEST(CellIntegration, RobotSilentWhileCorrectingHolds) {
  Rig r;
  r.to_force();
  r.run_ms(500);
  r.robot_sends = false;
  r.run_ms(40);  // 10 cycles without a packet, limit 5
  CHECK(r.state() == CellState::Fault);
  CHECK(r.cell->faults().latched() == Fault::RsiPacketsMissing);
  CHECK(!r.cell->loop_state().sm.fault_retracting);
}

TEST(CellIntegration, CommandsAndStatusForTheParameterService) {
  static_assert(app::CellLink<TheCell>);
  Rig r;
  r.run_ms(300);
  CHECK(!r.cell->command({CommandKind::Approach, {}}));  // not enabled
  CHECK(r.cell->command({CommandKind::Enable, q16::one()}));
  CHECK(r.cell->command({CommandKind::Approach, {}}));
  const app::CellStatus st = r.cell->status();
  CHECK(st.state == CellState::Approach && st.correcting);
  CellConfig c = r.cell->config();
  c.f_ref_n = q16::from_int(10);
  CHECK(r.cell->configure(c) == Fault::ParameterLocked);  // not while correcting
  CHECK(r.cell->command({CommandKind::Retract, {}}));
  r.run_until([&] { return r.state() == CellState::Idle; }, 500);
  CHECK(r.cell->configure(c) == Fault::None);
  c.f_ref_n = q16::from_int(31);
  CHECK(r.cell->configure(c) == Fault::ReferenceOutOfRange);
}
