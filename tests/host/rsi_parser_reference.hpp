// The RSI parser and number conversion exactly as they were before the Cortex-M7 rework (commit
// 2ef297f, firmware/rsi/rsi_parser.cpp and rsi_number.cpp), kept verbatim in namespace
// bf::rsi::reference as an oracle: rsi_parser_diff_test.cpp feeds both the same inputs and requires
// the same ParseError and, on success, the same RobPacket. Host tests only; one includer.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "firmware/rsi/rsi_number.hpp"
#include "firmware/rsi/rsi_packet.hpp"

namespace bf::rsi::reference {
namespace {  // one includer (rsi_parser_diff_test.cpp): internal linkage is fine

constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }
constexpr std::uint64_t kFive17 = 762939453125ULL;  // 5^17
constexpr int kFracDigits = 17;

NumberError parse_q16(std::string_view s, fx::q16& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  std::size_t i = 0;
  bool neg = false;
  if (s[0] == '+' || s[0] == '-') {
    neg = s[0] == '-';
    i = 1;
  }
  // Integer part: anything at or above 2^15 is out of range whatever follows; keep reading so a
  // malformed tail is still reported as malformed.
  std::uint32_t ip = 0;
  bool too_big = false;
  std::size_t digits = 0;
  for (; i < s.size() && is_digit(s[i]); ++i, ++digits) {
    if (!too_big) {
      ip = ip * 10U + static_cast<std::uint32_t>(s[i] - '0');
      if (ip > 32768U) too_big = true;
    }
  }
  std::uint64_t f17 = 0;  // first 17 fraction digits, zero-padded
  int fd = 0;
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && is_digit(s[i]); ++i, ++digits) {
      if (fd < kFracDigits) {
        f17 = f17 * 10U + static_cast<std::uint64_t>(s[i] - '0');
        ++fd;
      }
    }
  }
  if (i < s.size()) return (s[i] == 'e' || s[i] == 'E') && digits > 0 ? NumberError::Exponent : NumberError::NotANumber;
  if (digits == 0) return NumberError::NotANumber;
  if (too_big) return NumberError::OutOfRange;
  for (; fd < kFracDigits; ++fd) f17 *= 10U;
  const std::uint64_t frac_raw = (f17 / kFive17 + 1U) >> 1;  // round(frac * 2^16), ties up in magnitude
  const std::uint64_t mag = (std::uint64_t{ip} << 16) + frac_raw;
  // q16 holds [-2^31, 2^31 - 1] raw: the negative side has one more value.
  if (mag > (neg ? 0x80000000ULL : 0x7FFFFFFFULL)) return NumberError::OutOfRange;
  const std::int64_t raw = neg ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
  out = fx::q16::from_raw(static_cast<std::int32_t>(raw));
  return NumberError::Ok;
}
NumberError parse_uint(std::string_view s, std::uint32_t max, std::uint32_t& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  std::uint64_t v = 0;
  bool too_big = false;
  for (char c : s) {
    if (!is_digit(c)) return (c == 'e' || c == 'E') ? NumberError::Exponent : NumberError::NotANumber;
    if (!too_big) {
      v = v * 10U + static_cast<std::uint64_t>(c - '0');
      if (v > max) too_big = true;
    }
  }
  if (too_big) return NumberError::OutOfRange;
  out = static_cast<std::uint32_t>(v);
  return NumberError::Ok;
}


constexpr bool is_ws(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
constexpr bool is_name_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
constexpr bool is_name_char(char c) {
  return is_name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == ':';
}
// Characters an IPOC token may hold: printable ASCII that needs no escaping when echoed.
constexpr bool is_ipoc_char(char c) { return c > ' ' && c <= '~' && c != '<' && c != '>' && c != '&' && c != '"' && c != '\''; }

constexpr char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }
constexpr bool iequal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (lower(a[i]) != lower(b[i])) return false;
  return true;
}

struct Attr {
  std::string_view name;
  std::string_view value;
};

struct StartTag {
  std::string_view name;
  std::array<Attr, kMaxAttributes> attrs{};
  std::size_t count = 0;
  bool self_closing = false;
};

