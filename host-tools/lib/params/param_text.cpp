#include "host-tools/lib/params/param_text.hpp"

#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "firmware/fixed/fixed.hpp"
#include "firmware/params/param_node.hpp"  // eval_default

namespace bf::params::host {

namespace {

std::vector<Entry> build() {
  std::vector<Entry> out;
  std::uint16_t last_index = 0;
  bool first = true;
  for (const auto& r : kParamTable) {
    if ((first || r.index != last_index) && implicit_sub0(r.index)) {
      Entry e;
      e.index = r.index;
      e.sub = 0;
      // The object's name: the array's own name, or the common prefix of a record's rows.
      std::string base(r.name);
      if (r.count == 0) base = base.substr(0, base.find('.'));
      e.name = base + ".count";
      out.push_back(e);
    }
    first = false;
    last_index = r.index;
    const unsigned n = r.count == 0 ? 1u : r.count;
    for (unsigned k = 0; k < n; ++k) {
      Entry e;
      e.index = r.index;
      e.sub = static_cast<std::uint8_t>(r.sub + k);
      e.row = &r;
      e.element = static_cast<std::uint8_t>(k);
      e.name = std::string(r.name);
      if (r.count != 0) e.name += "[" + std::to_string(k) + "]";
      out.push_back(e);
    }
  }
  return out;
}

// Digits of `base` only (strtoul alone would also take blanks, a sign, and stop at a NUL).
bool parse_uint(const std::string& s, int base, unsigned long& out) {
  if (s.empty() || s.size() > 8) return false;
  if (s.find_first_not_of(base == 16 ? "0123456789abcdefABCDEF" : "0123456789") != std::string::npos) return false;
  out = std::strtoul(s.c_str(), nullptr, base);
  return true;
}

// The values a type carries on the wire: a value outside would arrive as another value.
void check_fits(PType t, std::int64_t v, const std::string& text) {
  std::int64_t lo = 0, hi = 0;
  switch (t) {
    case PType::Bool: hi = 1; break;
    case PType::U8: hi = 0xFF; break;
    case PType::I8: lo = -128; hi = 127; break;
    case PType::U16: hi = 0xFFFF; break;
    case PType::U32: hi = 0xFFFFFFFF; break;
    case PType::I32:
    case PType::Q16: lo = INT32_MIN; hi = INT32_MAX; break;
    case PType::Str: return;
  }
  if (v < lo || v > hi)
    throw std::invalid_argument("'" + text + "' is outside " + std::string(type_name(t)) + " (" + std::to_string(lo) + " .. " +
                                std::to_string(hi) + ")");
}

constexpr const char* kTerms[7] = {"NB", "NM", "NS", "ZO", "PS", "PM", "PB"};

// num / den (den > 0) rounds to a Q15.16 raw value without saturating: num / den * 2^16 within
// [INT32_MIN - 1/2, INT32_MAX + 1/2] (exact, in 128 bits).
bool q16_in_range(std::int64_t num, std::int64_t den) {
  const __int128 scaled = static_cast<__int128>(num) * 65536 * 2;
  return scaled <= (static_cast<__int128>(INT32_MAX) * 2 + 1) * den && scaled >= (static_cast<__int128>(INT32_MIN) * 2 - 1) * den;
}

}  // namespace

const std::vector<Entry>& entries() {
  static const std::vector<Entry> all = build();
  return all;
}

std::string address(std::uint16_t index, std::uint8_t sub) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X:%02X", index, sub);
  return b;
}

const Entry& resolve(const std::string& key) {
  for (const auto& e : entries())
    if (e.name == key) return e;
  // Address forms: 0x2110:03, 2110:3, 2110sub3 (hex index, hex sub).
  std::string k = key;
  if (k.rfind("0x", 0) == 0 || k.rfind("0X", 0) == 0) k = k.substr(2);
  std::size_t sep = k.find(':');
  std::size_t skip = 1;
  if (sep == std::string::npos) {
    sep = k.find("sub");
    skip = 3;
  }
  unsigned long idx = 0, sub = 0;
  if (sep != std::string::npos && parse_uint(k.substr(0, sep), 16, idx)) {
    std::string s = k.substr(sep + skip);
    if (s.rfind("0x", 0) == 0) s = s.substr(2);
    if (parse_uint(s, 16, sub) && idx <= 0xFFFF && sub <= 0xFF) {
      for (const auto& e : entries())
        if (e.index == idx && e.sub == sub) return e;
      throw std::invalid_argument("no object " + address(static_cast<std::uint16_t>(idx), static_cast<std::uint8_t>(sub)) +
                                  " in the parameter table");
    }
  }
  std::string hint;
  for (const auto& e : entries())
    if (e.name.rfind(key, 0) == 0) {
      hint = " (did you mean '" + e.name + "'?)";
      break;
    }
  throw std::invalid_argument("unknown parameter '" + key + "'" + hint + "; 'beltforce param list' shows all");
}

