// The NETCANOEM driver against a scripted port: every answer is written byte by byte here from
// the manual's tables (not by the emulator), so the request sequence, the validation of each
// answer and the conversion are checked independently. Portable (runs on the M7 target too).
// The driver against the full emulator, with timing and fault injection, is in
// tests/host/ati_driver_emulator_test.cpp.
#include <array>
#include <cstdint>

#include "firmware/sensing/ati_driver.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::sensing;
using namespace bf::sensing::ati;
using hal::CanFrame;
using hal::IoResult;

namespace {

struct ScriptPort {
  std::array<CanFrame, 64> rx{};
  std::size_t rx_head = 0, rx_n = 0;
  std::array<CanFrame, 64> tx{};
  std::size_t tx_n = 0;
  hal::CanFilter filter{};
  bool refuse = false;
  IoResult send(const CanFrame& f) {
    if (refuse) return IoResult::WouldBlock;
    tx[tx_n++ % tx.size()] = f;
    return IoResult::Ok;
  }
  IoResult receive(CanFrame& f) {
    if (rx_n == 0) return IoResult::WouldBlock;
    f = rx[rx_head];
    rx_head = (rx_head + 1) % rx.size();
    --rx_n;
    return IoResult::Ok;
  }
  IoResult set_filters(std::span<const hal::CanFilter> f) {
    if (!f.empty()) filter = f[0];
    return IoResult::Ok;
  }
  hal::CanStatus status() const { return {}; }
  void push(std::uint32_t id, std::uint8_t dlc, std::initializer_list<std::uint8_t> b) {
    CanFrame f;
    f.id = id;
    f.dlc = dlc;
    std::size_t i = 0;
    for (auto x : b) f.data[i++] = x;
    rx[(rx_head + rx_n++) % rx.size()] = f;
  }
  const CanFrame& last() const { return tx[(tx_n - 1) % tx.size()]; }
};
static_assert(hal::CanPort<ScriptPort>);

// Diagonal calibration: M[i][i] = 10000.0f (bytes 46 1C 40 00), everything else 0.0f, so with
// CpF = CpT = 1e6 each axis reads 0.01 per count of its own gage.
void answer_matrix_row(ScriptPort& p, std::uint8_t row) {
  for (std::uint8_t k = 0; k < 3; ++k) {
    std::uint8_t d[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    if (row / 2 == k) {
      const std::size_t at = (row % 2) * 4;
      d[at] = 0x46;
      d[at + 1] = 0x1C;
      d[at + 2] = 0x40;
    }
    p.push(0x202u + k, 8, {d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]});
  }
}

struct Bench {
  ScriptPort port;
  FaultLog log;
  AtiDriver<ScriptPort> drv;
  std::uint64_t t = 0;
  explicit Bench(const AtiDriverConfig& c = AtiDriverConfig{}) : drv(port, c, log) {}
  // Polls once and returns the frame the driver sent, if any.
  bool step(CanFrame& sent) {
    const std::size_t before = port.tx_n;
    drv.poll(t);
    t += 50'000;
    if (port.tx_n == before) return false;
    sent = port.last();
    return true;
  }
  // Answers every start-up request as a healthy board would (firmware 3.8).
  void run_startup() {
    drv.start(t);
    CanFrame r;
    for (int i = 0; i < 100 && drv.core().state() == AtiState::Startup; ++i) {
      if (!step(r)) continue;
      switch (r.id) {
        case 0x20F: port.push(0x20F, 4, {0x03, 0x08, 0x00, 0x05}); break;
        case 0x206: port.push(0x206, 1, {r.data[0]}); break;
        case 0x202: answer_matrix_row(port, r.data[0]); break;
        case 0x205: port.push(0x205, 8, {'F', 'T', '0', '0', '0', '4', '2', ' '}); break;
        case 0x207: port.push(0x207, 8, {0x00, 0x0F, 0x42, 0x40, 0x00, 0x0F, 0x42, 0x40}); break;
        case 0x208: port.push(0x208, 2, {0x02, 0x03}); break;
        case 0x200: sg_requested = true; break;  // the first poll goes out as soon as it is running
        default: FAIL("unexpected start-up request");
      }
    }
  }
  // Steps until the driver has sent an SG request (or one is already out).
  bool wait_sg_request() {
    CanFrame r;
    for (int i = 0; i < 400 && !sg_requested; ++i)
      if (step(r) && r.id == 0x200) {
        CHECK(r.dlc == 0);
        sg_requested = true;
      }
    const bool ok = sg_requested;
    sg_requested = false;
    return ok;
  }
  bool sg_requested = false;
};

}  // namespace

