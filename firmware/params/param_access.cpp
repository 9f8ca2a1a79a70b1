#include "firmware/params/param_access.hpp"

#include "firmware/params/param_rules.hpp"

namespace bf::params {

using canopen::Abort;

std::int64_t decode_value(PType t, std::span<const std::uint8_t> in) {
  std::uint32_t u = 0;
  for (std::size_t i = in.size(); i-- > 0;) u = (u << 8) | in[i];
  switch (t) {
    case PType::I8: return static_cast<std::int8_t>(static_cast<std::uint8_t>(u));
    case PType::I32:
    case PType::Q16: return static_cast<std::int32_t>(u);
    default: return u;
  }
}

void encode_value(PType t, std::int64_t v, std::span<std::uint8_t> out) {
  (void)t;
  auto u = static_cast<std::uint64_t>(v);
  for (auto& b : out) {
    b = static_cast<std::uint8_t>(u & 0xFFu);
    u >>= 8;
  }
}

Abort read_config(const ParamSet& p, const ParamDef& row, std::uint8_t element, std::span<std::uint8_t> out) {
  if (row.source != Source::Config) return Abort::General;
  if (row.access == Access::Wo) return Abort::WriteOnly;
  if (row.type == PType::Str) {
    const std::string_view v = row.sget(p);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = k < v.size() ? static_cast<std::uint8_t>(v[k]) : 0;
    return Abort::None;
  }
  if (row.get == nullptr) return Abort::General;
  encode_value(row.type, row.get(p, element), out);
  return Abort::None;
}

WriteResult write_config_value(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::uint8_t element,
                               std::int64_t v) {
  if (row.source != Source::Config || row.set == nullptr) return {Abort::ReadOnly, Fault::InvalidParameter};
  if (v > row.max) return {Abort::ValueTooHigh, Fault::InvalidParameter};
  if (v < row.min) return {Abort::ValueTooLow, Fault::InvalidParameter};
  scratch = active;
  switch (row.set(scratch, element, v)) {
    case Check::Ok: break;
    case Check::Invalid: return {Abort::InvalidValue, Fault::InvalidParameter};
    case Check::Incompatible: return {Abort::ParamIncompatible, Fault::InvalidParameter};
  }
  const Fault f = validate(scratch);
  if (f != Fault::None) return {Abort::ParamIncompatible, f};
  active = scratch;
  return {};
}

WriteResult write_config_string(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::string_view v) {
  if (row.source != Source::Config || row.sset == nullptr) return {Abort::ReadOnly, Fault::InvalidParameter};
  if (v.size() > static_cast<std::size_t>(row.max)) return {Abort::LengthTooHigh, Fault::InvalidParameter};
  if (v.size() < static_cast<std::size_t>(row.min)) return {Abort::LengthTooLow, Fault::InvalidParameter};
  scratch = active;
  if (row.sset(scratch, v) != Check::Ok) return {Abort::InvalidValue, Fault::InvalidParameter};
  const Fault f = validate(scratch);
  if (f != Fault::None) return {Abort::ParamIncompatible, f};
  active = scratch;
  return {};
}

WriteResult write_config(ParamSet& active, ParamSet& scratch, const ParamDef& row, std::uint8_t element,
                         std::span<const std::uint8_t> in) {
  if (row.type == PType::Str)
    return write_config_string(active, scratch, row, std::string_view(reinterpret_cast<const char*>(in.data()), in.size()));
  if (in.size() != type_size(row.type)) return {Abort::TypeLength, Fault::InvalidParameter};
  return write_config_value(active, scratch, row, element, decode_value(row.type, in));
}

}  // namespace bf::params
