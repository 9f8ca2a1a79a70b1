// Host tests of the FDCAN driver's pure part: bit timing, message RAM layout, element encoding.
#include "hal/stm32h7/fdcan_layout.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::stm32h7::fdcan;

TEST_GROUP(FdcanLayout){};

TEST(FdcanLayout, OneMbitFrom80MHzSamplesAt75Percent) {
  const BitTiming t = bit_timing(80'000'000, 1'000'000, 750);
  CHECK(t.brp != 0);
  const std::uint32_t tq = 1 + t.tseg1 + t.tseg2;
  LONGS_EQUAL(80'000'000, t.brp * tq * 1'000'000);
  LONGS_EQUAL(750, 1000 * (1 + t.tseg1) / tq);
  LONGS_EQUAL(t.tseg2, t.sjw);
  // 80 quanta at brp 1: NSJW = 19, NBRP = 0, NTSEG1 = 58, NTSEG2 = 19
  LONGS_EQUAL(1, t.brp);
  LONGS_EQUAL((19u << 25) | (0u << 16) | (58u << 8) | 19u, nbtp(t));
}

TEST(FdcanLayout, OtherRatesAndImpossibleOnes) {
  const BitTiming t500 = bit_timing(80'000'000, 500'000, 875);
  CHECK(t500.brp != 0);
  LONGS_EQUAL(80'000'000, t500.brp * (1 + t500.tseg1 + t500.tseg2) * 500'000);
  LONGS_EQUAL(875, 1000 * (1 + t500.tseg1) / (1 + t500.tseg1 + t500.tseg2));
  LONGS_EQUAL(0, bit_timing(80'000'000, 3'000'000, 750).brp);  // 26.7 quanta: no exact division
  LONGS_EQUAL(0, bit_timing(8'000'000, 1'000'000 + 1, 750).brp);
}

TEST(FdcanLayout, MessageRamSectionsDoNotOverlapAndFit) {
  const Layout l = default_layout();
  CHECK(l.std_filter_words + l.std_filters <= l.rx0_words);
  CHECK(l.rx0_words + l.rx0_elements * kElementWords <= l.tx_words);
  CHECK(layout_words(l) * 4 <= 10 * 1024 / 2);  // FDCAN1 keeps to half of the shared 10 KiB
  CHECK(l.tx_elements <= 32);
  CHECK(l.rx0_elements <= 64);
  LONGS_EQUAL((32u << 16) | (16u * 4), rxf0c(l));
  LONGS_EQUAL((16u << 24) | ((16u + 32u * 4u) * 4u), txbc(l));
  LONGS_EQUAL((3u << 16) | 0u, sidfc(l, 3));
}

TEST(FdcanLayout, StandardFrameRoundTripsThroughTxAndRxElements) {
  hal::CanFrame f;
  f.id = 0x1B5;
  f.dlc = 7;
  f.data = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x00};
  const Element e = tx_element(f);
  LONGS_EQUAL(0x1B5u << 18, e.w[0]);
  LONGS_EQUAL(7u << 16, e.w[1]);
  LONGS_EQUAL(0x44332211u, e.w[2]);
  LONGS_EQUAL(0x00776655u, e.w[3]);
  const hal::CanFrame g = rx_frame(e);
  LONGS_EQUAL(f.id, g.id);
  LONGS_EQUAL(f.dlc, g.dlc);
  CHECK(!g.extended);
  CHECK(!g.rtr);
  for (std::size_t i = 0; i < 8; ++i) LONGS_EQUAL(f.data[i], g.data[i]);
}

TEST(FdcanLayout, ExtendedRemoteAndOverlongDlc) {
  hal::CanFrame f;
  f.id = 0x1ABCDEF0 & 0x1FFFFFFF;
  f.extended = true;
  f.rtr = true;
  f.dlc = 0;
  const Element e = tx_element(f);
  LONGS_EQUAL((1u << 30) | (1u << 29) | f.id, e.w[0]);
  const hal::CanFrame g = rx_frame(e);
  CHECK(g.extended);
  CHECK(g.rtr);
  LONGS_EQUAL(f.id, g.id);
  Element big;
  big.w[1] = 15u << 16;  // classic DLC 9..15 still carries 8 bytes
  big.w[2] = 0x04030201u;
  big.w[3] = 0x08070605u;
  const hal::CanFrame h = rx_frame(big);
  LONGS_EQUAL(15, h.dlc);
  LONGS_EQUAL(8, h.data[7]);
}

TEST(FdcanLayout, FilterElementsAndGlobalFilter) {
  LONGS_EQUAL((2u << 30) | (1u << 27) | (0x1B0u << 16) | 0x7F0u, std_filter({0x1B0, 0x7F0}));
  LONGS_EQUAL((2u << 30) | (1u << 27) | (0x7FFu << 16) | 0x7FFu, std_filter({0xFFFF, 0xFFFF}));  // masked to 11 bits
  LONGS_EQUAL((0u << 4) | (2u << 2) | 3u, gfc(0));  // no filters: accept all standard frames
  LONGS_EQUAL((2u << 4) | (2u << 2) | 3u, gfc(2));  // filters: reject the rest
}

TEST(FdcanLayout, BusStateFromPsrAndCountersFromEcr) {
  CHECK(hal::CanBusState::ErrorActive == bus_state(0));
  CHECK(hal::CanBusState::ErrorWarning == bus_state(1u << 6));
  CHECK(hal::CanBusState::ErrorPassive == bus_state((1u << 5) | (1u << 6)));
  CHECK(hal::CanBusState::BusOff == bus_state((1u << 7) | (1u << 5)));
  const std::uint32_t ecr = (17u << 16) | (1u << 15) | (0x7Fu << 8) | 0xF8u;
  LONGS_EQUAL(0xF8, tec(ecr));
  LONGS_EQUAL(0x7F, rec(ecr));
  LONGS_EQUAL(17, cel(ecr));
}
