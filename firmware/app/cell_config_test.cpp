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

#include "firmware/app/cell_config_check.hpp"

TEST(CellConfig, DefaultsValidate) { CHECK(validate(default_cell_config()) == Fault::None); }

TEST(CellConfig, SelectionMatrixMustBeOneTranslationalAxis) {
  CellConfig c = default_cell_config();
  CHECK_EQUAL(2, force_axis(c));
  c.selection = {1, 0, 0, 0, 0, 0};
  CHECK_EQUAL(0, force_axis(c));
  CHECK(validate(c) == Fault::None);
  c.selection = {0, 0, 1, 1, 0, 0};  // torque control is not implemented
  CHECK(validate(c) == Fault::InvalidParameter);
  c.selection = {1, 0, 1, 0, 0, 0};
  CHECK(validate(c) == Fault::InvalidParameter);
  c.selection = {0, 0, 0, 0, 0, 0};
  CHECK(validate(c) == Fault::InvalidParameter);
  c.selection = {0, 0, 2, 0, 0, 0};
  CHECK(validate(c) == Fault::InvalidParameter);
}

TEST(CellConfig, ReferenceOutsideWorkingRangeIsRefused) {
  CellConfig c = default_cell_config();
  c.f_ref_n = 30_q16;
  CHECK(validate(c) == Fault::None);
  c.f_ref_n = 30_q16 + q16::from_raw(1);
  CHECK(validate(c) == Fault::ReferenceOutOfRange);
  c.f_ref_n = -q16::from_raw(1);
  CHECK(validate(c) == Fault::ReferenceOutOfRange);
}

TEST(CellConfig, StiffEnoughContactMakesDefaultGainsUnstable) {
  // Double the stiffness until eq. 21 fails: it must fail somewhere (the bound is 2 / L_p), and
  // the stiffness just below must still pass.
  CellConfig c = default_cell_config();
  q16 lp = c.contact_stiffness_n_per_mm;
  int doublings = 0;
  while (validate(c) == Fault::None && doublings < 12) {
    lp = lp * 2;
    c.contact_stiffness_n_per_mm = lp;
    ++doublings;
  }
  CHECK(validate(c) == Fault::UnstableGains);
  CHECK(doublings >= 1);
}

TEST(CellConfig, StructuralErrorsAreInvalidParameter) {
  const auto bad = [](auto edit) {
    CellConfig c = default_cell_config();
    edit(c);
    return validate(c) == Fault::InvalidParameter;
  };
  CHECK(bad([](CellConfig& c) { c.cycle_us = 5000; }));
  CHECK(bad([](CellConfig& c) { c.pid.tc_us = 12000; }));
  CHECK(bad([](CellConfig& c) { c.force_limit_n = 30_q16; }));
  CHECK(bad([](CellConfig& c) { c.contact_threshold_n = 0_q16; }));
  CHECK(bad([](CellConfig& c) { c.retract_clear_force_n = 3_q16; }));
  CHECK(bad([](CellConfig& c) { c.approach_speed_mm_s = 0_q16; }));
  CHECK(bad([](CellConfig& c) { c.retract_speed_mm_s = -1_q16; }));
  CHECK(bad([](CellConfig& c) { c.max_total_mm = 0.1_q16; }));
  CHECK(bad([](CellConfig& c) { c.sensor_timeout_us = 1000; }));
  CHECK(bad([](CellConfig& c) { c.rsi_missing_limit_cycles = 0; }));
  CHECK(bad([](CellConfig& c) { c.correction_frame = static_cast<CorrectionFrame>(9); }));
  CHECK(bad([](CellConfig& c) { c.stability_margin = 1_q16; }));
  CHECK(bad([](CellConfig& c) { c.f_ref_ramp_n_per_s = 0_q16; }));
  // The session detector's limits: rsi::valid() and not below the packets-missing limit.
  CHECK(bad([](CellConfig& c) { c.rsi.session.gap_cycles = 1'000'001; }));
  CHECK(bad([](CellConfig& c) { c.rsi.session.jump_cycles = 1'000'001; }));
  CHECK(bad([](CellConfig& c) { c.rsi.session.gap_cycles = c.rsi_missing_limit_cycles - 1u; }));
  CHECK(bad([](CellConfig& c) { c.rsi.session.jump_cycles = c.rsi_missing_limit_cycles - 1u; }));
  CellConfig ok = default_cell_config();
  ok.rsi.session.gap_cycles = ok.rsi.session.jump_cycles = ok.rsi_missing_limit_cycles;  // equal: accepted
  ok.rsi.session.use_ipoc = false;
  CHECK(validate(ok) == Fault::None);
}
