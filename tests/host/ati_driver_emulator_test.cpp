// Driver <-> emulator on the virtual CAN bus: start-up, polling rate, conversion against double,
// tare, every injected fault -> its numbered fault and never a bad sample, and recovery.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "tests/host/ati_rig.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::sensing;
using namespace bf::sensing::ati;
using bf::testing::AtiRig;
using bf::testing::quiet_emulator;

namespace {

AtiDriverConfig driver_cfg() {
  AtiDriverConfig c;
  c.stuck_samples = 50;
  c.restart_interval_ns = 100'000'000;
  return c;
}

// Every trusted sample must satisfy the ramp_load relations (Fz = -2 Fx, Tx = 0.01 Fx, rest 0)
// up to gage rounding after the tare; a sample mixed from two answers breaks them by far more.
void check_samples_consistent(const std::vector<AtiSample>& v, std::size_t from = 0) {
  for (std::size_t i = from; i < v.size(); ++i) {
    if (!v[i].trusted) continue;
    const double fx = v[i].wrench[0].to_double();
    DOUBLES_EQUAL(-2.0 * fx, v[i].wrench[2].to_double(), 0.05);
    DOUBLES_EQUAL(0.0, v[i].wrench[1].to_double(), 0.05);
    DOUBLES_EQUAL(0.01 * fx, v[i].wrench[3].to_double(), 0.002);
  }
}

void tare(AtiRig& rig) {
  CHECK(rig.drv.tare(false) == TareResult::Started);
  rig.run_for_ms(300);
  CHECK_FALSE(rig.drv.core().tare_busy());
}

}  // namespace

TEST_GROUP(AtiDriverEmulator){};

TEST(AtiDriverEmulator, StartupReadsTheBoard) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running(50));
  const BoardInfo& b = rig.drv.core().board();
  STRCMP_EQUAL("FT24018A", b.serial.data());
  UNSIGNED_LONGS_EQUAL(3, b.version.major);
  UNSIGNED_LONGS_EQUAL(8, b.version.minor);
  UNSIGNED_LONGS_EQUAL(12, b.version.build);
  UNSIGNED_LONGS_EQUAL(1000000u, b.counts.force);
  UNSIGNED_LONGS_EQUAL(1000000u, b.counts.torque);
  UNSIGNED_LONGS_EQUAL(kForceNewton, b.units.force);
  // The calibration the driver built equals one built directly from the emulator's matrix.
  RawCalibration raw;
  const auto m = emulators::mini45_matrix();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) std::memcpy(&raw.matrix_bits[i][j], &m[i][j], 4);
  Calibration want;
  CHECK(prepare_calibration(raw, want) == CalibrationError::None);
  const Calibration& got = rig.drv.core().calibration();
  for (int i = 0; i < 6; ++i) {
    UNSIGNED_LONGS_EQUAL(want.shift[i], got.shift[i]);
    for (int j = 0; j < 6; ++j) LONGS_EQUAL(want.k[i][j], got.k[i][j]);
  }
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStartupFailed));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorBadFrame));
  CHECK(rig.log.latched() == Fault::None);
}

TEST(AtiDriverEmulator, PollsAtTheConfiguredRate) {
  struct Case {
    std::uint8_t baud;
    std::uint32_t period_ns;
  } cases[] = {{1, 1'000'000}, {0, 500'000}, {3, 1'000'000}, {7, 1'250'000}};
  for (const auto& c : cases) {
    auto ecfg = bf::testing::quiet_emulator();
    ecfg.baud_code = c.baud;
    ecfg.noise_rms_counts = 1.5;
    auto dcfg = driver_cfg();
    dcfg.baud_code = c.baud;
    dcfg.poll_period_ns = c.period_ns;
    dcfg.response_timeout_ns = 2 * c.period_ns;
    AtiRig rig(ecfg, dcfg);
    rig.start();
    CHECK(rig.run_until_running());
    const std::size_t n0 = rig.samples.size();
    rig.run_for_ms(1000.0);
    const double rate = static_cast<double>(rig.samples.size() - n0);
    const double want = 1e9 / c.period_ns;
    std::printf("\n  ATI virtual bus: %7u bit/s, period %.3f ms -> %.0f samples/s, %u dropped", bit_rate_of(c.baud),
                c.period_ns / 1e6, rate, rig.drv.core().stats().dropped);
    DOUBLES_EQUAL(want, rate, 2.0);
    UNSIGNED_LONGS_EQUAL(0, rig.drv.core().stats().dropped);
    UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorNoAnswer));
  }
}