TEST_GROUP(AtiDriver){};

TEST(AtiDriver, StartupSequenceAndFilter) {
  Bench b;
  b.drv.start(0);
  UNSIGNED_LONGS_EQUAL(0x200u, b.port.filter.id);
  UNSIGNED_LONGS_EQUAL(0x7F0u, b.port.filter.mask);
  // The order of requests: version, set calibration, rows 0..5, serial, counts, units.
  const std::uint32_t want_ids[] = {0x20F, 0x206, 0x202, 0x202, 0x202, 0x202, 0x202, 0x202, 0x205, 0x207, 0x208};
  std::size_t n = 0;
  b.run_startup();
  for (std::size_t i = 0; i < b.port.tx_n && n < 11; ++i, ++n) UNSIGNED_LONGS_EQUAL(want_ids[n], b.port.tx[i].id);
  LONGS_EQUAL(11, n);
  UNSIGNED_LONGS_EQUAL(1u, b.port.tx[1].dlc);  // set calibration carries the slot
  UNSIGNED_LONGS_EQUAL(0u, b.port.tx[1].data[0]);
  for (std::uint8_t r = 0; r < 6; ++r) UNSIGNED_LONGS_EQUAL(r, b.port.tx[2 + r].data[0]);
  CHECK(b.drv.core().state() == AtiState::Running);
  STRCMP_EQUAL("FT00042 ", b.drv.core().board().serial.data());
  CHECK(b.log.latched() == Fault::None);
}

TEST(AtiDriver, SgSampleConvertsThroughTheMatrix) {
  Bench b;
  b.run_startup();
  CHECK(b.wait_sg_request());
  // status 0, sg0 = 1000, sg2 = -2000, sg4 = 300 | sg1 = 0x7FFE, sg3 = 5, sg5 = -1
  b.port.push(0x200, 8, {0x00, 0x00, 0x03, 0xE8, 0xF8, 0x30, 0x01, 0x2C});
  b.port.push(0x201, 6, {0x7F, 0xFE, 0x00, 0x05, 0xFF, 0xFF});
  b.drv.poll(b.t);
  AtiSample s;
  CHECK(b.drv.pop(s));
  CHECK(s.trusted);
  const double want[6] = {10.0, 327.66, -20.0, 0.05, 3.0, -0.01};
  for (int i = 0; i < 6; ++i) DOUBLES_EQUAL(want[i], s.wrench[static_cast<std::size_t>(i)].to_double(), 1.0 / 65536.0);
  CHECK_FALSE(b.drv.pop(s));
}

TEST(AtiDriver, EchoMismatchRetriesThenFails) {
  AtiDriverConfig c;
  c.calibration_slot = 3;
  Bench b(c);
  b.drv.start(0);
  CanFrame r;
  int echoes = 0;
  for (int i = 0; i < 400 && b.drv.core().state() == AtiState::Startup; ++i) {
    if (!b.step(r)) continue;
    if (r.id == 0x20F) b.port.push(0x20F, 4, {0x03, 0x08, 0x00, 0x05});
    if (r.id == 0x206) {
      UNSIGNED_LONGS_EQUAL(3u, r.data[0]);
      b.port.push(0x206, 1, {0x00});  // the board stayed on slot 0
      ++echoes;
    }
  }
  LONGS_EQUAL(3, echoes);  // startup_attempts
  CHECK(b.drv.core().state() == AtiState::Failed);
  UNSIGNED_LONGS_EQUAL(3, b.log.count(Fault::SensorBadFrame));
  UNSIGNED_LONGS_EQUAL(1, b.log.count(Fault::SensorStartupFailed));
}

