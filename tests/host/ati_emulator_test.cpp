// The NETCANOEM emulator on its own: requests written byte by byte from the manual's Table 4.2,
// answers checked byte by byte (IDs, DLCs, big-endian), and the board's odd rules: base ID and
// bit rate changes wait for a power cycle, Reset sends nothing and reverts to slot 0, undefined
// and response-only opcodes are ignored, and only a 0-byte frame on the SG ID is a request.
#include <cmath>
#include <cstring>
#include <vector>

#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using bf::hal::CanFrame;
using namespace bf::emulators;

namespace {

CanFrame req(std::uint32_t id, std::initializer_list<std::uint8_t> bytes = {}) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

struct Bench {
  AtiSensorEmulator emu;
  explicit Bench(AtiEmulatorConfig c = quiet())
      : emu(c, [](double) { return WrenchSi{0, 0, -9.81, 0, 0, 0}; }) {}
  static AtiEmulatorConfig quiet() {
    AtiEmulatorConfig c;
    c.noise_rms_counts = 0;
    c.model_bus_timing = false;
    return c;
  }
  std::vector<CanFrame> ask(const CanFrame& f) {
    emu.on_frame(f, t);
    std::vector<CanFrame> out;
    CanFrame r;
    while (emu.next_due(t, r)) out.push_back(r);
    t += 1'000'000;
    return out;
  }
  std::uint64_t t = 0;
};

}  // namespace

TEST_GROUP(AtiEmulator){};

TEST(AtiEmulator, SgAnswerIsTwoFramesInOrder) {
  Bench b;
  const auto out = b.ask(req(0x200));
  LONGS_EQUAL(2, out.size());
  UNSIGNED_LONGS_EQUAL(0x200u, out[0].id);
  UNSIGNED_LONGS_EQUAL(8u, out[0].dlc);
  UNSIGNED_LONGS_EQUAL(0x201u, out[1].id);
  UNSIGNED_LONGS_EQUAL(6u, out[1].dlc);
  // Status 0 when healthy; gages big-endian, interleaved sg0 sg2 sg4 | sg1 sg3 sg5.
  UNSIGNED_LONGS_EQUAL(0u, (out[0].data[0] << 8) | out[0].data[1]);
  const auto& g = b.emu.last_gages();
  auto be = [](const std::uint8_t* p) { return static_cast<std::int16_t>((p[0] << 8) | p[1]); };
  LONGS_EQUAL(g[0], be(&out[0].data[2]));
  LONGS_EQUAL(g[2], be(&out[0].data[4]));
  LONGS_EQUAL(g[4], be(&out[0].data[6]));
  LONGS_EQUAL(g[1], be(&out[1].data[0]));
  LONGS_EQUAL(g[3], be(&out[1].data[2]));
  LONGS_EQUAL(g[5], be(&out[1].data[4]));
  // The gages are the inverse calibration of the wrench plus the offsets, rounded.
  const auto ideal = b.emu.ideal_gages(WrenchSi{0, 0, -9.81, 0, 0, 0});
  const AtiEmulatorConfig c;
  for (int j = 0; j < 6; ++j) LONGS_EQUAL(std::lround(ideal[j] + c.gage_offset[j]), g[j]);
}

TEST(AtiEmulator, OnlyAZeroByteFrameOnTheSgIdIsARequest) {
  Bench b;
  CHECK(b.ask(req(0x200, {0, 0, 0, 0, 0, 0, 0, 0})).empty());  // somebody's frame 1
  CanFrame rtr = req(0x200);
  rtr.rtr = true;
  CHECK(b.ask(rtr).empty());
  UNSIGNED_LONGS_EQUAL(0u, b.emu.stats().sg_answers);
}

TEST(AtiEmulator, MatrixRowIsThreeFramesOfBigEndianFloats) {
  Bench b;
  const auto out = b.ask(req(0x202, {2}));  // row 2 = Fz
  LONGS_EQUAL(3, out.size());
  const auto m = mini45_matrix();
  for (int k = 0; k < 3; ++k) {
    UNSIGNED_LONGS_EQUAL(0x202u + static_cast<unsigned>(k), out[k].id);
    UNSIGNED_LONGS_EQUAL(8u, out[k].dlc);
    for (int h = 0; h < 2; ++h) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, &m[2][2 * k + h], 4);
      const std::uint8_t* p = &out[k].data[4 * h];
      UNSIGNED_LONGS_EQUAL(bits, (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3]);
    }
  }
  CHECK(b.ask(req(0x202, {6})).empty());  // no row 6
  CHECK(b.ask(req(0x202)).empty());       // row missing
}

