// NETCANOEM framing against frames written byte by byte from manual 9610-05-1030 (section 7,
// Tables 4.2 and 4.3), not produced by any encoder in this repository.
#include <cstdint>

#include "firmware/sensing/ati_protocol.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::sensing::ati;
using bf::hal::CanFrame;

namespace {
CanFrame frame(std::uint32_t id, std::uint8_t dlc, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}
}  // namespace

TEST_GROUP(AtiProtocol){};

TEST(AtiProtocol, IdsAreBaseShiftedOrOpcode) {
  UNSIGNED_LONGS_EQUAL(0x200u, can_id(0x20, Op::ReadSg));
  UNSIGNED_LONGS_EQUAL(0x201u, can_id(0x20, Op::SgFrame2));
  UNSIGNED_LONGS_EQUAL(0x20Fu, can_id(0x20, Op::FirmwareVersion));
  UNSIGNED_LONGS_EQUAL(0x7FCu, can_id(0x7F, Op::Reset));
  UNSIGNED_LONGS_EQUAL(0x005u, can_id(0x00, Op::SerialNumber));
  UNSIGNED_LONGS_EQUAL(0x20u, base_of(0x20E));
  UNSIGNED_LONGS_EQUAL(0xEu, opcode_of(0x20E));
  const auto flt = base_filter(0x20);
  CHECK((0x20Au & flt.mask) == (flt.id & flt.mask));
  CHECK((0x210u & flt.mask) != (flt.id & flt.mask));
  CHECK((0x1FFu & flt.mask) != (flt.id & flt.mask));
}

TEST(AtiProtocol, BitRateCodes) {
  UNSIGNED_LONGS_EQUAL(2000000u, bit_rate_of(0));
  UNSIGNED_LONGS_EQUAL(1000000u, bit_rate_of(1));
  UNSIGNED_LONGS_EQUAL(500000u, bit_rate_of(3));
  UNSIGNED_LONGS_EQUAL(250000u, bit_rate_of(7));
  UNSIGNED_LONGS_EQUAL(125000u, bit_rate_of(15));
}

TEST(AtiProtocol, RequestsHavePayloadLengthDlcAndNoRtr) {
  CanFrame r = request(0x20, Op::ReadSg);
  UNSIGNED_LONGS_EQUAL(0x200u, r.id);
  UNSIGNED_LONGS_EQUAL(0u, r.dlc);
  CHECK_FALSE(r.rtr);
  CHECK_FALSE(r.extended);
  r = request(0x20, Op::MatrixRow, 3);
  UNSIGNED_LONGS_EQUAL(0x202u, r.id);
  UNSIGNED_LONGS_EQUAL(1u, r.dlc);
  UNSIGNED_LONGS_EQUAL(3u, r.data[0]);
  r = request(0x21, Op::SetCalibration, 15);
  UNSIGNED_LONGS_EQUAL(0x216u, r.id);
  UNSIGNED_LONGS_EQUAL(15u, r.data[0]);
}

TEST(AtiProtocol, SgFramesDecodeBigEndianAndReorder) {
  // Frame 1: status 0x8002, sg0 = 0x1234, sg2 = 0xFFFE (-2), sg4 = 0x8000 (-32768).
  const CanFrame f1 = frame(0x200, 8, {0x80, 0x02, 0x12, 0x34, 0xFF, 0xFE, 0x80, 0x00});
  // Frame 2: sg1 = 0x7FFF, sg3 = 0x0001, sg5 = 0xABCD (-21555).
  const CanFrame f2 = frame(0x201, 6, {0x7F, 0xFF, 0x00, 0x01, 0xAB, 0xCD});
  CHECK(check_frame(f1, 0x200, 8) == Check::Ok);
  CHECK(check_frame(f2, 0x201, 6) == Check::Ok);
  const SgFrame1 a = parse_sg1(f1);
  const SgFrame2 b = parse_sg2(f2);
  UNSIGNED_LONGS_EQUAL(0x8002u, a.status);
  const Gages g = reorder(a, b);
  LONGS_EQUAL(4660, g[0]);
  LONGS_EQUAL(32767, g[1]);
  LONGS_EQUAL(-2, g[2]);
  LONGS_EQUAL(1, g[3]);
  LONGS_EQUAL(-32768, g[4]);
  LONGS_EQUAL(-21555, g[5]);
}