TEST(AtiDriverEmulator, RefusesAPollRateTheBusCannotCarry) {
  auto dcfg = driver_cfg();
  dcfg.baud_code = 7;  // 250 kbit/s: one sample needs up to 1.22 ms
  dcfg.poll_period_ns = 1'000'000;
  CHECK_FALSE(validate(dcfg));
  AtiRig rig(quiet_emulator(), dcfg);
  rig.start();
  CHECK(rig.drv.core().state() == AtiState::Failed);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::InvalidParameter));
  rig.run_for_ms(10);
  UNSIGNED_LONGS_EQUAL(0, rig.emu.stats().requests);
}

TEST(AtiDriverEmulator, ConversionMatchesDoubleAndTareRemovesOffset) {
  AtiRig rig(quiet_emulator(), driver_cfg(), [](double) { return emulators::WrenchSi{}; });
  rig.start();
  CHECK(rig.run_until_running());
  rig.run_for_ms(5);
  // Untared: the emulator's gage offsets show as a wrench of several newtons.
  CHECK(std::fabs(rig.samples.back().wrench[2].to_double()) > 1.0);
  auto dcfg = driver_cfg();
  dcfg.stuck_samples = 0;  // a noiseless emulator under constant load is legitimately "frozen"
  AtiRig quiet(quiet_emulator(), dcfg, [](double t) {
    return t < 0.4 ? emulators::WrenchSi{} : emulators::WrenchSi{12.5, -3.0, -40.0, 0.3, -0.2, 0.05};
  });
  quiet.start();
  CHECK(quiet.run_until_running());
  tare(quiet);
  const std::size_t tared = quiet.samples.size();
  quiet.run_for_ms(200);  // now past t = 0.4 s
  const AtiSample& s = quiet.samples.back();
  const emulators::WrenchSi want{12.5, -3.0, -40.0, 0.3, -0.2, 0.05};
  for (int i = 0; i < 6; ++i) DOUBLES_EQUAL(want[i], s.wrench[i].to_double(), i < 3 ? 0.03 : 0.001);
  // Against double on the very gages the driver received: the manual's formula in double.
  double worst = 0;
  const auto m = emulators::mini45_matrix();
  const GageBias& bias = quiet.drv.core().bias();
  CHECK(bias.captured);
  for (std::size_t k = tared; k < quiet.samples.size(); ++k)
    for (int i = 0; i < 6; ++i) {
      const AtiSample& x = quiet.samples[k];
      double acc = 0;
      for (int j = 0; j < 6; ++j) acc += static_cast<double>(m[i][j]) * (x.gages[j] - bias.q8[j] / 256.0);
      worst = std::fmax(worst, std::fabs(acc / 1e6 - x.wrench[i].to_double()));
    }
  std::printf("\n  ATI conversion vs double over %zu samples: worst %.2e (N or N*m) = %.2f LSB", quiet.samples.size() - tared, worst,
              worst * 65536.0);
  CHECK(worst <= 1.5 / 65536.0);
}

TEST(AtiDriverEmulator, SecondSlotInUsUnitsGivesTheSameNewtons) {
  auto dcfg = driver_cfg();
  dcfg.calibration_slot = 1;  // lbf, lbf-in calibration of the same sensor
  AtiRig rig(quiet_emulator(), dcfg);
  rig.start();
  CHECK(rig.run_until_running());
  UNSIGNED_LONGS_EQUAL(1, rig.emu.active_slot());
  UNSIGNED_LONGS_EQUAL(1, rig.drv.core().board().units.force);
  tare(rig);
  rig.run_for_ms(200);
  check_samples_consistent(rig.samples, rig.samples.size() - 150);
}

