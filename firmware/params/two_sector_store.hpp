// Power-cut-safe parameter store over two flash sectors (the MCU's hal::ParamStore).
//
// Each sector holds at most one record (param_record.hpp framing: magic, length, sequence, CRC).
// save(rec):
//   1. target = the sector NOT holding the newest good record;
//   2. erase target; program the record (sequence = newest + 1) unit by unit; read it back and
//      check magic, length and CRC;
//   3. only then erase the other sector (the older record).
// load(): the good record with the newest sequence (serial-number arithmetic, so wrap-around is
// fine). A cut anywhere in step 2 leaves the old record intact and the new one failing its CRC;
// a cut in step 3 leaves the new one intact (and possibly a half-erased old one that fails its
// CRC): after any cut exactly one complete set loads, the old or the new one.
//
// The board supplies the flash through the SectorFlash concept (STM32H7: 128 KiB sectors,
// 32-byte flash words). The record's sequence number is overwritten by save(), so callers
// can pass any value.
#pragma once

#include <concepts>
#include <cstdint>
#include <span>

#include "firmware/params/crc32.hpp"
#include "firmware/params/param_record.hpp"
#include "hal/can.hpp"  // IoResult

namespace bf::params {

template <class T>
concept SectorFlash = requires(T& f, const T& cf, std::uint8_t sector, std::uint32_t offset,
                               std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  { cf.sector_size() } -> std::same_as<std::uint32_t>;
  { cf.program_unit() } -> std::same_as<std::uint32_t>;  // bytes programmed at once; offsets aligned to it
  { f.erase(sector) } -> std::same_as<bool>;              // sector 0 or 1; erased bytes read 0xFF
  { f.program(sector, offset, in) } -> std::same_as<bool>;  // in.size() == program_unit()
  { cf.read(sector, offset, out) } -> std::same_as<bool>;
};

template <SectorFlash Flash>
class TwoSectorStore {
 public:
  explicit TwoSectorStore(Flash& flash) : flash_(flash) {}

  // Copies the newest good record into out; its length, 0 when nothing is stored (both sectors
  // erased), -1 when a good record exists but does not fit in out, or when no good record exists
  // but something was written (corrupt records, a first save cut short): the node then reports
  // StoreCorrupt (402) with the defaults, instead of booting on them as if never configured.
  std::int32_t load(std::span<std::uint8_t> out) {
    const int s = newest(nullptr);
    if (s < 0) return blank(0) && blank(1) ? 0 : -1;
    RecordFrame fr;
    (void)probe(static_cast<std::uint8_t>(s), &fr);
    if (fr.total > out.size()) return -1;
    if (!flash_.read(static_cast<std::uint8_t>(s), 0, out.first(fr.total))) return -1;
    return static_cast<std::int32_t>(fr.total);
  }

  hal::IoResult save(std::span<const std::uint8_t> rec) {
    RecordFrame in;
    if (check_frame(rec, &in) != RecordStatus::Ok || in.total > flash_.sector_size() || in.total > sizeof(staging_))
      return hal::IoResult::Error;
    std::uint32_t seq = 0;
    const int cur = newest(&seq);
    const std::uint8_t target = cur == 0 ? 1 : 0;
    // Renumber: the copy gets sequence newest + 1 and a fresh CRC.
    std::uint8_t* buf = staging_;
    for (std::size_t i = 0; i < in.total; ++i) buf[i] = rec[i];
    const std::uint32_t next = cur < 0 ? 1u : seq + 1u;
    for (int i = 0; i < 4; ++i) buf[12 + i] = static_cast<std::uint8_t>(next >> (8 * i));
    const std::uint32_t crc = crc32(std::span<const std::uint8_t>(buf, in.total - 4));
    for (int i = 0; i < 4; ++i) buf[in.total - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));

    if (!flash_.erase(target)) return hal::IoResult::Error;
    const std::uint32_t unit = flash_.program_unit();
    std::uint8_t word[kUnitMax];
    if (unit == 0 || unit > kUnitMax) return hal::IoResult::Error;
    for (std::uint32_t off = 0; off < in.total; off += unit) {
      for (std::uint32_t k = 0; k < unit; ++k) word[k] = off + k < in.total ? buf[off + k] : 0xFF;
      if (!flash_.program(target, off, std::span<const std::uint8_t>(word, unit))) return hal::IoResult::Error;
    }
    RecordFrame back;
    if (!probe(target, &back) || back.seq != next) return hal::IoResult::Error;
    // The new record is verified: the old one may go. (If this erase is cut short, load() still
    // picks the new record: the old one is either intact with a lower sequence or fails its CRC.)
    if (cur >= 0 && !flash_.erase(static_cast<std::uint8_t>(cur))) return hal::IoResult::Error;
    return hal::IoResult::Ok;
  }

 private:
  static constexpr std::uint32_t kUnitMax = 64;

  // Reads sector s's record into the staging buffer and checks its framing.
  bool probe(std::uint8_t s, RecordFrame* fr) {
    const std::size_t n = flash_.sector_size() < sizeof(staging_) ? flash_.sector_size() : sizeof(staging_);
    if (!flash_.read(s, 0, std::span<std::uint8_t>(staging_, n))) return false;
    return check_frame(std::span<const std::uint8_t>(staging_, n), fr) == RecordStatus::Ok;
  }

  // True when the part of sector s a record can occupy reads erased (all 0xFF).
  bool blank(std::uint8_t s) {
    const std::size_t n = flash_.sector_size() < sizeof(staging_) ? flash_.sector_size() : sizeof(staging_);
    if (!flash_.read(s, 0, std::span<std::uint8_t>(staging_, n))) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (staging_[i] != 0xFF) return false;
    return true;
  }

  // Sector with the newest good record (0 or 1), or -1.
  int newest(std::uint32_t* seq) {
    RecordFrame a, b;
    const bool ok0 = probe(0, &a);
    const bool ok1 = probe(1, &b);
    int s = -1;
    if (ok0 && ok1) s = static_cast<std::int32_t>(b.seq - a.seq) > 0 ? 1 : 0;
    else if (ok0) s = 0;
    else if (ok1) s = 1;
    if (seq != nullptr && s >= 0) *seq = s == 0 ? a.seq : b.seq;
    return s;
  }

  Flash& flash_;
  std::uint8_t staging_[kMaxRecord + kUnitMax]{};
};

}  // namespace bf::params