TEST(AtiProtocol, CheckFrameRejectsWrongShape) {
  CanFrame f = frame(0x201, 5, {0, 0, 0, 0, 0});
  CHECK(check_frame(f, 0x201, 6) == Check::WrongDlc);
  CHECK(check_frame(f, 0x200, 5) == Check::WrongId);
  f.dlc = 6;
  f.rtr = true;
  CHECK(check_frame(f, 0x201, 6) == Check::WrongFormat);
  f.rtr = false;
  f.extended = true;
  CHECK(check_frame(f, 0x201, 6) == Check::WrongFormat);
}

TEST(AtiProtocol, MatrixFrameCarriesTwoFloats) {
  // 1.0f = 3F 80 00 00, -2.5f = C0 20 00 00
  const CanFrame f = frame(0x203, 8, {0x3F, 0x80, 0x00, 0x00, 0xC0, 0x20, 0x00, 0x00});
  const FloatPair p = parse_matrix_frame(f);
  UNSIGNED_LONGS_EQUAL(0x3F800000u, p.first);
  UNSIGNED_LONGS_EQUAL(0xC0200000u, p.second);
  CHECK(matrix_frame_op(0) == Op::MatrixRow);
  CHECK(matrix_frame_op(1) == Op::MatrixSg23);
  CHECK(matrix_frame_op(2) == Op::MatrixSg45);
}

TEST(AtiProtocol, CountsVersionUnits) {
  // 1,000,000 = 0x000F4240; 1,000 = 0x000003E8.
  const CountsPerUnit c = parse_counts(frame(0x207, 8, {0x00, 0x0F, 0x42, 0x40, 0x00, 0x00, 0x03, 0xE8}));
  UNSIGNED_LONGS_EQUAL(1000000u, c.force);
  UNSIGNED_LONGS_EQUAL(1000u, c.torque);
  const FirmwareVersion v = parse_version(frame(0x20F, 4, {0x03, 0x08, 0x01, 0x2C}));
  UNSIGNED_LONGS_EQUAL(3u, v.major);
  UNSIGNED_LONGS_EQUAL(8u, v.minor);
  UNSIGNED_LONGS_EQUAL(300u, v.build);
  CHECK(v.at_least(3, 7));
  CHECK(v.at_least(3, 8));
  CHECK_FALSE(v.at_least(3, 9));
  CHECK_FALSE((FirmwareVersion{3, 6, 0}).at_least(3, 7));
  CHECK((FirmwareVersion{4, 0, 0}).at_least(3, 7));
  const UnitCodes u = parse_units(frame(0x208, 2, {0x02, 0x03}));
  UNSIGNED_LONGS_EQUAL(kForceNewton, u.force);
  UNSIGNED_LONGS_EQUAL(kTorqueNewtonMetre, u.torque);
}

TEST(AtiProtocol, CriticalStatusBitsAreExactlyTheStarredOnes) {
  const int critical[] = {1, 2, 3, 4, 5, 6, 7, 11, 12};
  std::uint16_t mask = 0;
  for (int b : critical) mask = static_cast<std::uint16_t>(mask | (1u << b));
  UNSIGNED_LONGS_EQUAL(mask, status::kCritical);
  CHECK((status::kCritical & status::kWatchdogReset) == 0);
  CHECK((status::kCritical & status::kConfigInvalid) == 0);
  CHECK((status::kCritical & status::kCanBusError) == 0);
  CHECK((status::kCritical & status::kAnyError) == 0);
}

TEST(AtiProtocol, UnitFactors) {
  const UnitFactor lbf = force_unit_to_newton(1);
  DOUBLES_EQUAL(4.4482216152605, static_cast<double>(lbf.num) / static_cast<double>(lbf.den), 1e-8);
  const UnitFactor lbfin = torque_unit_to_newton_metre(1);
  DOUBLES_EQUAL(0.112984829027617, static_cast<double>(lbfin.num) / static_cast<double>(lbfin.den), 1e-9);
  const UnitFactor nmm = torque_unit_to_newton_metre(4);
  DOUBLES_EQUAL(0.001, static_cast<double>(nmm.num) / static_cast<double>(nmm.den), 1e-15);
  UNSIGNED_LONGS_EQUAL(0u, force_unit_to_newton(0).den);
  UNSIGNED_LONGS_EQUAL(0u, force_unit_to_newton(7).den);
  UNSIGNED_LONGS_EQUAL(0u, torque_unit_to_newton_metre(9).den);
}
