// The emulated board's flash store (boards/qemu-mps2-an500/file_flash.hpp) on an in-memory file:
// the NUCLEO's two-sector store saves and loads through it, a record survives a "restart" (new
// flash and store objects over the same file), flash rules hold (no program over unerased
// bytes, alignment), a blank file is blank flash, and a save cut short keeps the old record.
// Runs on host and target; the real host file is run-flash-store.sh's (label emulated-mcu).
#include "boards/qemu-mps2-an500/file_flash.hpp"

#include <array>
#include <cstdint>

#include "firmware/params/param_record.hpp"
#include "firmware/params/two_sector_store.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;

namespace {

constexpr std::uint32_t kSector = 4096;

// A file of up to two sectors; bytes never written read as 0xFF (file_flash.hpp's contract).
// fail_after: writes left before every write fails (a power cut), -1 = never.
struct MemFile {
  std::array<std::uint8_t, 2 * kSector> bytes{};
  std::uint32_t len = 0;
  int fail_after = -1;
  bool read_at(std::uint32_t off, std::span<std::uint8_t> out) {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = off + i < len ? bytes[off + i] : std::uint8_t{0xFF};
    return true;
  }
  bool write_at(std::uint32_t off, std::span<const std::uint8_t> in) {
    if (fail_after == 0) return false;
    if (fail_after > 0) --fail_after;
    if (off + in.size() > bytes.size()) return false;
    for (std::uint32_t i = len; i < off; ++i) bytes[i] = 0xFF;
    for (std::size_t i = 0; i < in.size(); ++i) bytes[off + i] = in[i];
    if (off + in.size() > len) len = static_cast<std::uint32_t>(off + in.size());
    return true;
  }
};
static_assert(mps2::ByteFile<MemFile>);
using Flash = mps2::FileSectorFlash<MemFile>;
static_assert(params::SectorFlash<Flash>);
static_assert(params::kMaxRecord <= kSector, "a record must fit one emulated sector");

MemFile g_file;
std::array<std::uint8_t, params::kMaxRecord> g_rec, g_out;

std::span<const std::uint8_t> record_with_fref(std::int32_t raw) {
  params::ParamSet p = params::default_param_set();
  p.cell.f_ref_n = fx::q16::from_raw(raw);
  const std::size_t n = params::encode_record(p, 0, g_rec);
  return std::span<const std::uint8_t>(g_rec.data(), n);
}

std::int32_t loaded_fref(params::TwoSectorStore<Flash>& st) {
  const std::int32_t n = st.load(g_out);
  if (n <= 0) return -1;
  params::ParamSet p;
  const auto r = params::decode_record(std::span<const std::uint8_t>(g_out.data(), static_cast<std::size_t>(n)), p);
  return r.status == params::RecordStatus::Ok ? p.cell.f_ref_n.raw() : -2;
}

}  // namespace

TEST_GROUP(FileFlash) {
  void setup() override { g_file = MemFile{}; }
};

TEST(FileFlash, ABlankFileIsBlankFlashAndLoadsNothing) {
  Flash f(g_file, kSector);
  params::TwoSectorStore<Flash> st(f);
  LONGS_EQUAL(0, st.load(g_out));
}

TEST(FileFlash, ASaveSurvivesARestart) {
  {
    Flash f(g_file, kSector);
    params::TwoSectorStore<Flash> st(f);
    CHECK(hal::IoResult::Ok == st.save(record_with_fref(20 << 16)));
    CHECK(hal::IoResult::Ok == st.save(record_with_fref(21 << 16)));  // the other sector
  }
  Flash f(g_file, kSector);  // "restart": nothing but the file carries over
  params::TwoSectorStore<Flash> st(f);
  LONGS_EQUAL(21 << 16, loaded_fref(st));
}

TEST(FileFlash, FlashRulesHold) {
  Flash f(g_file, kSector);
  std::array<std::uint8_t, Flash::kUnit> unit{};
  unit.fill(0x00);
  CHECK(f.program(0, 0, unit));
  CHECK_FALSE(f.program(0, 0, unit));  // not erased
  CHECK_FALSE(f.program(0, 16, unit));  // misaligned
  CHECK_FALSE(f.program(0, kSector, unit));  // past the sector
  CHECK_FALSE(f.program(2, 0, unit));  // no third sector
  CHECK_FALSE(f.program(0, 32, std::span<const std::uint8_t>(unit.data(), 16)));  // not a whole unit
  CHECK(f.erase(0));
  CHECK(f.program(0, 0, unit));  // erased again: programmable
  std::array<std::uint8_t, 4> four{};
  CHECK(f.read(1, kSector - 4, four));
  LONGS_EQUAL(0xFF, four[3]);
  CHECK_FALSE(f.read(1, kSector - 3, four));
}

TEST(FileFlash, ASaveCutShortKeepsTheOldRecord) {
  Flash f(g_file, kSector);
  params::TwoSectorStore<Flash> st(f);
  CHECK(hal::IoResult::Ok == st.save(record_with_fref(20 << 16)));
  g_file.fail_after = kSector / Flash::kUnit + 3;  // the erase, then a few units of the new record
  CHECK(hal::IoResult::Error == st.save(record_with_fref(25 << 16)));
  g_file.fail_after = -1;
  Flash f2(g_file, kSector);
  params::TwoSectorStore<Flash> st2(f2);
  LONGS_EQUAL(20 << 16, loaded_fref(st2));
}
