// Vocabulary of the parameter table: value types (with their CiA 301 data type codes), access,
// and the result of binding a value to a field.
#pragma once

#include <cstdint>
#include <string_view>

namespace bf::params {

// Q16 is a Q15.16 fixed-point number carried as a CANopen INTEGER32 holding the raw value
// (value = raw / 65536): exact, no floating point on the device. Str is a read-only
// VISIBLE_STRING served by the device itself.
enum class PType : std::uint8_t { Bool, U8, U16, U32, I8, I32, Q16, Str };

enum class Access : std::uint8_t { Ro, Rw, Wo };

// Config rows are bound to a ParamSet field and stored; Device rows (identity, runtime
// values, commands, store/restore, unlock) are answered by the node itself.
enum class Source : std::uint8_t { Config, Device };

// What a setter says about one value before the whole set is cross-checked.
enum class Check : std::uint8_t { Ok, Invalid, Incompatible };

constexpr std::uint16_t cia_type_code(PType t) {
  switch (t) {
    case PType::Bool: return 0x0001;
    case PType::I8: return 0x0002;
    case PType::I32: return 0x0004;
    case PType::Q16: return 0x0004;
    case PType::U8: return 0x0005;
    case PType::U16: return 0x0006;
    case PType::U32: return 0x0007;
    case PType::Str: return 0x0009;
  }
  return 0;
}

// Bytes on the wire (strings: variable, 0 here).
constexpr std::uint32_t type_size(PType t) {
  switch (t) {
    case PType::Bool:
    case PType::U8:
    case PType::I8: return 1;
    case PType::U16: return 2;
    case PType::U32:
    case PType::I32:
    case PType::Q16: return 4;
    case PType::Str: return 0;
  }
  return 0;
}

constexpr bool type_signed(PType t) { return t == PType::I8 || t == PType::I32 || t == PType::Q16; }

constexpr std::string_view type_name(PType t) {
  switch (t) {
    case PType::Bool: return "BOOLEAN";
    case PType::U8: return "UNSIGNED8";
    case PType::U16: return "UNSIGNED16";
    case PType::U32: return "UNSIGNED32";
    case PType::I8: return "INTEGER8";
    case PType::I32: return "INTEGER32";
    case PType::Q16: return "INTEGER32 (Q15.16)";
    case PType::Str: return "VISIBLE_STRING";
  }
  return "?";
}

constexpr std::string_view access_name(Access a) {
  switch (a) {
    case Access::Ro: return "ro";
    case Access::Rw: return "rw";
    case Access::Wo: return "wo";
  }
  return "?";
}

}  // namespace bf::params