TEST(AtiDriver, MatrixFramesOutOfOrderAreRejected) {
  Bench b;
  b.drv.start(0);
  CanFrame r;
  bool swapped_once = false;
  for (int i = 0; i < 400 && b.drv.core().state() == AtiState::Startup; ++i) {
    if (!b.step(r)) continue;
    switch (r.id) {
      case 0x20F: b.port.push(0x20F, 4, {0x03, 0x06, 0x00, 0x01}); break;  // fw 3.6: no counts/units requests
      case 0x206: b.port.push(0x206, 1, {r.data[0]}); break;
      case 0x202:
        if (r.data[0] == 4 && !swapped_once) {
          swapped_once = true;
          b.port.push(0x203, 8, {0, 0, 0, 0, 0, 0, 0, 0});
          b.port.push(0x202, 8, {0, 0, 0, 0, 0, 0, 0, 0});
          b.port.push(0x204, 8, {0, 0, 0, 0, 0, 0, 0, 0});
        } else {
          answer_matrix_row(b.port, r.data[0]);
        }
        break;
      case 0x205: b.port.push(0x205, 8, {'A', 'B', 'C', 'D', 'E', 'F', 'G', 'H'}); break;
      case 0x200: break;
      default: FAIL("fw 3.6 must not be asked for counts or units");
    }
  }
  CHECK(b.drv.core().state() == AtiState::Running);
  UNSIGNED_LONGS_EQUAL(1, b.log.count(Fault::SensorFrameOrder));
  UNSIGNED_LONGS_EQUAL(1000000u, b.drv.core().board().counts.force);
}

TEST(AtiDriver, MalformedSgAnswersNeverBecomeSamples) {
  Bench b;
  b.run_startup();
  AtiSample s;
  auto next_request = [&] { CHECK(b.wait_sg_request()); };
  // 1. duplicate frame 1
  next_request();
  b.port.push(0x200, 8, {0, 0, 0, 1, 0, 2, 0, 3});
  b.port.push(0x200, 8, {0, 0, 0, 1, 0, 2, 0, 3});
  b.port.push(0x201, 6, {0, 4, 0, 5, 0, 6});
  b.drv.poll(b.t);
  CHECK_FALSE(b.drv.pop(s));
  UNSIGNED_LONGS_EQUAL(1, b.log.count(Fault::SensorFrameOrder));
  // 2. RTR frame 2
  next_request();
  b.port.push(0x200, 8, {0, 0, 0, 1, 0, 2, 0, 3});
  b.port.push(0x201, 6, {0, 4, 0, 5, 0, 6});
  b.port.rx[(b.port.rx_head + 1) % b.port.rx.size()].rtr = true;
  b.drv.poll(b.t);
  CHECK_FALSE(b.drv.pop(s));
  UNSIGNED_LONGS_EQUAL(1, b.log.count(Fault::SensorBadFrame));
  // 3. frame 1 with DLC 7
  next_request();
  b.port.push(0x200, 7, {0, 0, 0, 1, 0, 2, 0});
  b.port.push(0x201, 6, {0, 4, 0, 5, 0, 6});
  b.drv.poll(b.t);
  CHECK_FALSE(b.drv.pop(s));
  UNSIGNED_LONGS_EQUAL(2, b.log.count(Fault::SensorBadFrame));
  // 4. an answer to nothing (a stray matrix frame while running)
  b.port.push(0x203, 8, {0, 0, 0, 0, 0, 0, 0, 0});
  b.drv.poll(b.t);
  UNSIGNED_LONGS_EQUAL(3, b.log.count(Fault::SensorBadFrame));
  // 5. a good one still works
  next_request();
  b.port.push(0x200, 8, {0, 0, 0, 100, 0, 0, 0, 0});
  b.port.push(0x201, 6, {0, 0, 0, 0, 0, 0});
  b.drv.poll(b.t);
  CHECK(b.drv.pop(s));
  DOUBLES_EQUAL(1.0, s.wrench[0].to_double(), 1e-4);
  // Frames of other boards are none of the driver's business.
  b.port.push(0x311, 6, {0, 0, 0, 0, 0, 0});
  b.drv.poll(b.t);
  UNSIGNED_LONGS_EQUAL(3, b.log.count(Fault::SensorBadFrame));
}

