// The NUCLEO image's parameter store (params::TwoSectorStore) on the emulated board, its two
// sectors in a host file (file_flash.hpp over semihost_file.hpp): proves a save survives a
// restart of the emulated board (run-flash-store.sh, label emulated-mcu).
// Semihosting command line (-append): FILE [F_REF_MN]
//   loads the record from FILE and prints "store-node: load status S seq N f_ref_mn X"
//   (S = params::RecordStatus: 0 ok, 1 empty, ... 5 bad CRC; the defaults when not ok), then,
//   when F_REF_MN is given, sets cell.f_ref_n to it and saves ("store-node: saved seq N").
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "boards/qemu-mps2-an500/board_store.hpp"

using namespace bf;

namespace {

char g_line[256];
std::array<std::uint8_t, params::kMaxRecord> g_rec;

void put_signed(std::int64_t v) {
  if (v < 0) {
    semihost::puts("-");
    v = -v;
  }
  semihost::put_dec(static_cast<std::uint64_t>(v));
}

}  // namespace

int main() {
  if (semihost::cmdline(g_line, sizeof g_line) <= 0) return 2;
  // image name, FILE, optional value
  char* p = g_line;
  while (*p != '\0' && *p != ' ') ++p;
  while (*p == ' ') ++p;
  char* path = p;
  while (*p != '\0' && *p != ' ') ++p;
  const bool have_value = *p == ' ';
  if (*p != '\0') *p++ = '\0';
  while (*p == ' ') ++p;
  bool neg = false;
  if (*p == '-') {
    neg = true;
    ++p;
  }
  std::int64_t value_mn = 0;
  for (; *p >= '0' && *p <= '9'; ++p) value_mn = value_mn * 10 + (*p - '0');
  if (neg) value_mn = -value_mn;
  if (*path == '\0') {
    semihost::puts("store-node: usage: -append 'FILE [F_REF_MN]'\n");
    return 2;
  }

  static mps2::SemihostFile file;
  if (!file.open(path)) {
    semihost::puts("store-node: cannot open the flash file\n");
    return 2;
  }
  static mps2::BoardFlash flash(file, mps2::kParamSectorSize);
  static mps2::BoardStore store(flash);

  params::ParamSet set;
  const std::int32_t n = store.load(g_rec);
  params::LoadResult r;
  if (n > 0) r = params::decode_record(std::span<const std::uint8_t>(g_rec.data(), static_cast<std::size_t>(n)), set);
  else set = params::default_param_set();
  semihost::puts("store-node: load status ");
  semihost::put_dec(static_cast<unsigned>(n < 0 ? params::RecordStatus::BadLength : r.status));
  semihost::puts(" seq ");
  semihost::put_dec(r.seq);
  semihost::puts(" f_ref_mn ");
  put_signed((static_cast<std::int64_t>(set.cell.f_ref_n.raw()) * 1000 + 32768) / 65536);
  semihost::puts("\n");
  if (!have_value) return 0;

  set.cell.f_ref_n = fx::q16::from_raw(static_cast<std::int32_t>((value_mn * 65536) / 1000));
  const std::size_t len = params::encode_record(set, 0, g_rec);
  if (len == 0 || store.save(std::span<const std::uint8_t>(g_rec.data(), len)) != hal::IoResult::Ok) {
    semihost::puts("store-node: save failed\n");
    return 1;
  }
  params::ParamSet back;
  const std::int32_t m = store.load(g_rec);
  const params::LoadResult rb =
      params::decode_record(std::span<const std::uint8_t>(g_rec.data(), static_cast<std::size_t>(m > 0 ? m : 0)), back);
  semihost::puts("store-node: saved seq ");
  semihost::put_dec(rb.seq);
  semihost::puts("\n");
  return 0;
}
