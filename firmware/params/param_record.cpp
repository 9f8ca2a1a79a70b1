#include "firmware/params/param_record.hpp"

#include "firmware/params/crc32.hpp"
#include "firmware/params/param_access.hpp"
#include "firmware/params/param_rules.hpp"

namespace bf::params {

namespace {
std::uint32_t le(std::span<const std::uint8_t> b, std::size_t at, std::size_t n) {
  std::uint32_t v = 0;
  for (std::size_t i = n; i-- > 0;) v = (v << 8) | b[at + i];
  return v;
}
void put(std::span<std::uint8_t> b, std::size_t at, std::size_t n, std::uint32_t v) {
  for (std::size_t i = 0; i < n; ++i) {
    b[at + i] = static_cast<std::uint8_t>(v & 0xFFu);
    v >>= 8;
  }
}
}  // namespace

RecordStatus check_frame(std::span<const std::uint8_t> rec, RecordFrame* frame) {
  if (rec.empty()) return RecordStatus::Empty;
  if (rec.size() < kRecordHeader + 4) return RecordStatus::Truncated;
  if (le(rec, 0, 4) != kRecordMagic) return RecordStatus::BadMagic;
  const std::uint32_t length = le(rec, 8, 4);
  if (length > rec.size() - kRecordHeader - 4) return RecordStatus::BadLength;
  const std::size_t body = kRecordHeader + length;
  if (crc32(rec.first(body)) != le(rec, body, 4)) return RecordStatus::BadCrc;
  if (frame != nullptr) *frame = {static_cast<std::uint16_t>(le(rec, 4, 2)), length, le(rec, 12, 4), body + 4};
  return RecordStatus::Ok;
}

std::size_t encode_record(const ParamSet& p, std::uint32_t seq, std::span<std::uint8_t> out) {
  const std::size_t length = stored_value_count() * kEntryV2;
  if (out.size() < kRecordHeader + length + 4) return 0;
  put(out, 0, 4, kRecordMagic);
  put(out, 4, 2, kLayoutVersion);
  put(out, 6, 2, 0);
  put(out, 8, 4, static_cast<std::uint32_t>(length));
  put(out, 12, 4, seq);
  std::size_t at = kRecordHeader;
  for (const auto& r : kParamTable) {
    if (r.source != Source::Config) continue;
    if (r.type == PType::Str) {
      // A string: consecutive entries at the same address, 4 characters each, zero-padded.
      const std::string_view v = r.sget(p);
      for (unsigned c = 0; c < stored_entries(r); ++c) {
        put(out, at, 2, r.index);
        out[at + 2] = r.sub;
        out[at + 3] = static_cast<std::uint8_t>(r.type);
        for (unsigned k = 0; k < 4; ++k) out[at + 4 + k] = 4 * c + k < v.size() ? static_cast<std::uint8_t>(v[4 * c + k]) : 0;
        at += kEntryV2;
      }
      continue;
    }
    const unsigned n = r.count == 0 ? 1u : r.count;
    for (unsigned e = 0; e < n; ++e) {
      put(out, at, 2, r.index);
      out[at + 2] = static_cast<std::uint8_t>(r.sub + e);
      out[at + 3] = static_cast<std::uint8_t>(r.type);
      put(out, at + 4, 4, static_cast<std::uint32_t>(r.get(p, static_cast<std::uint8_t>(e))));
      at += kEntryV2;
    }
  }
  put(out, at, 4, crc32(out.first(at)));
  return at + 4;
}

LoadResult decode_record(std::span<const std::uint8_t> rec, ParamSet& out) {
  LoadResult res;
  out = default_param_set();
  RecordFrame fr;
  res.status = check_frame(rec, &fr);
  if (res.status != RecordStatus::Ok) return res;
  res.version = fr.version;
  res.seq = fr.seq;
  const std::size_t entry = fr.version == 2 ? kEntryV2 : fr.version == 1 ? kEntryV1 : 0;
  if (entry == 0) {
    res.status = RecordStatus::UnknownVersion;
    return res;
  }
  if (fr.length % entry != 0) {
    res.status = RecordStatus::BadLength;
    return res;
  }
  // Entries go straight into `out` (setters only, no per-entry cross-check: a stored set passes
  // through inconsistent intermediate states); the whole set is validated at the end.
  // A string arrives as consecutive 4-character entries; it is set once its last entry is in.
  char text[64];
  std::size_t text_len = 0;
  std::uint16_t text_entries = 0;
  const ParamDef* text_row = nullptr;
  auto flush_text = [&]() {
    if (text_row == nullptr) return;
    const bool ok = text_len >= static_cast<std::size_t>(text_row->min) && text_len <= static_cast<std::size_t>(text_row->max) &&
                    text_row->sset(out, std::string_view(text, text_len)) == Check::Ok;
    (ok ? res.applied : res.skipped) = static_cast<std::uint16_t>((ok ? res.applied : res.skipped) + text_entries);
    text_row = nullptr;
    text_len = 0;
    text_entries = 0;
  };
  for (std::size_t at = kRecordHeader; at < kRecordHeader + fr.length; at += entry) {
    const auto index = static_cast<std::uint16_t>(le(rec, at, 2));
    const std::uint8_t sub = rec[at + 2];
    std::uint8_t element = 0;
    const ParamDef* row = find_row(index, sub, &element);
    if (row != text_row) flush_text();
    if (row != nullptr && row->source == Source::Config && row->type == PType::Str && entry == kEntryV2 &&
        rec[at + 3] == static_cast<std::uint8_t>(PType::Str)) {
      text_row = row;
      ++text_entries;
      for (std::size_t k = 0; k < 4; ++k)
        if (rec[at + 4 + k] != 0 && text_len < sizeof text) text[text_len++] = static_cast<char>(rec[at + 4 + k]);
      continue;
    }
    if (row == nullptr || row->source != Source::Config || row->set == nullptr) {
      ++res.skipped;
      continue;
    }
    std::uint32_t raw = 0;
    if (entry == kEntryV2) {
      if (rec[at + 3] != static_cast<std::uint8_t>(row->type)) {
        ++res.skipped;
        continue;
      }
      raw = le(rec, at + 4, 4);
    } else {
      raw = le(rec, at + 3, 4);  // layout 1: the type is the current table's
    }
    std::uint8_t bytes[4];
    put(std::span<std::uint8_t>(bytes, 4), 0, 4, raw);
    const std::int64_t v = decode_value(row->type, std::span<const std::uint8_t>(bytes, type_size(row->type)));
    if (v < row->min || v > row->max || row->set(out, element, v) != Check::Ok) {
      ++res.skipped;
      continue;
    }
    ++res.applied;
  }
  flush_text();
  if (validate(out) != Fault::None) {
    out = default_param_set();
    res.status = RecordStatus::BadContent;
  }
  return res;
}

}  // namespace bf::params
