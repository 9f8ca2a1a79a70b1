// The FDCAN1 driver's logic (hal/stm32h7/fdcan.cpp) against plain memory standing in for its
// register block and message RAM: what it writes where, how it walks the FIFOs' indices, how it
// counts errors and recovers from bus-off. The test plays the hardware's part by setting the
// status registers. Runs on the host and on the Cortex-M7 target (fake memory on both).
#include "hal/stm32h7/fdcan.hpp"

#include <array>
#include <cstdint>

#include "hal/stm32h7/regs.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::stm32h7;
using namespace bf::stm32h7::fdcan;

namespace {
alignas(8) std::array<std::uint32_t, 0x100 / 4> g_regs;
alignas(8) std::array<std::uint32_t, 2560> g_ram;
std::uint32_t& R(std::uint32_t off) { return g_regs[off / 4]; }
std::uint32_t* word(std::uint32_t w) { return &g_ram[w]; }
}  // namespace

TEST_GROUP(FdcanDriver) {
  Fdcan can{reinterpret_cast<std::uintptr_t>(g_regs.data()), reinterpret_cast<std::uintptr_t>(g_ram.data())};
  Layout l = default_layout();
  void setup() override {
    g_regs.fill(0);
    g_ram.fill(0xDEADBEEF);  // init must clear its share
    CHECK(can.init(FdcanConfig{}));
  }
};

TEST(FdcanDriver, InitProgramsBitTimingAndMessageRamAndLeavesInit) {
  LONGS_EQUAL(nbtp(bit_timing(80'000'000, 1'000'000, 750)), R(NBTP));
  LONGS_EQUAL(rxf0c(l), R(RXF0C));
  LONGS_EQUAL(txbc(l), R(TXBC));
  LONGS_EQUAL(sidfc(l, 0), R(SIDFC));
  LONGS_EQUAL(gfc(0), R(GFC));
  LONGS_EQUAL(0, R(CCCR) & (CCCR_INIT | CCCR_CCE | CCCR_FDOE | CCCR_BRSE));
  CHECK((R(CCCR) & CCCR_TXP) != 0);
  for (std::uint32_t w = 0; w < layout_words(l); ++w) LONGS_EQUAL(0, g_ram[w]);
  LONGS_EQUAL(0xDEADBEEF, g_ram[layout_words(l)]);  // FDCAN2's share untouched
  CHECK(!can.init(FdcanConfig{80'000'000, 3'000'000, 750, 10}));  // no exact timing
}

TEST(FdcanDriver, SendWritesTheElementAtThePutIndexAndRequestsIt) {
  R(TXFQS) = 3u << 16;  // put index 3, not full
  hal::CanFrame f;
  f.id = 0x200;
  f.dlc = 0;
  CHECK(hal::IoResult::Ok == can.send(f));
  const std::uint32_t* e = word(l.tx_words + 3 * kElementWords);
  LONGS_EQUAL(0x200u << 18, e[0]);
  LONGS_EQUAL(0, e[1]);
  LONGS_EQUAL(1u << 3, R(TXBAR));
  R(TXFQS) = TXFQS_TFQF;
  CHECK(hal::IoResult::WouldBlock == can.send(f));
  f.dlc = 9;
  CHECK(hal::IoResult::Error == can.send(f));
}

TEST(FdcanDriver, ReceiveReadsAtTheGetIndexAndAcknowledges) {
  hal::CanFrame f;
  CHECK(hal::IoResult::WouldBlock == can.receive(f));
  std::uint32_t* e = word(l.rx0_words + 5 * kElementWords);
  e[0] = 0x201u << 18;
  e[1] = 6u << 16;
  e[2] = 0x04030201u;
  e[3] = 0x00000605u;
  R(RXF0S) = (5u << 8) | 1u;  // get index 5, fill level 1
  CHECK(hal::IoResult::Ok == can.receive(f));
  LONGS_EQUAL(0x201, f.id);
  LONGS_EQUAL(6, f.dlc);
  LONGS_EQUAL(6, f.data[5]);
  LONGS_EQUAL(5, R(RXF0A));
}

TEST(FdcanDriver, FiltersGoToTheListAndRejectTheRest) {
  const hal::CanFilter two[] = {{0x200, 0x7F0}, {0x000, 0x7FF}};
  CHECK(hal::IoResult::Ok == can.set_filters(two));
  LONGS_EQUAL(std_filter(two[0]), *word(l.std_filter_words));
  LONGS_EQUAL(std_filter(two[1]), *word(l.std_filter_words + 1));
  LONGS_EQUAL(sidfc(l, 2), R(SIDFC));
  LONGS_EQUAL(gfc(2), R(GFC));
  LONGS_EQUAL(0, R(CCCR) & CCCR_INIT);
  std::array<hal::CanFilter, 17> many{};
  CHECK(hal::IoResult::Error == can.set_filters(many));
  const hal::CanFilter ext[] = {{0x800, 0x7FF}};
  CHECK(hal::IoResult::Error == can.set_filters(ext));
  LONGS_EQUAL(sidfc(l, 2), R(SIDFC));  // refused: unchanged
}

TEST(FdcanDriver, PollCountsOverflowsAndErrorFrames) {
  R(IR) = IR_RF0L;
  R(ECR) = (3u << 16) | (5u << 8) | 7u;
  can.poll();
  hal::CanStatus s = can.status();
  LONGS_EQUAL(1, s.rx_overflows);
  LONGS_EQUAL(3, s.error_frames);
  LONGS_EQUAL(7, s.tx_errors);
  LONGS_EQUAL(5, s.rx_errors);
  CHECK(hal::CanBusState::ErrorActive == s.state);
  R(ECR) = (2u << 16);
  can.poll();
  LONGS_EQUAL(5, can.status().error_frames);  // CEL clears on read in hardware: the driver accumulates
}

TEST(FdcanDriver, BusOffIsCountedOnceAndRecoveredAfterTheHoldoff) {
  // Hardware: bus-off sets PSR.BO and CCCR.INIT.
  R(PSR) = PSR_BO | PSR_EP;
  R(CCCR) |= CCCR_INIT;
  hal::CanFrame f;
  for (std::uint32_t i = 0; i < FdcanConfig{}.bus_off_holdoff_polls - 1; ++i) {
    can.poll();
    CHECK((R(CCCR) & CCCR_INIT) != 0);  // holding off
    CHECK(hal::IoResult::WouldBlock == can.send(f));
  }
  CHECK(hal::CanBusState::BusOff == can.status().state);
  LONGS_EQUAL(1, can.status().bus_off_count);
  can.poll();  // the holdoff is over: INIT cleared, the recovery sequence starts
  LONGS_EQUAL(0, R(CCCR) & CCCR_INIT);
  LONGS_EQUAL(1, can.status().bus_off_count);
  R(PSR) = 0;  // recovered
  can.poll();
  CHECK(hal::CanBusState::ErrorActive == can.status().state);
  R(PSR) = PSR_BO;  // a second bus-off is a second event
  can.poll();
  LONGS_EQUAL(2, can.status().bus_off_count);
}
