// Stored record: CRC-32 check value, round trip, every framing failure -> defaults, skipped
// entries, and the layout 1 -> 2 migration.
#include <array>
#include <cstdint>
#include <string>

#include "firmware/params/crc32.hpp"
#include "firmware/params/param_record.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::params;

namespace {
std::array<std::uint8_t, kMaxRecord> g_rec;
ParamSet g_set, g_out;

void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
// Recomputes the CRC after a test edited the payload.
void reseal(std::size_t len) { put32(g_rec.data() + len - 4, crc32(std::span<const std::uint8_t>(g_rec.data(), len - 4))); }
}  // namespace

TEST_GROUP(ParamRecord) {
  void setup() override { g_set = default_param_set(); }
};

TEST(ParamRecord, Crc32CheckValue) {
  const std::uint8_t s[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  UNSIGNED_LONGS_EQUAL(0xCBF43926u, crc32(s));
  UNSIGNED_LONGS_EQUAL(0xCBF43926u, crc32(std::span<const std::uint8_t>(s + 4, 5), crc32(std::span<const std::uint8_t>(s, 4))));
}

TEST(ParamRecord, RoundTrip) {
  g_set.cell.f_ref_n = fx::q16::lit(12.5);
  g_set.cell.pid.dkd.rules[2][5] = control::PB;
  g_set.canopen.heartbeat_ms = 250;
  CHECK_TRUE(g_set.cell.rsi.sen_type.set("Belt-Cell_07"));
  const std::size_t n = encode_record(g_set, 41, g_rec);
  CHECK(n > 0);
  LONGS_EQUAL(kRecordHeader + stored_value_count() * kEntryV2 + 4, n);
  const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out);
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(r.status));
  LONGS_EQUAL(2, r.version);
  UNSIGNED_LONGS_EQUAL(41, r.seq);
  LONGS_EQUAL(stored_value_count(), r.applied);
  LONGS_EQUAL(0, r.skipped);
  LONGS_EQUAL(fx::q16::lit(12.5).raw(), g_out.cell.f_ref_n.raw());
  LONGS_EQUAL(control::PB, g_out.cell.pid.dkd.rules[2][5]);
  LONGS_EQUAL(250, g_out.canopen.heartbeat_ms);
  STRCMP_EQUAL("Belt-Cell_07", std::string(g_out.cell.rsi.sen_type.view()).c_str());
}

TEST(ParamRecord, FramingFailuresGiveDefaults) {
  g_set.cell.f_ref_n = fx::q16::lit(12.5);
  const std::size_t n = encode_record(g_set, 1, g_rec);
  struct Case {
    std::size_t offset;
    std::uint8_t mask;
    RecordStatus want;
  };
  const Case cases[] = {{0, 0x01, RecordStatus::BadMagic}, {9, 0x40, RecordStatus::BadLength},
                        {100, 0x10, RecordStatus::BadCrc}, {n - 1, 0x80, RecordStatus::BadCrc}};
  for (const auto& c : cases) {
    g_rec[c.offset] ^= c.mask;
    const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out);
    LONGS_EQUAL(static_cast<int>(c.want), static_cast<int>(r.status));
    LONGS_EQUAL(default_param_set().cell.f_ref_n.raw(), g_out.cell.f_ref_n.raw());
    g_rec[c.offset] ^= c.mask;
  }
  LONGS_EQUAL(static_cast<int>(RecordStatus::Truncated),
              static_cast<int>(decode_record(std::span<const std::uint8_t>(g_rec.data(), 10), g_out).status));
  LONGS_EQUAL(static_cast<int>(RecordStatus::Empty), static_cast<int>(decode_record({}, g_out).status));
  // An unknown layout version with a good CRC is refused too.
  g_rec[4] = 9;
  reseal(n);
  LONGS_EQUAL(static_cast<int>(RecordStatus::UnknownVersion),
              static_cast<int>(decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out).status));
}

// Entries this table does not know, or whose type tag changed, are skipped and counted; the
// rest loads.
TEST(ParamRecord, UnknownAndRetypedEntriesSkipped) {
  g_set.cell.f_ref_n = fx::q16::lit(12.5);
  const std::size_t n = encode_record(g_set, 1, g_rec);
  std::uint8_t* first = g_rec.data() + kRecordHeader;  // entry 0: 0x1017 heartbeat
  first[0] = 0x77;                                     // -> 0x1077: no such object
  std::uint8_t* second = first + kEntryV2;             // entry 1: 0x1800:05
  second[3] = static_cast<std::uint8_t>(PType::Q16);   // wrong type tag
  reseal(n);
  const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out);
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(r.status));
  LONGS_EQUAL(2, r.skipped);
  LONGS_EQUAL(fx::q16::lit(12.5).raw(), g_out.cell.f_ref_n.raw());
}

