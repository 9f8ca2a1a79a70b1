// Tare capture (bias.hpp): the rounded mean with 8 fraction bits, refusals, limits.
#include <cstdint>

#include "firmware/sensing/bias.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::sensing;

TEST_GROUP(Bias){};

TEST(Bias, MeanWithFractionBits) {
  BiasCapture c;
  CHECK(c.start(BiasCaptureConfig{3}, false) == TareResult::Started);
  GageBias b;
  CHECK_FALSE(c.add(RawGages{1, -1, 100, -32768, 32767, 0}, b));
  CHECK_FALSE(c.add(RawGages{2, -2, 100, -32768, 32767, 0}, b));
  CHECK(c.add(RawGages{2, -2, 101, -32768, 32767, 1}, b));
  CHECK(b.captured);
  CHECK_FALSE(c.busy());
  LONGS_EQUAL(427, b.q8[0]);   // 5/3 * 256 = 426.67 -> 427
  LONGS_EQUAL(-427, b.q8[1]);  // symmetric
  LONGS_EQUAL(25685, b.q8[2]);  // 100.333 * 256 = 25685.33
  LONGS_EQUAL(-32768 * 256, b.q8[3]);
  LONGS_EQUAL(32767 * 256, b.q8[4]);
  LONGS_EQUAL(85, b.q8[5]);  // 85.33
}

TEST(Bias, RefusesInContactBusyAndBadCounts) {
  BiasCapture c;
  CHECK(c.start(BiasCaptureConfig{10}, true) == TareResult::RefusedInContact);
  CHECK_FALSE(c.busy());
  CHECK(c.start(BiasCaptureConfig{0}, false) == TareResult::InvalidConfig);
  CHECK(c.start(BiasCaptureConfig{kMaxBiasSamples + 1}, false) == TareResult::InvalidConfig);
  CHECK(c.start(BiasCaptureConfig{10}, false) == TareResult::Started);
  CHECK(c.start(BiasCaptureConfig{10}, false) == TareResult::RefusedBusy);
  c.cancel();
  CHECK_FALSE(c.busy());
  GageBias b;
  CHECK_FALSE(c.add(RawGages{}, b));  // not capturing: ignored
  CHECK_FALSE(b.captured);
}

TEST(Bias, LargestCaptureAtFullScale) {
  BiasCapture c;
  CHECK(c.start(BiasCaptureConfig{kMaxBiasSamples}, false) == TareResult::Started);
  GageBias b;
  bool done = false;
  for (std::uint32_t i = 0; i < kMaxBiasSamples; ++i) done = c.add(RawGages{-32768, 32767, -32768, 32767, 0, 1}, b);
  CHECK(done);
  LONGS_EQUAL(-32768 * 256, b.q8[0]);
  LONGS_EQUAL(32767 * 256, b.q8[1]);
  LONGS_EQUAL(256, b.q8[5]);
}
