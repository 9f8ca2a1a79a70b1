// Reading and writing one table entry as CANopen bytes. Writes are all-or-nothing: the value is
// decoded, range-checked, stored into a scratch copy of the set, the copy is cross-checked
// (param_rules.hpp), and only then does it replace the active set. Any refusal leaves the
// active set untouched and names the abort code and the fault that explain it.
#pragma once

#include <cstdint>
#include <span>

#include "firmware/canopen/sdo_abort.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/params/param_table.hpp"

namespace bf::params {

// Little-endian bytes <-> value of a type (sign-extended for the signed types).
std::int64_t decode_value(PType t, std::span<const std::uint8_t> in);
void encode_value(PType t, std::int64_t v, std::span<std::uint8_t> out);

// Config rows only; out.size() == type_size(row.type).
canopen::Abort read_config(const ParamSet& p, const ParamDef& row, std::uint8_t element, std::span<std::uint8_t> out);

struct WriteResult {
  canopen::Abort abort = canopen::Abort::None;
  Fault fault = Fault::None;  // why it was refused (InvalidParameter, UnstableGains, ...)
};

// Range check + setter + cross-check on `scratch` (overwritten), then active = scratch.
// in.size() == type_size(row.type) (the SDO server checked the length).
WriteResult write_config(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::uint8_t element,
                         std::span<const std::uint8_t> in);

// A string row (PType::Str): length within [min, max] characters, then the setter and the cross-check.
WriteResult write_config_string(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::string_view v);

// The same, from a value already decoded (store loading, host-side editing).
WriteResult write_config_value(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::uint8_t element,
                               std::int64_t v);

}  // namespace bf::params