TEST(AtiDriverEmulator, OldFirmwareUsesDefaultCountsAndConfiguredUnits) {
  auto ecfg = quiet_emulator();
  ecfg.firmware = FirmwareVersion{3, 6, 2};
  AtiRig rig(ecfg, driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  UNSIGNED_LONGS_EQUAL(1000000u, rig.drv.core().board().counts.force);
  UNSIGNED_LONGS_EQUAL(0, rig.emu.stats().ignored);  // never asked for counts or unit codes
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStartupFailed));
}

TEST(AtiDriverEmulator, TareRefusals) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  CHECK(rig.drv.tare(false) == TareResult::RefusedNotReady);
  rig.start();
  CHECK(rig.run_until_running());
  CHECK(rig.drv.tare(true) == TareResult::RefusedInContact);
  CHECK(rig.drv.tare(false) == TareResult::Started);
  CHECK(rig.drv.tare(false) == TareResult::RefusedBusy);
  UNSIGNED_LONGS_EQUAL(3, rig.log.count(Fault::TareRefused));
  CHECK(rig.log.latched() == Fault::None);
}

TEST(AtiDriverEmulator, MissedAnswersAreCountedThenRecover) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  tare(rig);
  const std::size_t n0 = rig.samples.size();
  rig.emu.faults().no_answer = 3;
  rig.run_for_ms(50);
  UNSIGNED_LONGS_EQUAL(3, rig.log.count(Fault::SensorNoAnswer));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorTimeout));
  CHECK(rig.drv.core().state() == AtiState::Running);
  CHECK(rig.samples.size() - n0 > 40);
  check_samples_consistent(rig.samples, n0);
  CHECK(rig.log.latched() == Fault::None);
}

TEST(AtiDriverEmulator, SilentSensorIsDeclaredLostThenRestarted) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  rig.emu.faults().no_answer = emulators::AtiFaultInjection::kForever;
  rig.run_for_ms(60);  // 10 timeouts of 2 ms (+ their poll slots)
  CHECK(rig.drv.core().state() == AtiState::Lost);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorTimeout));
  CHECK(rig.log.latched() == Fault::SensorTimeout);
  const std::size_t n0 = rig.samples.size();
  rig.emu.power_cycle();  // e.g. the cable was re-plugged
  rig.emu.faults().no_answer = 0;
  rig.run_for_ms(150);  // restart interval 100 ms, then a fresh start-up
  CHECK(rig.drv.core().state() == AtiState::Running);
  UNSIGNED_LONGS_EQUAL(2, rig.drv.core().stats().startups);
  CHECK(rig.samples.size() > n0);
}

TEST(AtiDriverEmulator, StartupFailureRetriesLater) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.emu.faults().no_answer = emulators::AtiFaultInjection::kForever;
  rig.start();
  rig.run_for_ms(20);  // 3 attempts x 2 ms
  CHECK(rig.drv.core().state() == AtiState::Failed);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStartupFailed));
  rig.emu.faults().no_answer = 0;
  rig.run_for_ms(120);
  CHECK(rig.drv.core().state() == AtiState::Running);
}

TEST(AtiDriverEmulator, WrongDlcDropsTheSample) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  tare(rig);
  const std::size_t n0 = rig.samples.size();
  const std::uint32_t r0 = rig.drv.core().stats().requests;
  rig.emu.faults().wrong_dlc = 5;
  rig.run_for_ms(100);
  UNSIGNED_LONGS_EQUAL(5, rig.log.count(Fault::SensorBadFrame));
  UNSIGNED_LONGS_EQUAL(5, rig.drv.core().stats().dropped);
  const std::uint32_t sent = rig.drv.core().stats().requests - r0;
  // Every request gave a whole sample except the five bad ones (and possibly the one in flight).
  const long missing = static_cast<long>(sent) - 5 - static_cast<long>(rig.samples.size() - n0);
  CHECK(missing == 0 || missing == 1);
  check_samples_consistent(rig.samples, n0);
}