TEST(AtiEmulator, SerialVersionCountsUnits) {
  Bench b;
  auto out = b.ask(req(0x205));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(8u, out[0].dlc);
  STRNCMP_EQUAL("FT24018A", reinterpret_cast<const char*>(out[0].data.data()), 8);
  out = b.ask(req(0x20F));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(4u, out[0].dlc);
  UNSIGNED_LONGS_EQUAL(3u, out[0].data[0]);
  UNSIGNED_LONGS_EQUAL(8u, out[0].data[1]);
  UNSIGNED_LONGS_EQUAL(12u, (out[0].data[2] << 8) | out[0].data[3]);
  out = b.ask(req(0x207));
  LONGS_EQUAL(1, out.size());
  const std::uint8_t counts[8] = {0x00, 0x0F, 0x42, 0x40, 0x00, 0x0F, 0x42, 0x40};
  MEMCMP_EQUAL(counts, out[0].data.data(), 8);
  out = b.ask(req(0x208));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(2u, out[0].dlc);
  UNSIGNED_LONGS_EQUAL(2u, out[0].data[0]);
  UNSIGNED_LONGS_EQUAL(3u, out[0].data[1]);
  out = b.ask(req(0x209, {4}));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(2u, out[0].dlc);
}

TEST(AtiEmulator, OldFirmwareDoesNotAnswerCountsOrUnits) {
  auto c = Bench::quiet();
  c.firmware = sensing::ati::FirmwareVersion{3, 6, 0};
  Bench b(c);
  CHECK(b.ask(req(0x207)).empty());
  CHECK(b.ask(req(0x208)).empty());
  CHECK(b.ask(req(0x209, {0})).empty());
  LONGS_EQUAL(1, b.ask(req(0x20F)).size());
}

TEST(AtiEmulator, SetCalibrationEchoesAndResetRevertsToSlotZero) {
  Bench b;
  auto out = b.ask(req(0x206, {1}));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(0x206u, out[0].id);
  UNSIGNED_LONGS_EQUAL(1u, out[0].dlc);
  UNSIGNED_LONGS_EQUAL(1u, out[0].data[0]);
  UNSIGNED_LONGS_EQUAL(1u, b.emu.active_slot());
  CHECK(b.ask(req(0x206, {16})).empty());  // no slot 16
  CHECK(b.ask(req(0x20C)).empty());        // Reset: nothing on the bus
  UNSIGNED_LONGS_EQUAL(0u, b.emu.active_slot());
  UNSIGNED_LONGS_EQUAL(1u, b.emu.stats().resets);
  // An uncalibrated slot: the SG status reports a bad active calibration (bit 6, and bit 15).
  b.ask(req(0x206, {9}));
  out = b.ask(req(0x200));
  UNSIGNED_LONGS_EQUAL(0x8040u, (out[0].data[0] << 8) | out[0].data[1]);
}

TEST(AtiEmulator, BaseIdAndBaudWaitForPowerCycle) {
  Bench b;
  auto out = b.ask(req(0x20D, {0x31}));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(0x20Du, out[0].id);  // acknowledged on the old ID
  UNSIGNED_LONGS_EQUAL(0u, out[0].dlc);
  out = b.ask(req(0x20E, {3}));
  LONGS_EQUAL(1, out.size());
  UNSIGNED_LONGS_EQUAL(0u, out[0].dlc);
  // Still the old base until power-up.
  UNSIGNED_LONGS_EQUAL(0x20u, b.emu.base_id());
  LONGS_EQUAL(2, b.ask(req(0x200)).size());
  CHECK(b.ask(req(0x310)).empty());
  b.ask(req(0x20C));  // a reset is not a power cycle
  UNSIGNED_LONGS_EQUAL(0x20u, b.emu.base_id());
  b.emu.power_cycle();
  UNSIGNED_LONGS_EQUAL(0x31u, b.emu.base_id());
  UNSIGNED_LONGS_EQUAL(3u, b.emu.baud_code());
  CHECK(b.ask(req(0x200)).empty());
  out = b.ask(req(0x310));
  LONGS_EQUAL(2, out.size());
  UNSIGNED_LONGS_EQUAL(0x310u, out[0].id);
  UNSIGNED_LONGS_EQUAL(0x311u, out[1].id);
}

