// Host-side view of the parameter table (firmware/params/param_table.hpp): every addressable
// entry with its printable name, values as text with units, and parsing of user input (exact
// decimal -> Q15.16 via q16::ratio, term names NB..PB, booleans, hex). Used by `beltforce param`
// and by the EDS / Markdown generators, so all of them show the same names and numbers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/params/param_table.hpp"

namespace bf::params::host {

struct Entry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  const ParamDef* row = nullptr;  // nullptr for an implicit sub-index 0
  std::uint8_t element = 0;       // 0-based array element
  std::string name;               // "fc1.e.points[2]", "control.kp0", "fc1.e.points.count"
};

// Every entry in dictionary order (implicit sub-indices 0 included).
const std::vector<Entry>& entries();

// Looks up "control.kp0", "fc1.e.points[2]" or "0x2110:03" / "2110:3" / "2110sub3".
// Throws std::invalid_argument naming the closest problem.
const Entry& resolve(const std::string& key);

// Entries whose name starts with prefix (whole array: "fc1.e.points").
std::vector<const Entry*> entries_with_prefix(const std::string& prefix);

std::string address(std::uint16_t index, std::uint8_t sub);  // "0x2110:03"

// Value to text: Q16 as the shortest decimal that converts back to the same raw value, rule
// terms as NB..PB, booleans 0/1, masks and identities in hex. No unit.
std::string format_value(const Entry& e, std::int64_t v);
// The same with the unit, as `list`/`get` print it.
std::string format_with_unit(const Entry& e, std::int64_t v);
// Text to stored value. The parameter's range is not checked here (the device decides and answers
// an abort), its type's is: a value its wire bytes cannot carry (300 for an UNSIGNED8, 40000.5 for
// a Q15.16, 0x1FFFFFFFF) is refused, as are more than 18 decimals and hex other than 0x + 1..8 digits.
// Throws std::invalid_argument with the reason.
std::int64_t parse_value(const Entry& e, const std::string& text);

// Default of a Config entry (its getter on default_param_set()) or of a Device constant.
std::int64_t default_value(const Entry& e, std::uint8_t node_id);
bool has_numeric_default(const Entry& e);

// Exact decimal text of a Q15.16 raw value (shortest that round-trips).
std::string q16_text(std::int32_t raw);

// Bytes of an entry's value on the wire (0 for strings).
std::uint32_t wire_size(const Entry& e);
PType entry_type(const Entry& e);

// A stored value as the SDO download carries it: wire_size(e) bytes, little-endian.
std::vector<std::uint8_t> wire_bytes(const Entry& e, std::int64_t v);
// User text to the bytes of an SDO download: parse_value + wire_bytes, or the text itself for a
// VISIBLE_STRING. The one conversion `beltforce param set` and scenario writes share.
std::vector<std::uint8_t> parse_wire(const Entry& e, const std::string& text);

// A cell command word (enable, disable, approach, retract, reset, tare) as the write of its command
// object (cmd.enable 1/0, cmd.approach 1, ...). Throws std::invalid_argument for another word.
struct CommandWrite {
  const Entry* entry = nullptr;
  std::int64_t value = 0;
};
CommandWrite command_write(const std::string& word);
inline constexpr const char* kCommandWords = "enable|disable|approach|retract|reset|tare|forget_path";

}  // namespace bf::params::host
