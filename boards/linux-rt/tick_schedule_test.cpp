#include "boards/linux-rt/tick_schedule.hpp"

#include <CppUTest/TestHarness.h>

using bf::linuxrt::TickSchedule;

TEST_GROUP(TickSchedule){};

TEST(TickSchedule, WaitsUntilThePeriodThenIsDueOncePerPeriod) {
  TickSchedule t(1'000'000, 5'000'000);
  LONGS_EQUAL(1'000'000, t.wait_ns(5'000'000));
  CHECK_FALSE(t.due(5'999'999));
  LONGS_EQUAL(1, t.wait_ns(5'999'999));
  CHECK(t.due(6'000'000));
  CHECK_FALSE(t.due(6'000'001));  // an event right after a tick does not tick again
  LONGS_EQUAL(999'999, t.wait_ns(6'000'001));
  CHECK(t.due(7'000'000));
  LONGS_EQUAL(2, t.ticks());
  LONGS_EQUAL(0, t.missed());
}

TEST(TickSchedule, ALateWakeUpTicksOnceCountsWhatItSkippedAndStaysOnTheGrid) {
  TickSchedule t(1'000'000, 0);
  CHECK(t.due(3'500'000));  // deadlines 1, 2, 3 ms passed: one tick, two missed
  LONGS_EQUAL(2, t.missed());
  LONGS_EQUAL(500'000, t.wait_ns(3'500'000));  // next on the 1 ms grid: 4 ms
  CHECK_FALSE(t.due(3'999'999));
  CHECK(t.due(4'000'000));
  LONGS_EQUAL(2, t.missed());
}

TEST(TickSchedule, DueNowWaitsZero) {
  TickSchedule t(2'000'000, 0);
  LONGS_EQUAL(0, t.wait_ns(2'000'000));
  LONGS_EQUAL(0, t.wait_ns(9'000'000));
}
