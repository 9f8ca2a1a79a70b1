// Test rig: the NETCANOEM driver and the sensor emulator on one hal/virtual CAN bus, in virtual
// time (10 us ticks). Header-only, shared by the ati_*_test.cpp host suites.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"

namespace bf::testing {

// A load that changes every sample (so a sample assembled from two different answers shows up as
// a broken axis relation): Fz = -2 Fx, Tx = 0.01 Fx, all other axes zero.
inline emulators::WrenchSi ramp_load(double t) {
  const double fx = 10.0 + 50.0 * std::sin(2.0 * 3.14159265358979 * 0.5 * t) + 3.0 * t;
  return {fx, 0.0, -2.0 * fx, 0.01 * fx, 0.0, 0.0};
}

struct AtiRig {
  hal::VirtualCanBus bus;
  hal::VirtualCanPort* drv_port = bus.attach();
  hal::VirtualCanPort* emu_port = bus.attach();
  hal::VirtualClock clock;
  FaultLog log;
  emulators::AtiSensorEmulator emu;
  sensing::ati::AtiDriver<hal::VirtualCanPort> drv;
  std::vector<sensing::ati::AtiSample> samples;
  std::uint64_t tick_ns = 10'000;

  AtiRig(const emulators::AtiEmulatorConfig& ecfg, const sensing::ati::AtiDriverConfig& dcfg,
         emulators::WrenchModel model = ramp_load)
      : emu(ecfg, std::move(model)), drv(*drv_port, dcfg, log) {}

  void start() { drv.start(clock.now_ns()); }

  void run_for_ms(double ms) {
    const std::uint64_t end = clock.now_ns() + static_cast<std::uint64_t>(ms * 1e6);
    while (clock.now_ns() < end) {
      drv.poll(clock.now_ns());
      emu.pump(*emu_port, clock.now_ns());
      sensing::ati::AtiSample s;
      while (drv.pop(s)) samples.push_back(s);
      clock.advance_ns(tick_ns);
    }
  }

  bool run_until_running(double max_ms = 200) {
    for (double t = 0; t < max_ms; t += 1.0) {
      if (drv.core().state() == sensing::ati::AtiState::Running) return true;
      run_for_ms(1.0);
    }
    return drv.core().state() == sensing::ati::AtiState::Running;
  }
};

// Emulator without noise and drift, so conversions can be checked against exact references.
inline emulators::AtiEmulatorConfig quiet_emulator() {
  emulators::AtiEmulatorConfig c;
  c.noise_rms_counts = 0.0;
  return c;
}

}  // namespace bf::testing
