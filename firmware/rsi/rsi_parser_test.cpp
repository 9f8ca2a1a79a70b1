#include "firmware/rsi/rsi_parser.hpp"

#include <array>
#include <cstdio>
#include <string_view>

#include "firmware/rsi/rsi_test_packets.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;
using fx::q16;

namespace {

q16 dec(std::int64_t num, std::int64_t den) { return q16::ratio(num, den); }

ParseError parse(std::string_view s) {
  RobPacket p;
  return parse_rob(s, p);
}

void check_error(ParseError want, std::string_view s) {
  const ParseError got = parse(s);
  if (got != want) {
    char msg[1200];
    std::snprintf(msg, sizeof msg, "want %s got %s for: %.*s", to_string(want), to_string(got), static_cast<int>(s.size()), s.data());
    FAIL(msg);
  }
}

// A fixed buffer to build packets in (no heap on the target).
struct Buf {
  std::array<char, 3000> b{};
  std::size_t n = 0;
  Buf& add(std::string_view s) {
    for (char c : s)
      if (n < b.size()) b[n++] = c;
    return *this;
  }
  std::string_view view() const { return {b.data(), n}; }
};

}  // namespace

TEST_GROUP(RsiParser){};

TEST(RsiParser, FullRsi3Packet) {
  RobPacket p;
  CHECK_EQUAL(static_cast<int>(ParseError::Ok), static_cast<int>(parse_rob(test_packets::kFull, p)));
  CHECK_EQUAL(kRIst | kRSol | kAIPos | kASPos | kEIPos | kDelay | kIpocElement, p.present);
  CHECK(p.rist.x == dec(4455, 10));
  CHECK(p.rist.y == dec(-123456, 10000));
  CHECK(p.rist.z == dec(850, 1));
  CHECK(p.rist.a == dec(-1799990, 10000));
  CHECK(p.rist.b == dec(10, 10000));
  CHECK(p.rist.c == dec(1795, 10));
  CHECK(p.rsol.y == dec(-1234, 100));
  CHECK(p.rsol.z == dec(85001, 100));
  CHECK(p.aipos.v[1] == dec(-90, 1));
  CHECK(p.aipos.v[5] == dec(-3451234, 10000));
  CHECK(p.aspos.v[2] == dec(90, 1));
  CHECK(p.eipos.v[0] == dec(15005, 10));
  CHECK_EQUAL(3U, p.delay);
  CHECK(p.ipoc.view() == "4208862");
  CHECK_EQUAL(0, p.unknown_elements);
}

TEST(RsiParser, MinimalPacketAndUnsentElements) {
  RobPacket p;
  CHECK_EQUAL(static_cast<int>(ParseError::Ok), static_cast<int>(parse_rob(test_packets::kMinimal, p)));
  CHECK_EQUAL(kRIst | kIpocElement, p.present);
  CHECK(p.rist.z == dec(64, 10));
  CHECK(p.rist.b == dec(90, 1));
  CHECK_FALSE(p.has(kRSol));
  CHECK(p.ipoc.view() == "123");
}

TEST(RsiParser, OldSpellingAndUnknownElementsAreSkipped) {
  RobPacket p;
  CHECK_EQUAL(static_cast<int>(ParseError::Ok), static_cast<int>(parse_rob(test_packets::kOldStyle, p)));
  CHECK(p.rist.c == dec(6, 1));
  CHECK_EQUAL(3, p.unknown_elements);
  CHECK(p.ipoc.view() == "99");
  check_error(ParseError::Ok, "<Rob type='x'><IPOC>1</IPOC></Rob>");
  check_error(ParseError::Ok, "<Rob tYpE=\"KUKA\"><IPOC>1</IPOC></Rob>");
  check_error(ParseError::Ok, "<Rob><IPOC>1</IPOC></Rob>");  // Type is not required
  check_error(ParseError::DuplicateAttribute, "<Rob Type=\"KUKA\" TYPE=\"KUKA\"><IPOC>1</IPOC></Rob>");
}

TEST(RsiParser, OldRsiShortFirstPacket) {
  check_error(ParseError::EmptyRob, test_packets::kOldFirst);
  check_error(ParseError::EmptyRob, "<Rob TYPE=\"KUKA\"/>");
  check_error(ParseError::EmptyRob, "<Rob TYPE=\"KUKA\"> </Rob>");
  CHECK(to_fault(ParseError::EmptyRob) == Fault::RsiMissingIpoc);
}