// A CRC-good record whose content breaks a cross-field rule is refused whole.
TEST(ParamRecord, InvalidContentGivesDefaults) {
  g_set.cell.f_ref_n = fx::q16::lit(12.5);
  g_set.cell.pid.delta_off = fx::q16::lit(7.0);  // > delta_on
  const std::size_t n = encode_record(g_set, 1, g_rec);
  const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out);
  LONGS_EQUAL(static_cast<int>(RecordStatus::BadContent), static_cast<int>(r.status));
  LONGS_EQUAL(default_param_set().cell.f_ref_n.raw(), g_out.cell.f_ref_n.raw());
}

// A narrowed axis: loading point by point passes through non-monotone states; the result must
// still be the stored, consistent axis.
TEST(ParamRecord, AxisLoadedPointByPoint) {
  control::FuzzyAxis a{};
  CHECK_TRUE(a.set_points({fx::q16::lit(-0.6), fx::q16::lit(-0.4), fx::q16::lit(-0.2), fx::q16::lit(0.0),
                           fx::q16::lit(0.2), fx::q16::lit(0.4), fx::q16::lit(0.6)}));
  g_set.cell.pid.fc1_e = a;
  const std::size_t n = encode_record(g_set, 1, g_rec);
  const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), n), g_out);
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(r.status));
  for (std::size_t i = 0; i < 7; ++i) LONGS_EQUAL(a.points[i].raw(), g_out.cell.pid.fc1_e.points[i].raw());
  for (std::size_t i = 0; i < 6; ++i) LONGS_EQUAL(a.inv_gap[i].raw(), g_out.cell.pid.fc1_e.inv_gap[i].raw());
}

// Layout 1 (7-byte entries, no type tag), written here by hand from its definition in
// param_record.hpp, migrates: every value arrives with the current table's type.
TEST(ParamRecord, MigratesLayout1) {
  std::size_t at = kRecordHeader;
  auto entry = [&](std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
    g_rec[at] = static_cast<std::uint8_t>(index);
    g_rec[at + 1] = static_cast<std::uint8_t>(index >> 8);
    g_rec[at + 2] = sub;
    put32(g_rec.data() + at + 3, v);
    at += kEntryV1;
  };
  entry(0x2200, 0, static_cast<std::uint32_t>(fx::q16::lit(20.0).raw()));   // F_ref 20 N
  entry(0x2100, 0, static_cast<std::uint32_t>(fx::q16::lit(0.12).raw()));   // Kp0
  entry(0x2223, 0, 0x000000FFu);                                             // press_direction -1 (INTEGER8)
  entry(0x2133, 1 + 7 * 3 + 2, control::NM);                                 // a lambda_p rule
  entry(0x1017, 0, 500);                                                     // heartbeat
  put32(g_rec.data(), kRecordMagic);
  g_rec[4] = 1;
  g_rec[5] = 0;
  g_rec[6] = g_rec[7] = 0;
  put32(g_rec.data() + 8, static_cast<std::uint32_t>(at - kRecordHeader));
  put32(g_rec.data() + 12, 7);
  put32(g_rec.data() + at, crc32(std::span<const std::uint8_t>(g_rec.data(), at)));
  const LoadResult r = decode_record(std::span<const std::uint8_t>(g_rec.data(), at + 4), g_out);
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(r.status));
  LONGS_EQUAL(1, r.version);
  LONGS_EQUAL(5, r.applied);
  LONGS_EQUAL(fx::q16::lit(20.0).raw(), g_out.cell.f_ref_n.raw());
  LONGS_EQUAL(fx::q16::lit(0.12).raw(), g_out.cell.pid.base.kp.raw());
  LONGS_EQUAL(-1, g_out.cell.press_direction);
  LONGS_EQUAL(control::NM, g_out.cell.pid.lambda_p.rules[3][2]);
  LONGS_EQUAL(500, g_out.canopen.heartbeat_ms);
  // What the v1 record does not hold keeps its default; re-encoding writes the current layout.
  LONGS_EQUAL(default_param_set().cell.pid.base.ki.raw(), g_out.cell.pid.base.ki.raw());
  const std::size_t n2 = encode_record(g_out, 8, g_rec);
  RecordFrame fr;
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(check_frame(std::span<const std::uint8_t>(g_rec.data(), n2), &fr)));
  LONGS_EQUAL(kLayoutVersion, fr.version);
}