TEST(AtiDriver, FifoOverrunDropsOldestAndCounts) {
  AtiDriverConfig c;
  c.stuck_samples = 0;
  Bench b(c);
  b.run_startup();
  int answered = 0;
  for (int i = 0; i < 10; ++i)
    if (b.wait_sg_request()) {
      b.port.push(0x200, 8, {0, 0, 0, static_cast<std::uint8_t>(answered), 0, 0, 0, 0});
      b.port.push(0x201, 6, {0, 0, 0, 0, 0, 0});
      ++answered;
    }
  b.drv.poll(b.t);
  UNSIGNED_LONGS_EQUAL(2u, b.drv.core().stats().fifo_overruns);
  AtiSample s;
  CHECK(b.drv.pop(s));
  LONGS_EQUAL(2, s.gages[0]);  // samples 0 and 1 were overwritten
  UNSIGNED_LONGS_EQUAL(2u, s.seq);
}

TEST(AtiDriver, RefusedSendIsRetried) {
  Bench b;
  b.drv.start(0);
  b.port.refuse = true;
  CanFrame r;
  for (int i = 0; i < 10; ++i) CHECK_FALSE(b.step(r));
  b.port.refuse = false;
  CHECK(b.step(r));
  UNSIGNED_LONGS_EQUAL(0x20Fu, r.id);
  UNSIGNED_LONGS_EQUAL(0, b.log.count(Fault::SensorStartupFailed));
}

// The sensor counts as lost (101) after lost_after unanswered requests AND lost_timeout_ns without a
// complete answer: the runtime sets the latter from limits.sensor_timeout_us, so a silence shorter
// than the cell's configured timeout never latches 101, in IDLE either.
TEST(AtiDriver, LostNeedsTheConfiguredTimeoutAsWellAsTheRequestCount) {
  AtiDriverConfig c;
  c.lost_after = 10;  // 10 x 2 ms response timeout: about 20 ms of silence alone
  c.lost_timeout_ns = 100'000'000;
  Bench b(c);
  b.run_startup();
  CHECK(b.drv.core().state() == AtiState::Running);
  const std::uint64_t silent_from = b.t;
  CanFrame r;
  while (b.t - silent_from < 60'000'000) (void)b.step(r);  // 60 ms, no answer
  UNSIGNED_LONGS_EQUAL(0, b.log.count(Fault::SensorTimeout));
  CHECK(b.drv.core().state() == AtiState::Running);
  while (b.t - silent_from < 110'000'000) (void)b.step(r);  // past 100 ms
  UNSIGNED_LONGS_EQUAL(1, b.log.count(Fault::SensorTimeout));
  CHECK(b.drv.core().state() == AtiState::Lost);

  AtiDriverConfig count_only = c;  // without the time limit: the request count alone, ~20 ms
  count_only.lost_timeout_ns = 0;
  Bench q(count_only);
  q.run_startup();
  const std::uint64_t t0 = q.t;
  while (q.t - t0 < 60'000'000) (void)q.step(r);
  UNSIGNED_LONGS_EQUAL(1, q.log.count(Fault::SensorTimeout));
}

TEST(AtiDriver, ConfigValidation) {
  AtiDriverConfig c;
  CHECK(validate(c));
  c.base_id = 0x80;
  CHECK_FALSE(validate(c));
  c = AtiDriverConfig{};
  c.calibration_slot = 16;
  CHECK_FALSE(validate(c));
  c = AtiDriverConfig{};
  c.baud_code = 3;  // 500 kbit/s: 0.61 ms per sample, 1 kHz fits
  CHECK(validate(c));
  c.baud_code = 7;  // 250 kbit/s: 1.22 ms, 1 kHz does not
  CHECK_FALSE(validate(c));
  c.poll_period_ns = 1'250'000;
  CHECK(validate(c));
  c = AtiDriverConfig{};
  c.bias.samples = 0;
  CHECK_FALSE(validate(c));
  c = AtiDriverConfig{};
  c.units_before_3_7.force = 0;
  CHECK_FALSE(validate(c));
  UNSIGNED_LONGS_EQUAL(305000u, static_cast<unsigned>(min_poll_period_ns(1)));
}

TEST(AtiDriver, SetBiasIsClampedToTheGageRange) {
  Bench b;
  GageBias g;
  g.q8 = {INT32_MAX, INT32_MIN, 0, 256, -256, 1};
  g.captured = true;
  b.drv.core().set_bias(g);
  LONGS_EQUAL(32768 * 256, b.drv.core().bias().q8[0]);
  LONGS_EQUAL(-32768 * 256, b.drv.core().bias().q8[1]);
  LONGS_EQUAL(256, b.drv.core().bias().q8[3]);
}
