// The firmware's ATI driver (firmware/sensing) on the emulated Cortex-M7, talking CAN to the
// host's NETCANOEM emulator through the CAN tunnel (board_net.hpp): QEMU LAN9118 -> UDP ->
// `beltforce can-bridge` -> `beltforce sim sensor --can udp:...`. The sensor path of the NUCLEO
// image with only the CAN HAL class swapped. Polls at the product's 1 kHz, tares once running (the
// host applies its load later: `sim sensor --load-at`), then after N tared samples (semihosting
// command line, default 500; the means are over the last quarter, well after the load came) or
// at the first latched fault (a sensor that
// stops answering: 101 sensor_timeout) prints the achieved rate, the mean wrench, the driver's
// counters and the faults, and exits: 0 with N samples and no fault latched, 1 otherwise (the
// host test, run-can-tunnel-ati.sh, judges the figures).
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "boards/qemu-mps2-an500/board_net.hpp"
#include "boards/qemu-mps2-an500/board_time.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_driver.hpp"

using namespace bf;

namespace {

using mps2::now_ns;

std::uint32_t parse_count() {
  char line[64];
  if (semihost::cmdline(line, sizeof line) <= 0) return 0;
  std::size_t i = 0;
  while (line[i] != '\0' && line[i] != ' ') ++i;
  while (line[i] == ' ') ++i;
  std::uint32_t n = 0;
  for (; line[i] >= '0' && line[i] <= '9'; ++i) n = n * 10 + static_cast<std::uint32_t>(line[i] - '0');
  return n;
}

void put_signed(std::int64_t v) {
  if (v < 0) {
    semihost::puts("-");
    v = -v;
  }
  semihost::put_dec(static_cast<std::uint64_t>(v));
}

}  // namespace

int main() {
  mps2::systick_start();
  std::uint32_t want = parse_count();
  if (want == 0) want = 500;
  mps2::BoardNet* net = mps2::board_net_init();
  if (net == nullptr) {
    semihost::puts("ati-node: no LAN9118 at 0xA0000000 (run with -nic user,model=lan9118)\n");
    return 2;
  }
  semihost::puts("ati-node: listening on 10.0.2.15:47000\n");
  static FaultLog faults;
  sensing::ati::AtiDriverConfig dc;  // the product's 1 kHz poll and 2 ms answer timeout
  // ... but 100 consecutive misses (not 10) before 101: TCG on a shared host stalls the guest or
  // the host tools for tens of ms now and then (measured: ~2 % of answers late, in bursts); a
  // sensor that really went silent still latches 101 after 100 ms.
  dc.lost_after = 100;
  static sensing::ati::AtiDriver<mps2::BoardCan> drv(net->can, dc, faults);
  // Wait (bounded, 20 s) for the bridge: until it greets us the driver's requests would go
  // nowhere and its start-up would fail before the host side is up.
  const std::uint64_t give_up = now_ns() + 20'000'000'000ull;
  while (!net->can.has_peer()) {
    net->can.drain();
    if (now_ns() > give_up) {
      semihost::puts("ati-node: no CAN tunnel peer within 20 s\n");
      return 3;
    }
    asm volatile("wfi");
  }
  drv.start(now_ns());
  std::uint32_t n = 0, trusted = 0, averaged = 0;
  bool tare_asked = false;
  std::uint64_t first_ns = 0, last_ns = 0;
  std::int64_t sum_fz_mn = 0, sum_fx_mn = 0;
  while (n < want) {
    const std::uint64_t t = now_ns();
    if (t > give_up + 60'000'000'000ull) break;  // bounded in any case
    if (faults.latched() != Fault::None) break;  // e.g. 101 when the sensor stops answering
    drv.poll(t);
    sensing::ati::AtiSample s;
    if (!tare_asked && drv.core().state() == sensing::ati::AtiState::Running)
      tare_asked = drv.tare(false) == sensing::TareResult::Started;
    while (drv.pop(s)) {
      if (!s.tared) continue;
      if (n == 0) first_ns = s.t_ns;
      last_ns = s.t_ns;
      ++n;
      if (!s.trusted) continue;
      ++trusted;
      if (n <= want - want / 4) continue;
      ++averaged;
      sum_fz_mn += (static_cast<std::int64_t>(s.wrench[2].raw()) * 1000) / 65536;
      sum_fx_mn += (static_cast<std::int64_t>(s.wrench[0].raw()) * 1000) / 65536;
    }
    asm volatile("wfi");
  }
  const auto& st = drv.core().stats();
  semihost::puts("ati-node: samples ");
  semihost::put_dec(n);
  semihost::puts(" trusted ");
  semihost::put_dec(trusted);
  semihost::puts(" rate_hz ");
  semihost::put_dec(n > 1 ? (std::uint64_t{n - 1} * 1'000'000'000ull) / (last_ns - first_ns + 1) : 0);
  semihost::puts(" fz_mn ");
  put_signed(averaged > 0 ? sum_fz_mn / averaged : 0);
  semihost::puts(" fx_mn ");
  put_signed(averaged > 0 ? sum_fx_mn / averaged : 0);
  semihost::puts(" averaged ");
  semihost::put_dec(averaged);
  semihost::puts(" | requests ");
  semihost::put_dec(st.requests);
  semihost::puts(" dropped ");
  semihost::put_dec(st.dropped);
  semihost::puts(" startups ");
  semihost::put_dec(st.startups);
  semihost::puts(" | tunnel lost ");
  semihost::put_dec(net->can.sequence().lost);
  semihost::puts(" malformed ");
  semihost::put_dec(net->can.counters().malformed);
  semihost::puts(" | faults");
  for (const auto& fi : kFaultTable)
    if (faults.count(fi.code) > 0) {
      semihost::puts(" ");
      semihost::put_dec(static_cast<unsigned>(fi.code));
      semihost::puts("x");
      semihost::put_dec(faults.count(fi.code));
    }
  semihost::puts(" latched ");
  semihost::put_dec(static_cast<unsigned>(faults.latched()));
  semihost::puts("\n");
  return n == want && faults.latched() == Fault::None ? 0 : 1;
}