std::vector<const Entry*> entries_with_prefix(const std::string& prefix) {
  std::vector<const Entry*> out;
  for (const auto& e : entries())
    if (e.row != nullptr && e.row->name == prefix) out.push_back(&e);
  return out;
}

PType entry_type(const Entry& e) { return e.row == nullptr ? PType::U8 : e.row->type; }
std::uint32_t wire_size(const Entry& e) { return type_size(entry_type(e)); }

std::string q16_text(std::int32_t raw) {
  // Shortest decimal (0..5 fraction digits: 10^5 > 2^16) that q16::ratio maps back to raw.
  std::int64_t pow10 = 1;
  for (int digits = 0; digits <= 6; ++digits, pow10 *= 10) {
    const std::int64_t scaled = fx::detail::div_round(std::int64_t{raw} * pow10, 65536);
    // (a candidate that only saturates to raw, such as 32768 for the maximum, would not parse back)
    if (!q16_in_range(scaled, pow10) || fx::q16::ratio(scaled, pow10).raw() != raw) continue;
    const bool neg = scaled < 0;
    const std::uint64_t mag = static_cast<std::uint64_t>(neg ? -scaled : scaled);
    std::string s = std::to_string(mag / static_cast<std::uint64_t>(pow10));
    if (digits > 0) {
      std::string frac = std::to_string(mag % static_cast<std::uint64_t>(pow10));
      frac.insert(0, static_cast<std::size_t>(digits) - frac.size(), '0');
      s += "." + frac;
    }
    return (neg ? "-" : "") + s;
  }
  return std::to_string(raw) + "/65536";
}

std::string format_value(const Entry& e, std::int64_t v) {
  if (e.row == nullptr) return std::to_string(v);
  const ParamDef& r = *e.row;
  if (r.type == PType::Q16) return q16_text(static_cast<std::int32_t>(v));
  if (r.unit == "ipv4") {
    const auto u = static_cast<std::uint32_t>(v);
    return std::to_string(u >> 24) + "." + std::to_string((u >> 16) & 0xFF) + "." + std::to_string((u >> 8) & 0xFF) + "." +
           std::to_string(u & 0xFF);
  }
  if (r.unit == "term" && v >= 0 && v < 7) return kTerms[v];
  if (r.unit == "bits" || (r.type == PType::U32 && (r.index < 0x2000 || r.index == 0x2000))) {
    char b[24];
    std::snprintf(b, sizeof b, r.type == PType::U8 ? "0x%02llX" : r.type == PType::U16 ? "0x%04llX" : "0x%08llX",
                  static_cast<unsigned long long>(v));
    return b;
  }
  return std::to_string(v);
}

std::string format_with_unit(const Entry& e, std::int64_t v) {
  std::string s = format_value(e, v);
  if (e.row != nullptr && !e.row->unit.empty() && e.row->unit != "term" && e.row->unit != "bits" && e.row->unit != "1" &&
      e.row->unit != "ipv4")
    s += " " + std::string(e.row->unit);
  return s;
}

