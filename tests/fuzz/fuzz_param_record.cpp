// libFuzzer: the parameter record decoder, bytes from flash or from a file (a power cut, a worn
// sector, a hand-edited file). Invariants: decoding never fails silently half-way: a record is
// either refused (and the defaults stand) or it yields a set the firmware's own check accepts,
// which encodes again and decodes to the same record.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "firmware/params/param_record.hpp"
#include "firmware/params/param_rules.hpp"
#include "firmware/params/param_set.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bf::params;
  static ParamSet p, back;
  p = default_param_set();
  const LoadResult r = decode_record(std::span<const std::uint8_t>(data, size), p);
  if (r.status != RecordStatus::Ok) return 0;
  if (validate(p) != bf::Fault::None) __builtin_trap();  // an accepted record is a valid set
  static std::array<std::uint8_t, kMaxRecord> rec, rec2;
  const std::size_t n = encode_record(p, r.seq, rec);
  if (n == 0) __builtin_trap();
  back = default_param_set();
  if (decode_record(std::span<const std::uint8_t>(rec.data(), n), back).status != RecordStatus::Ok) __builtin_trap();
  const std::size_t n2 = encode_record(back, r.seq, rec2);
  if (n2 != n || std::memcmp(rec.data(), rec2.data(), n) != 0) __builtin_trap();
  return 0;
}
