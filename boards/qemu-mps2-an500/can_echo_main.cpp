// CAN over the emulated board's tunnel (board_net.hpp), proved without the cell runtime: every
// standard frame with ID < 0x7FE is answered with ID+1 and the same data, so the host's
// `beltforce can-ping --can udp:...` (through `beltforce can-bridge`) measures round trips and
// frames cross both ways. Frame 0x7E0 asks for the tunnel's counters, answered as 0x7E1 with
// four big-endian u16 (saturated): malformed datagrams, lost datagrams, stale datagrams, frames
// echoed. It also answers RSI on UDP 49152 with a zero correction, as rsi_node does, so both
// local ports of the one stack are exercised at once (run-can-tunnel.sh step 4). Exits
// (status 0) after N echoes when N is given on the semihosting command line.
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "boards/qemu-mps2-an500/board_net.hpp"
#include "boards/qemu-mps2-an500/board_time.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/rsi/rsi_link.hpp"

using namespace bf;

namespace {

constexpr std::uint32_t kStatsRequest = 0x7E0, kStatsReply = 0x7E1;

std::uint32_t parse_count() {
  char line[64];
  if (semihost::cmdline(line, sizeof line) <= 0) return 0;
  std::size_t i = 0;
  while (line[i] != '\0' && line[i] != ' ') ++i;  // the image name
  while (line[i] == ' ') ++i;
  std::uint32_t n = 0;
  for (; line[i] >= '0' && line[i] <= '9'; ++i) n = n * 10 + static_cast<std::uint32_t>(line[i] - '0');
  return n;
}

void put16(hal::CanFrame& f, int at, std::uint32_t v) {
  if (v > 0xFFFF) v = 0xFFFF;
  f.data[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(v >> 8);
  f.data[static_cast<std::size_t>(at + 1)] = static_cast<std::uint8_t>(v);
}

void report(const mps2::BoardCan& can, std::uint32_t echoed) {
  const auto& c = can.counters();
  semihost::puts("can-echo: echoed ");
  semihost::put_dec(echoed);
  semihost::puts(" rx datagrams ");
  semihost::put_dec(c.rx_datagrams);
  semihost::puts(" frames ");
  semihost::put_dec(c.rx_frames);
  semihost::puts(" malformed ");
  semihost::put_dec(c.malformed);
  semihost::puts(" lost ");
  semihost::put_dec(can.sequence().lost);
  semihost::puts(" stale ");
  semihost::put_dec(can.sequence().stale);
  semihost::puts(" tx ");
  semihost::put_dec(c.tx_datagrams);
  semihost::puts(" tx errors ");
  semihost::put_dec(c.tx_errors);
  semihost::puts("\n");
}

void report_rsi(const rsi::LinkCounters& c) {
  semihost::puts("can-echo: rsi accepted ");
  semihost::put_dec(c.accepted);
  semihost::puts(" replies ");
  semihost::put_dec(c.replies);
  semihost::puts("\n");
}

}  // namespace

int main() {
  mps2::systick_start();  // idle in WFI between 0.25 ms wake-ups (board_time.cpp says why)
  const std::uint32_t stop_after = parse_count();
  mps2::BoardNet* net = mps2::board_net_init();
  if (net == nullptr) {
    semihost::puts("can-echo: no LAN9118 at 0xA0000000 (run with -nic user,model=lan9118)\n");
    return 2;
  }
  mps2::BoardCan& can = net->can;
  static FaultLog faults;
  rsi::LinkConfig lcfg;
  lcfg.robot = hal::Endpoint{mps2::kHostIp, 0};
  static rsi::RsiLink<mps2::BoardUdp> rsi_link(net->udp, lcfg, &faults);
  semihost::puts("can-echo: listening on 10.0.2.15:47000 (CAN tunnel), 10.0.2.15:49152 (RSI)\n");
  std::uint32_t echoed = 0;
  for (;;) {
    hal::CanFrame f;
    bool any = false;
    while (can.receive(f) == hal::IoResult::Ok) {
      any = true;
      if (f.extended || f.rtr) continue;
      if (f.id == kStatsRequest) {
        hal::CanFrame r;
        r.id = kStatsReply;
        r.dlc = 8;
        put16(r, 0, can.counters().malformed);
        put16(r, 2, can.sequence().lost);
        put16(r, 4, can.sequence().stale);
        put16(r, 6, echoed);
        (void)can.send(r);
        report(can, echoed);
        report_rsi(rsi_link.counters());
        continue;
      }
      if (f.id >= 0x7FE) continue;
      f.id += 1;
      if (can.send(f) == hal::IoResult::Ok) ++echoed;
      if (stop_after != 0 && echoed >= stop_after) {
        report(can, echoed);
        return 0;
      }
    }
    const rsi::PollResult p = rsi_link.poll();
    if (p.event == rsi::LinkEvent::Packet) {
      (void)rsi_link.reply(rsi::SenReply{});
      any = true;
    }
    if (!any && p.event == rsi::LinkEvent::Idle) asm volatile("wfi");
  }
}