std::int64_t parse_value(const Entry& e, const std::string& text) {
  const PType t = entry_type(e);
  if (text.empty()) throw std::invalid_argument("empty value");
  if (e.row != nullptr && e.row->unit == "term")
    for (int k = 0; k < 7; ++k)
      if (text == kTerms[k]) return k;
  if (t == PType::Bool || (e.row != nullptr && e.row->type == PType::U8 && e.row->max == 1)) {
    if (text == "true" || text == "on" || text == "yes") return 1;
    if (text == "false" || text == "off" || text == "no") return 0;
  }
  if (e.row != nullptr && e.row->unit == "ipv4" && text.find('.') != std::string::npos) {
    std::uint32_t v = 0;
    int parts = 0;
    std::size_t at = 0;
    while (at <= text.size() && parts < 4) {
      const std::size_t dot = text.find('.', at);
      unsigned long b = 0;
      if (!parse_uint(text.substr(at, dot == std::string::npos ? std::string::npos : dot - at), 10, b) || b > 255)
        throw std::invalid_argument("bad IPv4 address '" + text + "'");
      v = (v << 8) | static_cast<std::uint32_t>(b);
      ++parts;
      if (dot == std::string::npos) break;
      at = dot + 1;
    }
    if (parts != 4) throw std::invalid_argument("bad IPv4 address '" + text + "'");
    return v;
  }
  if (text.rfind("0x", 0) == 0 || text.rfind("0X", 0) == 0) {
    // 1..8 hex digits and nothing else (strtoull would take "", blanks, a sign, stop at a NUL).
    const std::string digits = text.substr(2);
    if (digits.empty() || digits.size() > 8 || digits.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
      throw std::invalid_argument("bad hex number '" + text + "' (1 to 8 hex digits after 0x)");
    const unsigned long long v = std::strtoull(digits.c_str(), nullptr, 16);
    // Q15.16 and INTEGER32 take the raw 32 bits (0xFFFFFFFF = -1 LSB)
    if (t == PType::Q16 || t == PType::I32) return static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
    check_fits(t, static_cast<std::int64_t>(v), text);
    return static_cast<std::int64_t>(v);
  }
  // Decimal: sign, digits, optional fraction, parsed exactly (no floating point).
  std::size_t i = 0;
  bool neg = false;
  if (text[i] == '-' || text[i] == '+') neg = text[i++] == '-';
  std::int64_t num = 0, den = 1;
  bool digits = false, dot = false;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '.' && !dot) {
      dot = true;
      continue;
    }
    if (c < '0' || c > '9') throw std::invalid_argument("not a number: '" + text + "'");
    if (num > (std::int64_t{1} << 50)) throw std::invalid_argument("number too long: '" + text + "'");
    // den stays below 10^18 (int64): more decimals than that are not a value anyone means
    if (dot && den >= 1'000'000'000'000'000'000) throw std::invalid_argument("too many decimals: '" + text + "'");
    num = num * 10 + (c - '0');
    if (dot) den *= 10;
    digits = true;
  }
  if (!digits) throw std::invalid_argument("not a number: '" + text + "'");
  if (neg) num = -num;
  if (t == PType::Q16) {
    if (!q16_in_range(num, den))
      throw std::invalid_argument("'" + text + "' is outside Q15.16 (-32768 .. 32767.99998)");
    return fx::q16::ratio(num, den).raw();
  }
  if (den != 1) throw std::invalid_argument("'" + text + "' is not a whole number (" + std::string(type_name(t)) + ")");
  check_fits(t, num, text);
  return num;
}

std::vector<std::uint8_t> wire_bytes(const Entry& e, std::int64_t v) {
  std::vector<std::uint8_t> b(wire_size(e));
  auto u = static_cast<std::uint64_t>(v);
  for (auto& x : b) {
    x = static_cast<std::uint8_t>(u & 0xFF);
    u >>= 8;
  }
  return b;
}

std::vector<std::uint8_t> parse_wire(const Entry& e, const std::string& text) {
  if (entry_type(e) == PType::Str) return std::vector<std::uint8_t>(text.begin(), text.end());
  return wire_bytes(e, parse_value(e, text));
}

CommandWrite command_write(const std::string& word) {
  if (word == "enable" || word == "disable") return {&resolve("cmd.enable"), word == "enable" ? 1 : 0};
  if (word == "approach" || word == "retract" || word == "reset" || word == "tare" || word == "forget_path")
    return {&resolve("cmd." + word), 1};
  throw std::invalid_argument("unknown command '" + word + "' (" + kCommandWords + ")");
}

bool has_numeric_default(const Entry& e) {
  if (e.row == nullptr) return true;
  if (e.row->type == PType::Str) return false;
  return e.row->source == Source::Config || e.row->device_default.rfind("$NODEID", 0) != 0;
}

std::int64_t default_value(const Entry& e, std::uint8_t node_id) {
  if (e.row == nullptr) return highest_sub(e.index);
  if (e.row->source == Source::Config) {
    static const ParamSet d = default_param_set();
    return e.row->get(d, e.element);
  }
  return eval_default(e.row->device_default, node_id);
}

}  // namespace bf::params::host