TEST(RsiParser, WhitespaceAttributeOrderQuotesPrologComments) {
  RobPacket p;
  const std::string_view s =
      "<?xml version=\"1.0\"?>\r\n<Rob  Type = 'KUKA' >\n  <!-- robot -->\n"
      "  <RIst C=\"6\" B='5' A=\"4\"\tZ=\"3\" Y=\"2\" X=\"1\" />\n"
      "  <IPOC>\n   77 \n  </IPOC>\n</Rob>\n\n";
  CHECK_EQUAL(static_cast<int>(ParseError::Ok), static_cast<int>(parse_rob(s, p)));
  CHECK(p.rist.x == dec(1, 1));
  CHECK(p.rist.c == dec(6, 1));
  CHECK(p.ipoc.view() == "77");
  // A known element written with a closing tag instead of '/>'.
  check_error(ParseError::Ok, "<Rob><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"></RIst><IPOC>1</IPOC></Rob>");
  // Trailing NUL padding (C senders) is tolerated.
  check_error(ParseError::Ok, std::string_view("<Rob><IPOC>1</IPOC></Rob>\0\0", 28));
}

// KUKA's IPOC is an unsigned integer timestamp: decimal digits, a value that fits 64 bits, echoed
// verbatim (leading zeros kept). Anything else is a malformed packet (issue 14: "12a34" and "-5"
// were answered and stepped the cell).
TEST(RsiParser, IpocIsAnUnsignedDecimalOf64Bits) {
  RobPacket p;
  CHECK_EQUAL(static_cast<int>(ParseError::Ok), static_cast<int>(parse_rob("<Rob><IPOC>000018446744073709551615</IPOC></Rob>", p)));
  CHECK(p.ipoc.view() == "000018446744073709551615");  // 24 chars, 2^64 - 1, leading zeros kept
  check_error(ParseError::Ok, "<Rob><IPOC>0</IPOC></Rob>");
  check_error(ParseError::Ok, "<Rob><IPOC>4208862</IPOC></Rob>");
  check_error(ParseError::Ok, "<Rob><IPOC>18446744073709551609</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>18446744073709551616</IPOC></Rob>");  // 2^64
  check_error(ParseError::BadIpoc, "<Rob><IPOC>99999999999999999999</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>100000000000000000000</IPOC></Rob>");  // 21 digits
  check_error(ParseError::BadIpoc, "<Rob><IPOC>12a34</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>-5</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>+5</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>0x10</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>1.0</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>ab-12.x</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>0001234567890123456789012</IPOC></Rob>");  // 25 chars
  check_error(ParseError::BadIpoc, "<Rob><IPOC></IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC/></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>1 2</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>1&amp;</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC>1\"</IPOC></Rob>");
  check_error(ParseError::BadIpoc, "<Rob><IPOC><X/>1</IPOC></Rob>");
  check_error(ParseError::DuplicateElement, "<Rob><IPOC>1</IPOC><IPOC>2</IPOC></Rob>");
  // An IPOC inside an unknown element is not the packet's IPOC.
  check_error(ParseError::MissingIpoc, "<Rob><Foo><IPOC>1</IPOC></Foo></Rob>");
}

TEST(RsiParser, BadInputTable) {
  struct Case {
    ParseError want;
    std::string_view text;
  };
  const Case cases[] = {
      {ParseError::Empty, ""},
      {ParseError::Empty, "   \n"},
      {ParseError::BadSyntax, "hello"},
      {ParseError::NotRob, "<Sen Type=\"ImFree\"><IPOC>1</IPOC></Sen>"},
      {ParseError::NotRob, "<rob><IPOC>1</IPOC></rob>"},
      {ParseError::Truncated, "<Rob><IPOC>1</IPOC>"},
      {ParseError::Truncated, "<Rob><IPOC>1</IPOC></Rob"},
      {ParseError::Truncated, "<Rob><!-- x </Rob>"},
      {ParseError::Unbalanced, "<Rob><IPOC>1</IPOC></Bob>"},
      {ParseError::Unbalanced, "<Rob><A><B></A></B><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><IPOC>1</IPOC></ Rob>"},
      {ParseError::BadSyntax, "<!DOCTYPE x><Rob><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><!ENTITY x><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><1x/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><RIst X=1 Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><RIst X=\"1\"Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><RIst X\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><RIst X=\"1<\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><RIst X=\"&#49;\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><X/ ><IPOC>1</IPOC></Rob>"},
      {ParseError::MissingIpoc, "<Rob><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/></Rob>"},
      {ParseError::MissingAttribute, "<Rob><RIst X=\"1\" Y=\"2\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::MissingAttribute, "<Rob><RIst x=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::MissingAttribute, "<Rob><Delay/><IPOC>1</IPOC></Rob>"},
      {ParseError::DuplicateAttribute, "<Rob><RIst X=\"1\" X=\"1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::DuplicateElement, "<Rob><Delay D=\"1\"/><Delay D=\"2\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NotANumber, "<Rob><RIst X=\"abc\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NotANumber, "<Rob><RIst X=\"\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NotANumber, "<Rob><RIst X=\" 1\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NotANumber, "<Rob><RIst X=\"nan\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NotANumber, "<Rob><Delay D=\"-1\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::Exponent, "<Rob><RIst X=\"1e3\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::Exponent, "<Rob><RIst X=\"1.0E-2\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::NumberTooLong, "<Rob><RIst X=\"1.000000000000000000000000000000000\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><RIst X=\"99999999999\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><RIst X=\"30000.001\" Y=\"2\" Z=\"3\" A=\"4\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><RIst X=\"1\" Y=\"2\" Z=\"3\" A=\"360.0001\" B=\"5\" C=\"6\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><AIPos A1=\"0\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"-720.5\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><EIPos E1=\"32768\" E2=\"0\" E3=\"0\" E4=\"0\" E5=\"0\" E6=\"0\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::OutOfRange, "<Rob><Delay D=\"1000001\"/><IPOC>1</IPOC></Rob>"},
      {ParseError::TrailingGarbage, "<Rob><IPOC>1</IPOC></Rob>x"},
      {ParseError::TrailingGarbage, "<Rob><IPOC>1</IPOC></Rob><Rob><IPOC>2</IPOC></Rob>"},
      {ParseError::BadSyntax, "<Rob><IPOC>1</IPOC></Rob><?pi?>"},
  };
  for (const Case& c : cases) check_error(c.want, c.text);
  // The edges that are accepted.
  check_error(ParseError::Ok, "<Rob><RIst X=\"30000\" Y=\"-30000\" Z=\"3\" A=\"360\" B=\"-360\" C=\"6\"/><IPOC>1</IPOC></Rob>");
  check_error(ParseError::Ok, "<Rob><AIPos A1=\"720\" A2=\"0\" A3=\"0\" A4=\"0\" A5=\"0\" A6=\"-720\"/><Delay D=\"1000000\"/><IPOC>1</IPOC></Rob>");
}

TEST(RsiParser, SizeNestingAndAttributeBounds) {
  Buf big;
  big.add("<Rob><IPOC>1</IPOC>");
  while (big.n < kMaxPacket - 6) big.add(" ");
  big.add("</Rob>");
  CHECK_EQUAL(kMaxPacket, big.n);
  check_error(ParseError::Ok, big.view());
  Buf over;
  over.add("<Rob><IPOC>1</IPOC>");
  while (over.n < kMaxPacket - 5) over.add(" ");
  over.add("</Rob>");
  CHECK_EQUAL(kMaxPacket + 1, over.n);
  check_error(ParseError::Oversize, over.view());

  // Depth: <Rob> plus kMaxDepth levels is fine, one more is refused.
  Buf deep;
  deep.add("<Rob>");
  for (std::size_t i = 0; i < kMaxDepth; ++i) deep.add("<a>");
  for (std::size_t i = 0; i < kMaxDepth; ++i) deep.add("</a>");
  deep.add("<IPOC>1</IPOC></Rob>");
  check_error(ParseError::Ok, deep.view());
  Buf deeper;
  deeper.add("<Rob>");
  for (std::size_t i = 0; i <= kMaxDepth; ++i) deeper.add("<a>");
  for (std::size_t i = 0; i <= kMaxDepth; ++i) deeper.add("</a>");
  deeper.add("<IPOC>1</IPOC></Rob>");
  check_error(ParseError::TooDeep, deeper.view());

  Buf flood;
  flood.add("<Rob><Tech");
  const char* names[] = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k", "l", "m", "n", "o", "p", "q"};
  for (std::size_t i = 0; i < kMaxAttributes; ++i) flood.add(" ").add(names[i]).add("=\"0\"");
  Buf flood_ok = flood;
  flood_ok.add("/><IPOC>1</IPOC></Rob>");
  check_error(ParseError::Ok, flood_ok.view());
  flood.add(" q=\"0\"/><IPOC>1</IPOC></Rob>");
  check_error(ParseError::TooManyAttributes, flood.view());
}

TEST(RsiParser, EveryTruncationIsRefused) {
  // Each prefix of a valid packet is an error (the host suite repeats this with exact-size heap
  // copies under ASan).
  for (std::string_view pkt : {test_packets::kFull, test_packets::kMinimal, test_packets::kOldStyle}) {
    for (std::size_t n = 0; n < pkt.size(); ++n) {
      const ParseError e = parse(pkt.substr(0, n));
      if (e == ParseError::Ok) FAIL("a truncated packet parsed");
    }
    check_error(ParseError::Ok, pkt);
  }
}

TEST(RsiParser, FaultNumbers) {
  CHECK(to_fault(ParseError::Oversize) == Fault::RsiOversize);
  CHECK(to_fault(ParseError::MissingIpoc) == Fault::RsiMissingIpoc);
  CHECK(to_fault(ParseError::OutOfRange) == Fault::RsiOutOfRange);
  CHECK(to_fault(ParseError::Truncated) == Fault::RsiMalformed);
  CHECK(to_fault(ParseError::Exponent) == Fault::RsiMalformed);
  CHECK(to_fault(ParseError::Ok) == Fault::None);
}
