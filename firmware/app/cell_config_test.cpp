#include "firmware/app/cell_config.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;
using namespace bf::fx::literals;

TEST_GROUP(CellConfig){};

TEST(CellConfig, DefaultsAreThePapersAndKukasNumbers) {
  constexpr CellConfig c = default_cell_config();
  CHECK(c.f_ref_n == 15_q16);
  CHECK(c.working_range_min_n == 0_q16);
  CHECK(c.working_range_max_n == 30_q16);
  CHECK(c.max_total_mm == 5_q16);
  CHECK(c.max_total_deg == 5_q16);
  const std::array<std::uint8_t, kAxes> s{0, 0, 1, 0, 0, 0};
  CHECK(c.selection == s);
  CHECK(c.correction_frame == CorrectionFrame::Base);
  CHECK_EQUAL(c.cycle_us, c.pid.tc_us);
  CHECK_EQUAL(c.cycle_us, c.speed_gain.tc_us);
}
