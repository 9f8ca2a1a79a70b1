// The reworked parser (firmware/rsi/rsi_parser.cpp, rsi_number.cpp: cheaper on the Cortex-M7)
// against the code it replaced (rsi_parser_reference.hpp, kept verbatim): the same ParseError for
// every input and, when it is Ok, the same RobPacket field for field. Inputs: the shared packets,
// every truncation, ~200,000 random byte mutations, splices and token swaps of them, numbers in
// every length and form (both parsers' number functions directly too).
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/rsi/rsi_number.hpp"
#include "firmware/rsi/rsi_parser.hpp"
#include "firmware/rsi/rsi_test_packets.hpp"
#include "tests/host/rsi_parser_reference.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;

namespace {

bool same_packet(const RobPacket& a, const RobPacket& b) {
  return a.present == b.present && a.rist == b.rist && a.rsol == b.rsol && a.aipos == b.aipos &&
         a.aspos == b.aspos && a.eipos == b.eipos && a.delay == b.delay && a.ipoc == b.ipoc &&
         a.unknown_elements == b.unknown_elements;
}

// The one rule the new parser adds (issue 14): an IPOC is an unsigned decimal that fits 64 bits.
// The reference took any printable token; where it accepted one that breaks the rule, the new
// parser must say BadIpoc.
bool strict_ipoc(std::string_view t) {
  std::size_t first = 0;
  while (first + 1 < t.size() && t[first] == '0') ++first;
  const std::string_view sig = t.substr(first);
  if (t.empty() || sig.size() > 20) return false;
  for (char c : t)
    if (c < '0' || c > '9') return false;
  return sig.size() < 20 || sig <= std::string_view("18446744073709551615");
}

int g_failures = 0;
void check_same(const std::string& s) {
  // The new parser reads an exact-size heap copy: under ASan (sanitize preset) a read past the end
  // (the 4-byte loads) is caught, which a std::string's terminator would hide.
  std::unique_ptr<char[]> exact(new char[s.size() + (s.empty() ? 1 : 0)]);
  if (!s.empty()) std::memcpy(exact.get(), s.data(), s.size());
  RobPacket a, b;
  const ParseError ea = parse_rob(std::string_view(exact.get(), s.size()), a);
  const ParseError eb = reference::parse_rob(s, b);
  // The reference read a token the new rule refuses: the new parser stops there with BadIpoc
  // (before any later error the reference went on to find).
  if (b.ipoc.len != 0 && !strict_ipoc(b.ipoc.view()) && ea == ParseError::BadIpoc) return;
  if (ea != eb || (ea == ParseError::Ok && !same_packet(a, b))) {
    if (++g_failures <= 5) {
      const std::string msg = std::string("new ") + to_string(ea) + " old " + to_string(eb) + " for: " + s;
      FAIL(msg.c_str());
    }
  }
}

void check_number(const std::string& s) {
  std::unique_ptr<char[]> exact(new char[s.size() + (s.empty() ? 1 : 0)]);
  if (!s.empty()) std::memcpy(exact.get(), s.data(), s.size());
  const std::string_view v(exact.get(), s.size());
  fx::q16 a = fx::q16::from_raw(7), b = fx::q16::from_raw(7);
  const NumberError ea = parse_q16(v, a);
  const NumberError eb = reference::parse_q16(s, b);
  if (ea != eb || (ea == NumberError::Ok && a != b)) FAIL(("parse_q16 differs for: " + s).c_str());
  std::uint32_t ua = 5, ub = 5;
  const NumberError fa = parse_uint(v, 1000000, ua);
  const NumberError fb = reference::parse_uint(s, 1000000, ub);
  if (fa != fb || (fa == NumberError::Ok && ua != ub)) FAIL(("parse_uint differs for: " + s).c_str());
}

const std::vector<std::string> kSeeds = {
    std::string(test_packets::kFull), std::string(test_packets::kMinimal), std::string(test_packets::kOldStyle),
    std::string(test_packets::kOldFirst),
    "<?xml version=\"1.0\"?>\r\n<Rob  Type = 'KUKA' >\n  <!-- robot -->\n<RIst X='1' Y=\"2\" Z='3' A='4' B='5' "
    "C='6' /><Delay D='0'/><IPOC> 77 <!-- x --></IPOC></Rob>\0\0",
    "<Rob><A><B><C><D><E><F><G>t</G></F></E></D></C></B></A><IPOC>1</IPOC></Rob>",
    "<Rob tYpE=\"x\" Type=\"y\"><IPOC>1</IPOC></Rob>",
};

const char* const kTokens[] = {"<",  ">",    "/>", "</",   "\"",     "'",      "=",      " ",     "<!--", "-->",
                               "<?", "?>",   "&",  "-",    ".",      "e",      "E",      "0",     "9",    "32768",
                               "\0", "IPOC", "Rob", "RIst", "AIPos", "EIPos", "Delay", "A1", "X", "type"};

}  // namespace

