// The RSI parser against hostile input, on the host where ASan/UBSan can watch it (the sanitize
// preset runs this suite): every truncation of real packets in an exact-size heap copy (one byte
// past the end is a redzone), random mutations, floods and oversize packets. Every input must
// give a clean ParseError or a packet whose fields are within their ranges; none may crash.
#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/rsi/rsi_parser.hpp"
#include "firmware/rsi/rsi_test_packets.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;

namespace {

// Parses a copy that ends exactly at the heap allocation's end.
ParseError parse_exact(std::string_view s, RobPacket& p) {
  std::unique_ptr<char[]> copy(new char[s.size() == 0 ? 1 : s.size()]);
  if (!s.empty()) std::memcpy(copy.get(), s.data(), s.size());
  return parse_rob(std::string_view(copy.get(), s.size()), p);
}

void check_sane(const RobPacket& p) {
  CHECK(p.has(kIpocElement));
  CHECK(p.ipoc.len > 0 && p.ipoc.len <= kMaxIpoc);
  for (char c : p.ipoc.view()) CHECK(c > ' ' && c <= '~' && c != '<' && c != '&');
  CHECK(fx::abs(p.rist.x) <= kMaxCartesianMm);
  CHECK(fx::abs(p.rist.a) <= kMaxAngleDeg);
  for (auto v : p.aipos.v) CHECK(fx::abs(v) <= kMaxAxisDeg);
  CHECK(p.delay <= kMaxDelay);
}

const std::vector<std::string> kValid = {std::string(test_packets::kFull), std::string(test_packets::kMinimal),
                                         std::string(test_packets::kOldStyle)};

}  // namespace

TEST_GROUP(RsiBadInput){};

TEST(RsiBadInput, EveryTruncationInAnExactSizeBuffer) {
  for (const std::string& pkt : kValid) {
    for (std::size_t n = 0; n < pkt.size(); ++n) {
      RobPacket p;
      const ParseError e = parse_exact(std::string_view(pkt).substr(0, n), p);
      CHECK(e != ParseError::Ok);
      CHECK(to_fault(e) != Fault::None);
    }
    RobPacket p;
    CHECK(parse_exact(pkt, p) == ParseError::Ok);
    check_sane(p);
  }
}

TEST(RsiBadInput, RandomMutationsNeverCrash) {
  std::mt19937 rng(20261212);
  const std::string alphabet = "<>/=\"' \t\n-.0123456789eERIstXYZABCIPOC&!?\x00\xff";
  std::size_t ok = 0, rejected = 0;
  for (int it = 0; it < 60000; ++it) {
    std::string s = kValid[static_cast<std::size_t>(it) % kValid.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t at = rng() % s.size();
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0: s[at] = c; break;
        case 1: s.insert(s.begin() + static_cast<std::ptrdiff_t>(at), c); break;
        default: s.erase(at, 1 + rng() % 8); break;
      }
    }
    RobPacket p;
    const ParseError err = parse_exact(s, p);
    if (err == ParseError::Ok) {
      ++ok;
      check_sane(p);
    } else {
      ++rejected;
    }
  }
  CHECK(rejected > 50000);  // most mutations break a packet
  CHECK(ok > 0);            // some only touch digits and stay valid
}

TEST(RsiBadInput, FloodsAndOversize) {
  RobPacket p;
  // Attribute flood within 1024 bytes.
  std::string flood = "<Rob><Tech";
  for (int i = 0; flood.size() < 990; ++i) flood += " a" + std::to_string(i) + "=\"0\"";
  flood += "/><IPOC>1</IPOC></Rob>";
  CHECK(parse_exact(flood, p) == ParseError::TooManyAttributes);
  // Nesting flood.
  std::string deep = "<Rob>";
  while (deep.size() < 1000) deep += "<a>";
  CHECK(parse_exact(deep, p) == ParseError::TooDeep);
  // Element flood: many unknown siblings are fine while they fit in 1024 bytes.
  std::string many = "<Rob>";
  while (many.size() < 990) many += "<u/>";
  many += "<IPOC>1</IPOC></Rob>";
  CHECK(parse_exact(many, p) == ParseError::Ok);
  CHECK(p.unknown_elements > 200);
  // Oversize: a valid packet padded past 1024, and a 64 KiB datagram.
  std::string big(test_packets::kFull);
  big.insert(big.size() - 6, std::string(1025 - big.size(), ' '));
  CHECK(big.size() == 1025);
  CHECK(parse_exact(big, p) == ParseError::Oversize);
  CHECK(parse_exact(std::string(65507, '<'), p) == ParseError::Oversize);
  // Huge numbers and exponents in every field of RIst.
  for (const char* v : {"1e308", "99999999999999999999999", "-1E5", "1.7976931348623157e308", "0x7fffffff"}) {
    std::string s = "<Rob><RIst X=\"0\" Y=\"0\" Z=\"";
    s += v;
    s += "\" A=\"0\" B=\"0\" C=\"0\"/><IPOC>1</IPOC></Rob>";
    const ParseError e = parse_exact(s, p);
    CHECK(e == ParseError::Exponent || e == ParseError::OutOfRange || e == ParseError::NotANumber);
  }
  // Unterminated comment and unterminated attribute value at the very end of the buffer.
  CHECK(parse_exact("<Rob><!--", p) == ParseError::Truncated);
  CHECK(parse_exact("<Rob><RIst X=\"1", p) == ParseError::Truncated);
  CHECK(parse_exact("<", p) == ParseError::Truncated);
  CHECK(parse_exact(std::string("\0\0\0", 3), p) == ParseError::BadSyntax);
}