TEST(AtiDriverEmulator, SwappedFramesAreOrderFaults) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  tare(rig);
  const std::size_t n0 = rig.samples.size();
  rig.emu.faults().swap_frames = 4;
  rig.run_for_ms(100);
  UNSIGNED_LONGS_EQUAL(4, rig.log.count(Fault::SensorFrameOrder));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorBadFrame));
  UNSIGNED_LONGS_EQUAL(4, rig.drv.core().stats().dropped);
  check_samples_consistent(rig.samples, n0);
  CHECK(rig.log.latched() == Fault::None);
}

TEST(AtiDriverEmulator, MissingFrameTwoIsUnpaired) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  tare(rig);
  const std::size_t n0 = rig.samples.size();
  rig.emu.faults().drop_frame2 = 3;
  rig.run_for_ms(100);
  UNSIGNED_LONGS_EQUAL(3, rig.log.count(Fault::SensorBadFrame));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorNoAnswer));
  UNSIGNED_LONGS_EQUAL(3, rig.drv.core().stats().dropped);
  check_samples_consistent(rig.samples, n0);
}

TEST(AtiDriverEmulator, CriticalStatusMarksSamplesUntrusted) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  const std::size_t n0 = rig.samples.size();
  rig.emu.faults().status_bits = status::kSupplyHigh;
  rig.run_for_ms(20);
  rig.emu.faults().status_bits = 0;
  rig.run_for_ms(20);
  std::size_t untrusted = 0;
  for (std::size_t i = n0; i < rig.samples.size(); ++i)
    if (!rig.samples[i].trusted) {
      ++untrusted;
      CHECK((rig.samples[i].status & status::kSupplyHigh) != 0);
      CHECK((rig.samples[i].status & status::kAnyError) != 0);
    }
  CHECK(untrusted >= 18 && untrusted <= 21);
  UNSIGNED_LONGS_EQUAL(untrusted, rig.log.count(Fault::SensorCriticalStatus));
  CHECK(rig.log.latched() == Fault::SensorCriticalStatus);
  CHECK(rig.samples.back().trusted);  // recovers when the bit clears
}

TEST(AtiDriverEmulator, WarningBitsAreCountedOnce) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  const std::size_t n0 = rig.samples.size();
  rig.emu.faults().status_bits = status::kCanBusError;
  rig.run_for_ms(30);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStatusWarning));
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorCriticalStatus));
  for (std::size_t i = n0; i < rig.samples.size(); ++i) CHECK(rig.samples[i].trusted);
  CHECK(rig.log.latched() == Fault::None);
}

TEST(AtiDriverEmulator, SaturatedGage) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  rig.emu.faults().saturate_gage = 3;
  rig.run_for_ms(10);
  CHECK(rig.log.count(Fault::GageSaturated) >= 9);
  CHECK_FALSE(rig.samples.back().trusted);
  LONGS_EQUAL(32767, rig.samples.back().gages[3]);
  CHECK(rig.log.latched() == Fault::GageSaturated);
  rig.emu.faults().saturate_gage = -1;
  rig.run_for_ms(5);
  CHECK(rig.samples.back().trusted);
}

TEST(AtiDriverEmulator, StuckGagesAfterTheConfiguredCount) {
  AtiRig rig(quiet_emulator(), driver_cfg());  // stuck_samples = 50
  rig.start();
  CHECK(rig.run_until_running());
  rig.run_for_ms(100);
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStuck));
  rig.emu.faults().stuck = true;
  rig.run_for_ms(45);
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStuck));
  rig.run_for_ms(20);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStuck));  // once, not per sample
  CHECK_FALSE(rig.samples.back().trusted);
  rig.emu.faults().stuck = false;
  rig.run_for_ms(5);
  CHECK(rig.samples.back().trusted);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStuck));
}

TEST(AtiDriverEmulator, LossyBusNeverYieldsABadSample) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  tare(rig);
  const std::size_t n0 = rig.samples.size();
  rig.bus.drop_every(7);  // every 7th frame on the bus vanishes: requests, frame 1s, frame 2s
  rig.run_for_ms(500);
  rig.bus.drop_every(0);
  const auto& st = rig.drv.core().stats();
  const std::uint32_t faults =
      rig.log.count(Fault::SensorNoAnswer) + rig.log.count(Fault::SensorBadFrame) + rig.log.count(Fault::SensorFrameOrder);
  CHECK(faults > 100);
  CHECK(st.dropped > 100);
  std::printf("\n  ATI lossy bus (1 frame in 7 lost), 500 ms: %zu whole samples, %u dropped, %u faults counted",
              rig.samples.size() - n0, st.dropped, faults);
  CHECK(rig.samples.size() - n0 > 200);
  check_samples_consistent(rig.samples, n0);
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorTimeout));
}

