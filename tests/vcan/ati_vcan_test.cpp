// The ATI NETCANOEM driver (firmware/sensing) against the sensor emulator (host-tools/lib/emulators)
// over a real vcan, each on its own SocketCAN socket, in real time (CLOCK_MONOTONIC): start-up
// sequence, then samples at the poll rate whose wrench matches the emulator's load.
#include <chrono>
#include <cmath>
#include <thread>

#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_port.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
namespace ati = bf::sensing::ati;

namespace {
emulators::WrenchSi constant_load(double) { return {3.0, -2.0, -15.0, 0.1, 0.05, 0.0}; }

struct VcanRig {
  hal::SocketCanPort drv_port, emu_port;
  hal::MonotonicClock clock;
  FaultLog log;
  emulators::AtiSensorEmulator emu;
  ati::AtiDriver<hal::SocketCanPort> drv;
  std::vector<ati::AtiSample> samples;

  VcanRig(const std::string& ifname, const emulators::AtiEmulatorConfig& ecfg, const ati::AtiDriverConfig& dcfg)
      : emu(ecfg, constant_load), drv(drv_port, dcfg, log) {
    CHECK_TEXT(drv_port.open(ifname), drv_port.error().c_str());
    CHECK_TEXT(emu_port.open(ifname), emu_port.error().c_str());
  }
  // Both sides polled from this thread every ~20 us (the daemon polls on CAN readability instead).
  void run_for_ms(int ms) {
    const std::uint64_t end = clock.now_ns() + static_cast<std::uint64_t>(ms) * 1'000'000u;
    while (clock.now_ns() < end) {
      drv.poll(clock.now_ns());
      emu.pump(emu_port, clock.now_ns());
      ati::AtiSample s;
      while (drv.pop(s)) samples.push_back(s);
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
  }
};
}  // namespace

TEST_GROUP(AtiOverVcan) {
  std::string ifname;
  void setup() override { ifname = bf::vcan_test::interface_or_fail(); }
};

TEST(AtiOverVcan, StartsUpAndDeliversTheEmulatedWrench) {
  emulators::AtiEmulatorConfig ecfg;
  ecfg.noise_rms_counts = 0.0;
  ecfg.model_bus_timing = false;  // vcan has no bit timing; the real bus is modelled in host tests
  ati::AtiDriverConfig dcfg;
  dcfg.response_timeout_ns = 20'000'000;  // emulated VM scheduling: be generous, not wrong
  dcfg.stuck_samples = 0;  // a noiseless emulator under constant load is legitimately "frozen" (SensorStuck)
  VcanRig rig(ifname, ecfg, dcfg);
  rig.drv.start(rig.clock.now_ns());
  rig.run_for_ms(500);
  CHECK(rig.drv.core().state() == ati::AtiState::Running);
  STRCMP_EQUAL("FT24018A", rig.drv.core().board().serial.data());
  CHECK(rig.samples.size() > 100);  // 1 kHz poll: ~500 minus start-up and VM hiccups
  CHECK(rig.samples.back().trusted);
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStartupFailed));
}

TEST(AtiOverVcan, WrenchMatchesTheLoad) {
  emulators::AtiEmulatorConfig ecfg;
  ecfg.noise_rms_counts = 0.0;
  ecfg.model_bus_timing = false;
  ecfg.gage_offset = {};  // no offsets: the raw conversion is the load itself
  ati::AtiDriverConfig dcfg;
  dcfg.response_timeout_ns = 20'000'000;
  VcanRig rig(ifname, ecfg, dcfg);
  rig.drv.start(rig.clock.now_ns());
  rig.run_for_ms(400);
  CHECK(rig.drv.core().state() == ati::AtiState::Running);
  CHECK(!rig.samples.empty());
  const ati::AtiSample& s = rig.samples.back();
  const emulators::WrenchSi want = constant_load(0);
  for (int i = 0; i < 6; ++i) {
    const double got = s.wrench[static_cast<std::size_t>(i)].to_double();
    // one gage count is ~1e-3 N on a Mini45: allow a few counts of quantisation
    DOUBLES_EQUAL(want[static_cast<std::size_t>(i)], got, i < 3 ? 0.02 : 0.002);
  }
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorTimeout));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorBadFrame));
}

TEST(AtiOverVcan, SilentSensorIsReportedNotHidden) {
  emulators::AtiEmulatorConfig ecfg;
  ecfg.model_bus_timing = false;
  ati::AtiDriverConfig dcfg;
  dcfg.response_timeout_ns = 20'000'000;
  VcanRig rig(ifname, ecfg, dcfg);
  rig.drv.start(rig.clock.now_ns());
  rig.run_for_ms(300);
  CHECK(rig.drv.core().state() == ati::AtiState::Running);
  rig.emu.faults().no_answer = emulators::AtiFaultInjection::kForever;
  rig.run_for_ms(600);  // lost_after 10 requests x 20 ms timeout
  CHECK(rig.log.count(Fault::SensorTimeout) >= 1);
  CHECK(rig.drv.core().state() != ati::AtiState::Running);
}
