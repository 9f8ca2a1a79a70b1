// The stored form of a parameter set (one record, written whole):
//
//   offset  size  field
//   0       4     magic 0x52504642 ("BFPR")
//   4       2     layout version (kLayoutVersion)
//   6       2     reserved, 0
//   8       4     payload length in bytes
//   12      4     sequence number (each save: previous + 1; the two-sector store keeps the newest)
//   16      n     payload: one entry per stored value
//   16+n    4     CRC-32 of bytes 0 .. 16+n-1
// all little-endian.
//
// Payload entries are keyed by object dictionary address, so a record survives table growth:
// values the record lacks keep their defaults, entries the table no longer has are skipped.
//   layout 2 (current): index u16, sub u8, type u8 (PType), value u32 (8 bytes)
//   layout 1:           index u16, sub u8, value u32 (7 bytes)
// Layout 1 had no type tag; a changed type was then misread silently. Layout 2 tags each value,
// and an entry whose type no longer matches the table is skipped (default kept, counted).
// Layout 1 records are migrated on load: the type comes from the current table.
//
// Loading applies every entry through the table's setters and range checks, then cross-checks
// the whole set (param_rules.hpp). A record that fails any framing check, or whose content does
// not validate, is reported as corrupt and the defaults are used (never a mix).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/params/param_table.hpp"

namespace bf::params {

inline constexpr std::uint32_t kRecordMagic = 0x52504642;  // "BFPR"
inline constexpr std::uint16_t kLayoutVersion = 2;
inline constexpr std::size_t kRecordHeader = 16;
inline constexpr std::size_t kEntryV2 = 8;
inline constexpr std::size_t kEntryV1 = 7;
inline constexpr std::size_t kMaxRecord = kRecordHeader + stored_value_count() * kEntryV2 + 4;

struct RecordFrame {
  std::uint16_t version = 0;
  std::uint32_t length = 0;  // payload bytes
  std::uint32_t seq = 0;
  std::size_t total = 0;     // header + payload + CRC
};

enum class RecordStatus : std::uint8_t { Ok, Empty, Truncated, BadMagic, BadLength, BadCrc, UnknownVersion, BadContent };

// Framing check only (magic, length, CRC); fills `frame` on success. Used by the stores to
// pick the newest good record without decoding it.
RecordStatus check_frame(std::span<const std::uint8_t> rec, RecordFrame* frame);

// Writes the record for `p` into out; returns its length (0 when out is too small).
std::size_t encode_record(const ParamSet& p, std::uint32_t seq, std::span<std::uint8_t> out);

struct LoadResult {
  RecordStatus status = RecordStatus::Empty;
  std::uint16_t version = 0;
  std::uint32_t seq = 0;
  std::uint16_t applied = 0;   // entries taken
  std::uint16_t skipped = 0;   // entries unknown to this table, of another type, or out of range
};

// Decodes a record into `out`. On anything but Ok, `out` holds the defaults.
LoadResult decode_record(std::span<const std::uint8_t> rec, ParamSet& out);

}  // namespace bf::params
