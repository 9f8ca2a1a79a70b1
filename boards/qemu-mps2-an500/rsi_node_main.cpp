// RSI over the emulated Ethernet: the firmware's RSI link (firmware/rsi) on firmware/net's
// ARP/IPv4/UDP stack on QEMU's LAN9118, on the Cortex-M7. It answers every good robot packet
// with a zero correction, echoing its IPOC, so the host's robot emulator
// (`beltforce sim robot --sensor 127.0.0.1:PORT`) can run its real-time session against the
// target ISA through QEMU user networking (run-rsi-lan9118.sh sets up the UDP hostfwd).
// Slirp's fixed addresses: the guest is 10.0.2.15, the host appears as 10.0.2.2.
// Prints its counters every 1000 packets and exits (status 0) after BF_RSI_NODE_PACKETS packets
// when that is given on the semihosting command line (-append N).
#include <array>
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "boards/qemu-mps2-an500/lan9118.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/net/udp_stack.hpp"
#include "firmware/rsi/rsi_link.hpp"

using namespace bf;

namespace {

constexpr std::uint32_t kGuestIp = 0x0A00020F, kHostIp = 0x0A000202;  // 10.0.2.15, 10.0.2.2
constexpr std::uint16_t kRsiPort = 49152;

constexpr std::uint32_t kSysTickHz = 25'000'000;  // mps2-an500 SYSCLK (QEMU's model)

mps2::Lan9118 g_eth;
FaultLog g_faults;

std::uint32_t parse_count() {
  char line[64];
  if (semihost::cmdline(line, sizeof line) <= 0) return 0;
  // skip the image name
  std::size_t i = 0;
  while (line[i] != '\0' && line[i] != ' ') ++i;
  while (line[i] == ' ') ++i;
  std::uint32_t n = 0;
  for (; line[i] >= '0' && line[i] <= '9'; ++i) n = n * 10 + static_cast<std::uint32_t>(line[i] - '0');
  return n;
}

void report(const rsi::LinkCounters& c, const net::NetCounters& n) {
  semihost::puts("rsi-node: accepted ");
  semihost::put_dec(c.accepted);
  semihost::puts(" replies ");
  semihost::put_dec(c.replies);
  semihost::puts(" rejected ");
  semihost::put_dec(c.malformed + c.oversize + c.missing_ipoc + c.out_of_range + c.wrong_peer);
  semihost::puts(" | frames ");
  semihost::put_dec(n.rx_frames);
  semihost::puts(" arp ");
  semihost::put_dec(n.arp_replies);
  semihost::puts(" drops ");
  semihost::put_dec(n.drop_not_for_us + n.drop_ethertype + n.drop_ip_checksum + n.drop_udp_checksum + n.drop_port +
                    n.drop_protocol + n.drop_fragment + n.drop_queue_full);
  semihost::puts("\n");
}

}  // namespace

// The idle loop sleeps in WFI between 0.25 ms SysTick wake-ups instead of spinning on the
// LAN9118's registers: every MMIO poll takes QEMU's global lock, and a guest that polls without
// pause starves the I/O thread that delivers the datagrams (measured: replies a cycle late).
extern "C" void SysTick_Handler() {}

int main() {
  *reinterpret_cast<volatile std::uint32_t*>(0xE000E014) = kSysTickHz / 4000 - 1;  // SYST_RVR
  *reinterpret_cast<volatile std::uint32_t*>(0xE000E018) = 0;                      // SYST_CVR
  *reinterpret_cast<volatile std::uint32_t*>(0xE000E010) = 7;  // CLKSOURCE | TICKINT | ENABLE
  const std::uint32_t stop_after = parse_count();
  net::NetConfig ncfg;
  ncfg.ip = kGuestIp;
  ncfg.udp_port = kRsiPort;
  if (!g_eth.init(ncfg.mac)) {
    semihost::puts("rsi-node: no LAN9118 at 0xA0000000 (run with -nic user,model=lan9118)\n");
    return 2;
  }
  static net::UdpPort<mps2::Lan9118> udp(g_eth, ncfg);
  rsi::LinkConfig lcfg;
  lcfg.robot = hal::Endpoint{kHostIp, 0};
  static rsi::RsiLink<net::UdpPort<mps2::Lan9118>> link(udp, lcfg, &g_faults);
  // Announce ourselves to the host side: slirp learns our MAC from the request (otherwise it
  // has to ARP for us first and the robot's first datagram goes unanswered).
  (void)udp.resolve(kHostIp);
  semihost::puts("rsi-node: listening on 10.0.2.15:49152\n");
  for (;;) {
    const rsi::PollResult p = link.poll();
    if (p.event == rsi::LinkEvent::Idle) asm volatile("wfi");
    if (p.event != rsi::LinkEvent::Packet) continue;
    rsi::SenReply reply{};
    (void)link.reply(reply);
    const std::uint32_t n = link.counters().accepted;
    if (n % 1000 == 0) report(link.counters(), udp.stack().counters());
    if (stop_after != 0 && n >= stop_after) {
      report(link.counters(), udp.stack().counters());
      return 0;
    }
  }
}
