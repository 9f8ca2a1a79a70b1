#include "firmware/rsi/rsi_formatter.hpp"

#include <array>
#include <string_view>

#include "firmware/rsi/rsi_number.hpp"
#include "firmware/rsi/rsi_parser.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;
using fx::q16;

namespace {

Ipoc ipoc_of(std::string_view s) {
  Ipoc i;
  for (std::size_t k = 0; k < s.size() && k < kMaxIpoc; ++k) i.text[k] = s[k];
  i.len = static_cast<std::uint8_t>(s.size());
  return i;
}

struct Out {
  std::array<char, kMaxReply> b{};
  std::size_t n = 0;
  std::string_view view() const { return {b.data(), n}; }
};

Out format(const SenType& t, const SenReply& r, std::string_view ipoc) {
  Out o;
  o.n = format_sen(t, r, ipoc_of(ipoc), std::span<char>(o.b));
  return o;
}

}  // namespace

TEST_GROUP(RsiFormatter){};

TEST(RsiFormatter, ZeroCorrectionReply) {
  const Out o = format(SenType{}, SenReply{}, "4208862");
  CHECK(o.view() ==
        "<Sen Type=\"ImFree\"><RKorr X=\"0.0000\" Y=\"0.0000\" Z=\"0.0000\" A=\"0.0000\" B=\"0.0000\" C=\"0.0000\"/>"
        "<IPOC>4208862</IPOC></Sen>");
}

TEST(RsiFormatter, ValuesSignsAndRounding) {
  SenReply r;
  r.rkorr = Pose6{q16::ratio(123456, 100000), q16::ratio(-5, 10000), q16::from_raw(-3), q16::ratio(-1, 1),
                  q16::from_int(-32768), q16::max()};
  const Out o = format(SenType{}, r, "1");
  CHECK(o.view() ==
        "<Sen Type=\"ImFree\"><RKorr X=\"1.2346\" Y=\"-0.0005\" Z=\"0.0000\" A=\"-1.0000\" B=\"-32768.0000\" "
        "C=\"32768.0000\"/><IPOC>1</IPOC></Sen>");
}

TEST(RsiFormatter, AkStopAndType) {
  SenType t;
  CHECK(t.set("Grind_Cell-1"));
  SenReply r;
  r.rkorr_enabled = false;
  r.ak_enabled = true;
  r.ak.v = {q16::one(), q16::zero(), q16::zero(), q16::zero(), q16::zero(), q16::ratio(-25, 10)};
  r.stop = true;
  const Out o = format(t, r, "007");
  CHECK(o.view() ==
        "<Sen Type=\"Grind_Cell-1\"><AK A1=\"1.0000\" A2=\"0.0000\" A3=\"0.0000\" A4=\"0.0000\" A5=\"0.0000\" "
        "A6=\"-2.5000\"/><Stop>1</Stop><IPOC>007</IPOC></Sen>");
  CHECK_FALSE(t.set(""));
  CHECK_FALSE(t.set("Im Free"));
  CHECK_FALSE(t.set("a\"b"));
  CHECK_FALSE(t.set("0123456789012345678901234567890123"));
  CHECK(t.view() == "Grind_Cell-1");  // unchanged by refused sets
}

TEST(RsiFormatter, BoundedBuffer) {
  SenReply r;
  r.ak_enabled = true;
  r.stop = true;
  r.rkorr = Pose6{q16::min(), q16::min(), q16::min(), q16::min(), q16::min(), q16::min()};
  r.ak.v = {q16::min(), q16::min(), q16::min(), q16::min(), q16::min(), q16::min()};
  SenType t;
  CHECK(t.set("ABCDEFGHIJKLMNOPQRSTUVWXYZ01234"));
  Out full = format(t, r, "123456789012345678901234");
  CHECK(full.n > 0);
  CHECK(full.n <= kMaxReply);
  // Every shorter buffer gets 0 and nothing is written past its end.
  for (std::size_t cap = 0; cap < full.n; ++cap) {
    std::array<char, kMaxReply + 1> b{};
    b.fill('#');
    const std::size_t n = format_sen(t, r, ipoc_of("123456789012345678901234"), std::span<char>(b.data(), cap));
    CHECK_EQUAL(0U, n);
    CHECK_EQUAL('#', b[cap]);
  }
  // Unsafe IPOC tokens are refused (they cannot come from the parser, but the API is public).
  std::array<char, kMaxReply> b{};
  CHECK_EQUAL(0U, format_sen(t, r, ipoc_of("1<2"), std::span<char>(b)));
  CHECK_EQUAL(0U, format_sen(t, r, Ipoc{}, std::span<char>(b)));
}

TEST(RsiFormatter, ParserReadsWhatTheFormatterWroteForRKorrValues) {
  // The reply's numbers, read back by the number parser, are the 4-decimal rounding of the input.
  SenReply r;
  r.rkorr.z = q16::ratio(-12345, 1000);
  const Out o = format(SenType{}, r, "5");
  const std::string_view v = o.view();
  const std::size_t at = v.find("Z=\"") + 3;
  q16 z;
  CHECK(parse_q16(v.substr(at, v.find('"', at) - at), z) == NumberError::Ok);
  CHECK(z == q16::ratio(-12345, 1000));
}