TEST(AtiEmulator, UndefinedAndResponseOnlyOpcodesAreIgnored) {
  Bench b;
  for (std::uint32_t op : {0x1u, 0x3u, 0x4u, 0xAu, 0xBu}) CHECK(b.ask(req(0x200u | op)).empty());
  CHECK(b.ask(req(0x20A, {1, 2})).empty());
  CHECK(b.ask(req(0x210)).empty());  // another board
  CanFrame ext = req(0x200);
  ext.extended = true;
  CHECK(b.ask(ext).empty());
  UNSIGNED_LONGS_EQUAL(6u, b.emu.stats().ignored);
}

TEST(AtiEmulator, FaultInjection) {
  Bench b;
  b.emu.faults().no_answer = 1;
  CHECK(b.ask(req(0x200)).empty());
  LONGS_EQUAL(2, b.ask(req(0x200)).size());
  b.emu.faults().wrong_dlc = 1;
  auto out = b.ask(req(0x200));
  UNSIGNED_LONGS_EQUAL(5u, out[1].dlc);
  b.emu.faults().swap_frames = 1;
  out = b.ask(req(0x200));
  UNSIGNED_LONGS_EQUAL(0x201u, out[0].id);
  UNSIGNED_LONGS_EQUAL(0x200u, out[1].id);
  b.emu.faults().drop_frame2 = 1;
  LONGS_EQUAL(1, b.ask(req(0x200)).size());
  b.emu.faults().status_bits = 0x0010;
  out = b.ask(req(0x200));
  UNSIGNED_LONGS_EQUAL(0x8010u, (out[0].data[0] << 8) | out[0].data[1]);
  b.emu.faults().status_bits = 0;
  b.emu.faults().saturate_gage = 4;
  out = b.ask(req(0x200));
  UNSIGNED_LONGS_EQUAL(0x7Fu, out[0].data[6]);
  UNSIGNED_LONGS_EQUAL(0xFFu, out[0].data[7]);
}

TEST(AtiEmulator, SaturatesAtTheGageLimits) {
  AtiSensorEmulator emu(Bench::quiet(), [](double) { return WrenchSi{0, 0, -5000.0, 0, 0, 0}; });  // far beyond 580 N
  emu.on_frame(req(0x200), 0);
  for (auto g : emu.last_gages()) CHECK(g == 32767 || g == -32768 || std::abs(g) < 32767);
  int saturated = 0;
  for (auto g : emu.last_gages()) saturated += (g == 32767 || g == -32768) ? 1 : 0;
  CHECK(saturated >= 3);
}

TEST(AtiEmulator, FrameBitsWithStuffing) {
  // ID 0, DLC 0: 34 dominant bits before the CRC delimiter (CRC of zeros is zero): a stuff bit
  // after every 5 -> 6 stuff bits; + 13 fixed-form bits = 53.
  UNSIGNED_LONGS_EQUAL(53u, AtiSensorEmulator::frame_bits(req(0x000)));
  // Any frame lies between its unstuffed length 47 + 8 DLC and the worst case of one stuff bit
  // per 4 bits after the first 5 (34 + 8 DLC - 1) / 4.
  for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
    CanFrame f = req(0x200);
    f.dlc = dlc;
    for (int i = 0; i < dlc; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(0x5A + 37 * i);
    const auto bits = AtiSensorEmulator::frame_bits(f);
    CHECK(bits >= 47u + 8u * dlc);
    CHECK(bits <= 47u + 8u * dlc + (34u + 8u * dlc - 1u) / 4u);
  }
}

TEST(AtiEmulator, BusTimingDelaysAnswers) {
  AtiEmulatorConfig c = Bench::quiet();
  c.model_bus_timing = true;
  c.baud_code = 7;  // 250 kbit/s
  AtiSensorEmulator emu(c, [](double) { return WrenchSi{}; });
  emu.on_frame(req(0x200), 0);
  CanFrame f;
  CHECK_FALSE(emu.next_due(500'000, f));  // request + turnaround + frame 1 > 0.5 ms at 250 kbit/s
  CHECK(emu.next_due(1'000'000, f));
  UNSIGNED_LONGS_EQUAL(0x200u, f.id);
  CHECK(emu.next_due(1'400'000, f));
  UNSIGNED_LONGS_EQUAL(0x201u, f.id);
}
