// IWDG1 prescaler/reload choice (pure): never shorter than asked, within the 12-bit reload.
#include "hal/stm32h7/iwdg.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::stm32h7;

namespace {
// Timeout the hardware gives for (pr, rlr), in LSI periods (1/32 ms): (RLR + 1) * 4 * 2^PR.
// Exact integers: a double comparison would fail on rounding, not on the divider.
std::uint64_t timeout_lsi(std::uint32_t pr, std::uint32_t rlr) { return std::uint64_t{rlr + 1} * (4u << pr); }
}  // namespace

TEST_GROUP(IwdgDivider){};

TEST(IwdgDivider, FiftyMillisecondsUsesTheSmallestPrescaler) {
  std::uint32_t pr = 99, rlr = 0;
  CHECK(iwdg_divider(50, pr, rlr));
  LONGS_EQUAL(0, pr);     // /4: 8 kHz, 125 us resolution
  LONGS_EQUAL(399, rlr);  // 400 ticks = 50 ms exactly
}

TEST(IwdgDivider, EveryTimeoutIsAtLeastWhatWasAskedAndTight) {
  for (std::uint32_t ms = 1; ms <= 32000; ms += (ms < 100 ? 1 : 97)) {
    std::uint32_t pr = 0, rlr = 0;
    CHECK(iwdg_divider(ms, pr, rlr));
    CHECK(rlr <= 4095);
    CHECK(pr <= 6);
    const std::uint64_t t = timeout_lsi(pr, rlr), want = std::uint64_t{32} * ms;  // 32 LSI periods per ms
    CHECK(t >= want);
    CHECK(t < want + (4u << pr));  // at most one prescaled tick long
  }
}

TEST(IwdgDivider, OutOfRangeIsRefused) {
  std::uint32_t pr = 0, rlr = 0;
  CHECK(!iwdg_divider(0, pr, rlr));
  CHECK(!iwdg_divider(32769, pr, rlr));  // > 4096 * 256 / 32 kHz = 32.768 s
}