class Cursor {
 public:
  explicit constexpr Cursor(std::string_view s) : s_(s) {}
  constexpr bool at_end() const { return pos_ >= s_.size(); }
  constexpr char peek() const { return s_[pos_]; }
  constexpr bool starts_with(std::string_view p) const { return s_.substr(pos_).starts_with(p); }
  constexpr void advance(std::size_t n) { pos_ += n; }
  constexpr std::size_t pos() const { return pos_; }
  constexpr std::string_view slice(std::size_t from, std::size_t to) const { return s_.substr(from, to - from); }
  constexpr bool skip_ws() {  // returns whether any whitespace was skipped
    const std::size_t p = pos_;
    while (!at_end() && is_ws(peek())) ++pos_;
    return pos_ != p;
  }
  // Skips past `term`; false when the input ends first.
  constexpr bool skip_past(std::string_view term) {
    const std::size_t f = s_.find(term, pos_);
    if (f == std::string_view::npos) {
      pos_ = s_.size();
      return false;
    }
    pos_ = f + term.size();
    return true;
  }
  constexpr ParseError name(std::string_view& out) {
    if (at_end()) return ParseError::Truncated;
    if (!is_name_start(peek())) return ParseError::BadSyntax;
    const std::size_t p = pos_;
    while (!at_end() && is_name_char(peek())) ++pos_;
    out = slice(p, pos_);
    return ParseError::Ok;
  }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

// After '<': name, attributes, '>' or '/>'.
ParseError parse_start_tag(Cursor& c, StartTag& t) {
  t.count = 0;
  t.self_closing = false;
  if (ParseError e = c.name(t.name); e != ParseError::Ok) return e;
  for (;;) {
    const bool ws = c.skip_ws();
    if (c.at_end()) return ParseError::Truncated;
    if (c.peek() == '>') {
      c.advance(1);
      return ParseError::Ok;
    }
    if (c.peek() == '/') {
      c.advance(1);
      if (c.at_end()) return ParseError::Truncated;
      if (c.peek() != '>') return ParseError::BadSyntax;
      c.advance(1);
      t.self_closing = true;
      return ParseError::Ok;
    }
    if (!ws) return ParseError::BadSyntax;  // XML needs whitespace before each attribute
    Attr a;
    if (ParseError e = c.name(a.name); e != ParseError::Ok) return e;
    c.skip_ws();
    if (c.at_end()) return ParseError::Truncated;
    if (c.peek() != '=') return ParseError::BadSyntax;
    c.advance(1);
    c.skip_ws();
    if (c.at_end()) return ParseError::Truncated;
    const char q = c.peek();
    if (q != '"' && q != '\'') return ParseError::BadSyntax;
    c.advance(1);
    const std::size_t from = c.pos();
    for (;;) {
      if (c.at_end()) return ParseError::Truncated;
      const char ch = c.peek();
      if (ch == q) break;
      if (ch == '<' || ch == '&') return ParseError::BadSyntax;  // no entities in RSI values
      c.advance(1);
    }
    a.value = c.slice(from, c.pos());
    c.advance(1);
    for (std::size_t k = 0; k < t.count; ++k)
      if (t.attrs[k].name == a.name) return ParseError::DuplicateAttribute;
    if (t.count == kMaxAttributes) return ParseError::TooManyAttributes;
    t.attrs[t.count++] = a;
  }
}

ParseError from_number(NumberError e) {
  switch (e) {
    case NumberError::Ok: return ParseError::Ok;
    case NumberError::Exponent: return ParseError::Exponent;
    case NumberError::TooLong: return ParseError::NumberTooLong;
    case NumberError::OutOfRange: return ParseError::OutOfRange;
    default: return ParseError::NotANumber;
  }
}

// Reads the six named values of a known element into v[0..5], each within +-limit[i].
ParseError read_six(const StartTag& t, const std::array<std::string_view, 6>& names,
                    const std::array<fx::q16, 6>& limit, std::array<fx::q16, 6>& v) {
  for (std::size_t i = 0; i < 6; ++i) {
    const Attr* found = nullptr;
    for (std::size_t k = 0; k < t.count; ++k)
      if (t.attrs[k].name == names[i]) found = &t.attrs[k];
    if (found == nullptr) return ParseError::MissingAttribute;
    fx::q16 x;
    if (ParseError e = from_number(parse_q16(found->value, x)); e != ParseError::Ok) return e;
    if (fx::abs(x) > limit[i] || x == fx::q16::min()) return ParseError::OutOfRange;
    v[i] = x;
  }
  return ParseError::Ok;
}

constexpr std::array<std::string_view, 6> kPoseNames{"X", "Y", "Z", "A", "B", "C"};
constexpr std::array<std::string_view, 6> kAxisNames{"A1", "A2", "A3", "A4", "A5", "A6"};
constexpr std::array<std::string_view, 6> kExtNames{"E1", "E2", "E3", "E4", "E5", "E6"};
constexpr std::array<fx::q16, 6> kPoseLimit{kMaxCartesianMm, kMaxCartesianMm, kMaxCartesianMm,
                                            kMaxAngleDeg,    kMaxAngleDeg,    kMaxAngleDeg};
constexpr std::array<fx::q16, 6> kAxisLimit{kMaxAxisDeg, kMaxAxisDeg, kMaxAxisDeg,
                                            kMaxAxisDeg, kMaxAxisDeg, kMaxAxisDeg};
// External axes may be linear tracks (mm): only the q16 range applies.
constexpr std::array<fx::q16, 6> kExtLimit{fx::q16::max(), fx::q16::max(), fx::q16::max(),
                                           fx::q16::max(), fx::q16::max(), fx::q16::max()};

ParseError read_pose(const StartTag& t, Pose6& p) {
  std::array<fx::q16, 6> v{};
  if (ParseError e = read_six(t, kPoseNames, kPoseLimit, v); e != ParseError::Ok) return e;
  p = Pose6{v[0], v[1], v[2], v[3], v[4], v[5]};
  return ParseError::Ok;
}

// A known child of <Rob>; returns its Element bit (0 for unknown) or an error.
ParseError apply_child(const StartTag& t, RobPacket& out, std::uint16_t& bit) {
  bit = 0;
  const std::string_view n = t.name;
  ParseError e = ParseError::Ok;
  if (n == "RIst") bit = kRIst, e = read_pose(t, out.rist);
  else if (n == "RSol") bit = kRSol, e = read_pose(t, out.rsol);
  else if (n == "AIPos") bit = kAIPos, e = read_six(t, kAxisNames, kAxisLimit, out.aipos.v);
  else if (n == "ASPos") bit = kASPos, e = read_six(t, kAxisNames, kAxisLimit, out.aspos.v);
  else if (n == "EIPos") bit = kEIPos, e = read_six(t, kExtNames, kExtLimit, out.eipos.v);
  else if (n == "Delay") {
    bit = kDelay;
    const Attr* d = nullptr;
    for (std::size_t k = 0; k < t.count; ++k)
      if (t.attrs[k].name == "D") d = &t.attrs[k];
    e = d == nullptr ? ParseError::MissingAttribute : from_number(parse_uint(d->value, kMaxDelay, out.delay));
  } else if (n == "IPOC") bit = kIpocElement;
  if (e != ParseError::Ok) return e;
  if (bit != 0 && out.has(static_cast<Element>(bit))) return ParseError::DuplicateElement;
  out.present = static_cast<std::uint16_t>(out.present | bit);
  return ParseError::Ok;
}

// Skips whitespace, comments and processing instructions between top-level items. Returns
// Truncated for an unterminated one; BadSyntax for <!DOCTYPE and other declarations.
ParseError skip_misc(Cursor& c, bool allow_pi) {
  for (;;) {
    c.skip_ws();
    if (c.starts_with("<!--")) {
      c.advance(4);
      if (!c.skip_past("-->")) return ParseError::Truncated;
    } else if (c.starts_with("<?")) {
      if (!allow_pi) return ParseError::BadSyntax;
      c.advance(2);
      if (!c.skip_past("?>")) return ParseError::Truncated;
    } else if (c.starts_with("<!")) {
      return ParseError::BadSyntax;
    } else {
      return ParseError::Ok;
    }
  }
}

ParseError take_ipoc(std::string_view text, RobPacket& out) {
  std::size_t b = 0, e = text.size();
  while (b < e && is_ws(text[b])) ++b;
  while (e > b && is_ws(text[e - 1])) --e;
  const std::string_view tok = text.substr(b, e - b);
  if (tok.empty()) return ParseError::Ok;  // whitespace around a comment; emptiness checked at close
  if (out.ipoc.len != 0 || tok.size() > kMaxIpoc) return ParseError::BadIpoc;
  for (std::size_t i = 0; i < tok.size(); ++i) {
    if (!is_ipoc_char(tok[i])) return ParseError::BadIpoc;
    out.ipoc.text[i] = tok[i];
  }
  out.ipoc.len = static_cast<std::uint8_t>(tok.size());
  return ParseError::Ok;
}

ParseError parse_body(Cursor& c, RobPacket& out) {
  if (ParseError e = skip_misc(c, true); e != ParseError::Ok) return e;
  if (c.at_end()) return ParseError::Empty;
  if (c.peek() != '<') return ParseError::BadSyntax;
  c.advance(1);
  StartTag tag;
  if (ParseError e = parse_start_tag(c, tag); e != ParseError::Ok) return e;
  if (tag.name != "Rob") return ParseError::NotRob;
  // Peers write Type or TYPE; the value is not checked, but two spellings at once are ambiguous.
  std::size_t types = 0;
  for (std::size_t k = 0; k < tag.count; ++k)
    if (iequal(tag.attrs[k].name, "type")) ++types;
  if (types > 1) return ParseError::DuplicateAttribute;
  bool any_child = false;
  if (!tag.self_closing) {
    std::array<std::string_view, kMaxDepth + 1> open{};
    std::size_t depth = 1;
    open[0] = tag.name;
    bool in_ipoc = false;  // the open element is <Rob>'s IPOC child
    while (depth > 0) {
      const std::size_t text_from = c.pos();
      while (!c.at_end() && c.peek() != '<') c.advance(1);
      if (c.at_end()) return ParseError::Truncated;
      if (in_ipoc) {
        if (ParseError e = take_ipoc(c.slice(text_from, c.pos()), out); e != ParseError::Ok) return e;
      }
      if (c.starts_with("<!--")) {
        c.advance(4);
        if (!c.skip_past("-->")) return ParseError::Truncated;
        continue;
      }
      if (c.starts_with("<!") || c.starts_with("<?")) return ParseError::BadSyntax;
      c.advance(1);
      if (!c.at_end() && c.peek() == '/') {
        c.advance(1);
        std::string_view name;
        if (ParseError e = c.name(name); e != ParseError::Ok) return e;
        c.skip_ws();
        if (c.at_end()) return ParseError::Truncated;
        if (c.peek() != '>') return ParseError::BadSyntax;
        c.advance(1);
        if (name != open[depth - 1]) return ParseError::Unbalanced;
        if (in_ipoc) {
          if (out.ipoc.len == 0) return ParseError::BadIpoc;
          in_ipoc = false;
        }
        --depth;
        continue;
      }
      if (ParseError e = parse_start_tag(c, tag); e != ParseError::Ok) return e;
      if (in_ipoc) return ParseError::BadIpoc;  // IPOC holds text only
      if (depth == 1) {
        any_child = true;
        std::uint16_t bit = 0;
        if (ParseError e = apply_child(tag, out, bit); e != ParseError::Ok) return e;
        if (bit == 0 && out.unknown_elements != UINT16_MAX) ++out.unknown_elements;
        if (bit == kIpocElement) {
          if (tag.self_closing) return ParseError::BadIpoc;
          in_ipoc = true;
        }
      }
      if (!tag.self_closing) {
        if (depth > kMaxDepth) return ParseError::TooDeep;
        open[depth++] = tag.name;
      }
    }
  }
  // After </Rob>: whitespace, comments and NUL padding only.
  for (;;) {
    if (ParseError e = skip_misc(c, false); e != ParseError::Ok) return e;
    if (c.at_end()) break;
    if (c.peek() != '\0') return ParseError::TrailingGarbage;
    c.advance(1);
  }
  if (!any_child) return ParseError::EmptyRob;
  if (!out.has(kIpocElement)) return ParseError::MissingIpoc;
  return ParseError::Ok;
}


ParseError parse_rob(std::string_view in, RobPacket& out) {
  out = RobPacket{};
  if (in.size() > kMaxPacket) return ParseError::Oversize;
  if (in.empty()) return ParseError::Empty;
  Cursor c(in);
  return parse_body(c, out);
}

}  // namespace
}  // namespace bf::rsi::reference