TEST_GROUP(RsiParserDiff){};

TEST(RsiParserDiff, SeedsAndEveryTruncation) {
  g_failures = 0;
  for (const std::string& s : kSeeds) {
    for (std::size_t n = 0; n <= s.size(); ++n) check_same(s.substr(0, n));
  }
  CHECK_EQUAL(0, g_failures);
}

TEST(RsiParserDiff, RandomMutationsSplicesAndTokens) {
  std::mt19937 rng(20261212);
  g_failures = 0;
  for (int k = 0; k < 200000; ++k) {
    std::string s = kSeeds[rng() % kSeeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 6) {
        case 0: s[at] = static_cast<char>(rng() & 0xFF); break;
        case 1: s.erase(at, 1 + rng() % 8); break;
        case 2: s.insert(at, 1, static_cast<char>(rng() % 128)); break;
        case 3: s.insert(at, kTokens[rng() % std::size(kTokens)]); break;
        case 4: {  // duplicate a stretch (duplicate attributes, elements, deep nesting)
          const std::size_t len = 1 + rng() % 60;
          s.insert(at, s.substr(rng() % s.size(), len));
          break;
        }
        default: s[at] = static_cast<char>(s[at] ^ 0x20); break;  // case flips: Type/TYPE, IPOC/ipoc
      }
    }
    check_same(s);
  }
  CHECK_EQUAL(0, g_failures);
}

TEST(RsiParserDiff, NumbersInEveryLengthAndForm) {
  std::mt19937 rng(7);
  // ':' and '/' border the digits (the 4-digit SWAR test must refuse them), 0xFA..0xFF carry.
  const char alphabet[] = "0123456789000000.-+eE x:/\xFA\xFF";
  for (int k = 0; k < 300000; ++k) {
    std::string s;
    const std::size_t len = rng() % 36;
    for (std::size_t i = 0; i < len; ++i) s += alphabet[rng() % (sizeof alphabet - 1)];
    check_number(s);
  }
  // Well-formed decimals of every integer and fraction length, around the range edges too.
  for (int k = 0; k < 300000; ++k) {
    std::string s = (rng() & 1) ? "-" : "";
    // Over 9 integer digits the 32-bit accumulator wraps (4294967296 -> 0): rescanned, never wrong.
    const char* const ints[] = {"",          "0",          "1",           "32767",           "32768",
                                "32769",     "445",        "99999",       "000032767",       "0000000000032767",
                                "4294967296", "4294967297", "42949672960", "000000000000000000000001"};
    s += ints[rng() % std::size(ints)];
    if (rng() % 8 != 0) {
      s += '.';
      const std::size_t nf = rng() % 25;
      for (std::size_t i = 0; i < nf; ++i) s += static_cast<char>('0' + (rng() % 4 == 0 ? 9 : rng() % 10));
    }
    check_number(s);
    // ...and as the value of a pose in a packet.
    if (k % 10 == 0) check_same("<Rob><RIst X=\"" + s + "\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"" + s + "\"/><IPOC>1</IPOC></Rob>");
  }
}