TEST(AtiDriverEmulator, WatchdogResetOnAnotherSlotRerunsStartup) {
  auto dcfg = driver_cfg();
  dcfg.calibration_slot = 1;
  AtiRig rig(quiet_emulator(), dcfg);
  rig.start();
  CHECK(rig.run_until_running());
  // The board rebooted (watchdog) and fell back to slot 0.
  rig.emu.power_cycle();
  rig.emu.faults().status_bits = status::kWatchdogReset;
  rig.run_for_ms(3);
  rig.emu.faults().status_bits = 0;
  rig.run_for_ms(50);
  CHECK(rig.drv.core().state() == AtiState::Running);
  UNSIGNED_LONGS_EQUAL(2, rig.drv.core().stats().startups);
  UNSIGNED_LONGS_EQUAL(1, rig.emu.active_slot());
}

TEST(AtiDriverEmulator, StickyWatchdogBitRestartsOnlyOnce) {
  auto dcfg = driver_cfg();
  dcfg.calibration_slot = 1;
  AtiRig rig(quiet_emulator(), dcfg);
  rig.start();
  CHECK(rig.run_until_running());
  rig.emu.faults().status_bits = status::kWatchdogReset;  // never cleared
  rig.run_for_ms(200);
  CHECK(rig.drv.core().state() == AtiState::Running);
  UNSIGNED_LONGS_EQUAL(2, rig.drv.core().stats().startups);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStatusWarning));
}

TEST(AtiDriverEmulator, CommissioningMovesTheBoardAfterAPowerCycle) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  CHECK_FALSE(rig.drv.core().commission(0x80, 1, rig.clock.now_ns()));  // base is 7 bits
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::InvalidParameter));
  CHECK(rig.drv.core().commission(0x31, 3, rig.clock.now_ns()));
  rig.run_for_ms(20);
  CHECK(rig.drv.core().state() == AtiState::Commissioned);
  UNSIGNED_LONGS_EQUAL(0x31, rig.emu.pending_base_id());
  UNSIGNED_LONGS_EQUAL(3, rig.emu.pending_baud_code());
  UNSIGNED_LONGS_EQUAL(0x20, rig.emu.base_id());  // still the old ID until power-up
  rig.emu.power_cycle();
  // A driver configured for the new settings finds the board; the old one would not.
  auto dcfg = driver_cfg();
  dcfg.base_id = 0x31;
  dcfg.baud_code = 3;
  sensing::ati::AtiDriver<hal::VirtualCanPort> again(*rig.drv_port, dcfg, rig.log);
  again.start(rig.clock.now_ns());
  for (int i = 0; i < 3000 && again.core().state() != AtiState::Running; ++i) {
    again.poll(rig.clock.now_ns());
    rig.emu.pump(*rig.emu_port, rig.clock.now_ns());
    rig.clock.advance_ns(10'000);
  }
  CHECK(again.core().state() == AtiState::Running);
  UNSIGNED_LONGS_EQUAL(0, rig.log.count(Fault::SensorStartupFailed));
}

TEST(AtiDriverEmulator, CommissioningWithoutAcknowledgementFails) {
  AtiRig rig(quiet_emulator(), driver_cfg());
  rig.start();
  CHECK(rig.run_until_running());
  rig.emu.faults().no_answer = emulators::AtiFaultInjection::kForever;
  CHECK(rig.drv.core().commission(0x31, 3, rig.clock.now_ns()));
  rig.run_for_ms(20);
  CHECK(rig.drv.core().state() == AtiState::Failed);
  UNSIGNED_LONGS_EQUAL(1, rig.log.count(Fault::SensorStartupFailed));
}
