#include "hal/virtual/virtual_can.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

namespace {
CanFrame frame(std::uint32_t id, std::uint8_t b0 = 0) {
  CanFrame f;
  f.id = id;
  f.dlc = 1;
  f.data[0] = b0;
  return f;
}
}  // namespace

TEST_GROUP(VirtualCan) {
  VirtualCanBus bus;
  VirtualClock clock;
  VirtualCanPort* a = nullptr;
  VirtualCanPort* b = nullptr;
  void setup() override {
    a = bus.attach();
    b = bus.attach();
  }
};

TEST(VirtualCan, DeliversToOthersNotToSender) {
  CHECK(a->send(frame(0x123, 7)) == IoResult::Ok);
  CanFrame r;
  CHECK(a->receive(r) == IoResult::WouldBlock);
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(0x123, r.id);
  UNSIGNED_LONGS_EQUAL(7, r.data[0]);
}

TEST(VirtualCan, FiltersAndBadDlc) {
  const CanFilter f[] = {{0x200, 0x7F0}};
  CHECK(b->set_filters(f) == IoResult::Ok);
  (void)a->send(frame(0x123));
  (void)a->send(frame(0x20A));
  CanFrame r;
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(0x20A, r.id);
  CHECK(b->receive(r) == IoResult::WouldBlock);
  CanFrame bad = frame(0x1);
  bad.dlc = 9;
  CHECK(a->send(bad) == IoResult::Error);
}

TEST(VirtualCan, RxOverflowCounted) {
  for (std::size_t i = 0; i < VirtualCanPort::kQueue + 3; ++i) (void)a->send(frame(0x10));
  UNSIGNED_LONGS_EQUAL(3, b->status().rx_overflows);
  UNSIGNED_LONGS_EQUAL(VirtualCanPort::kQueue, b->pending());
}

TEST(VirtualCan, DelayHoldsFramesUntilClockPasses) {
  bus.set_clock(&clock);
  bus.set_delay_ns(500'000);
  (void)a->send(frame(0x1, 1));
  clock.advance_us(100);
  (void)a->send(frame(0x1, 2));
  CanFrame r;
  CHECK(b->receive(r) == IoResult::WouldBlock);
  UNSIGNED_LONGS_EQUAL(2, bus.in_flight());
  clock.advance_us(400);  // t = 500 us: first due, second at 600 us
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(1, r.data[0]);
  CHECK(b->receive(r) == IoResult::WouldBlock);
  clock.advance_us(100);
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(2, r.data[0]);
}

TEST(VirtualCan, LateFrameHoldsBackLaterFramesInOrder) {
  bus.set_clock(&clock);
  bus.delay_every(2, 1'000'000);  // frame 2 is 1 ms late
  (void)a->send(frame(0x1, 1));
  (void)a->send(frame(0x1, 2));
  (void)a->send(frame(0x1, 3));
  CanFrame r;
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(1, r.data[0]);
  CHECK(b->receive(r) == IoResult::WouldBlock);  // 3 must not overtake 2
  clock.advance_us(1000);
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(2, r.data[0]);
  CHECK(b->receive(r) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(3, r.data[0]);
}

TEST(VirtualCan, DelayWithoutClockIsImmediate) {
  bus.set_delay_ns(1'000'000);
  (void)a->send(frame(0x1));
  UNSIGNED_LONGS_EQUAL(1, b->pending());
}

TEST(VirtualCan, ErrorCountersDriveState) {
  b->inject_error_counters(96, 0);
  CHECK(b->status().state == CanBusState::ErrorWarning);
  b->inject_error_counters(10, 128);
  CHECK(b->status().state == CanBusState::ErrorPassive);
  UNSIGNED_LONGS_EQUAL(128, b->status().rx_errors);
  b->inject_error_counters(256, 0);
  CHECK(b->status().state == CanBusState::BusOff);
  UNSIGNED_LONGS_EQUAL(1, b->status().bus_off_count);
  UNSIGNED_LONGS_EQUAL(3, b->status().error_frames);
  CHECK(b->send(frame(0x1)) == IoResult::Error);
  b->force_bus_off(false);
  CHECK(b->status().state == CanBusState::ErrorActive);
  CHECK(b->send(frame(0x1)) == IoResult::Ok);
}

TEST(VirtualCan, BusOffNodeReceivesNothing) {
  b->force_bus_off(true);
  b->force_bus_off(true);  // still one bus-off event
  UNSIGNED_LONGS_EQUAL(1, b->status().bus_off_count);
  (void)a->send(frame(0x1));
  UNSIGNED_LONGS_EQUAL(0, b->pending());
}

TEST(VirtualCan, DropAndCorruptEveryNth) {
  bus.drop_every(3);
  bus.corrupt_every(2);
  for (int i = 0; i < 6; ++i) (void)a->send(frame(0x1, 0x10));
  UNSIGNED_LONGS_EQUAL(2, bus.frames_dropped());
  UNSIGNED_LONGS_EQUAL(4, b->pending());
  CanFrame r;
  int flipped = 0;
  while (b->receive(r) == IoResult::Ok) flipped += (r.data[0] == 0x11);
  LONGS_EQUAL(2, flipped);  // frames 2 and 4 (6 was dropped)
}
