// fuzz_seeds DIR: writes the seed inputs that only the product's own encoders can make (a
// parameter record with its CRC, Ethernet frames with their checksums, tunnel datagrams), one
// folder per fuzz target under DIR. scripts/fuzz.sh runs it before the fuzzers; the hand-written
// seeds are in tests/fuzz/corpus/.
#include <sys/stat.h>

#include <array>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>

#include "firmware/net/can_tunnel.hpp"
#include "firmware/net/udp_stack.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/params/param_set.hpp"
#include "firmware/rsi/rsi_test_packets.hpp"

namespace {
std::string g_dir;
void put(const std::string& target, const std::string& name, std::span<const std::uint8_t> bytes) {
  const std::string d = g_dir + "/" + target;
  mkdir(g_dir.c_str(), 0755);
  mkdir(d.c_str(), 0755);
  if (FILE* f = std::fopen((d + "/" + name).c_str(), "wb")) {
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
}
void put_text(const std::string& target, const std::string& name, std::string_view s) {
  put(target, name, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds DIR\n");
    return 2;
  }
  g_dir = argv[1];
  using namespace bf;
  // parameter records: the defaults, and a changed set
  static std::array<std::uint8_t, params::kMaxRecord> rec{};
  params::ParamSet p = params::default_param_set();
  put("param_record", "defaults", std::span<const std::uint8_t>(rec.data(), params::encode_record(p, 1, rec)));
  p.cell.f_ref_n = fx::q16::from_int(20);
  p.canopen.node_id = 0x11;
  put("param_record", "changed", std::span<const std::uint8_t>(rec.data(), params::encode_record(p, 7, rec)));
  // Ethernet frames towards the board: RSI and tunnel datagrams, an ARP request
  net::NetConfig robot;
  robot.mac = {0x00, 0x1B, 0x21, 0xAA, 0xBB, 0xCC};
  robot.ip = 0xC0A80101;
  robot.udp_port = 59152;
  robot.static_arp[0] = net::ArpEntry{0xC0A80102, {0x02, 0x42, 0x46, 0x00, 0x00, 0x02}, true, true};
  net::UdpStack peer(robot);
  std::array<std::uint8_t, net::kMaxFrame> frame{};
  const std::string_view pkt = rsi::test_packets::kFull;
  std::size_t n = peer.build(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()),
                             hal::Endpoint{0xC0A80102, 49152}, frame);
  put("udp_stack", "rsi", std::span<const std::uint8_t>(frame.data(), n));
  const std::uint8_t small[] = {1, 0, 0, 0, 0};
  n = peer.build(small, hal::Endpoint{0xC0A80102, 47000}, frame);
  put("udp_stack", "tunnel_keepalive", std::span<const std::uint8_t>(frame.data(), n));
  n = peer.build_arp_request(0xC0A80102, frame);
  put("udp_stack", "arp_request", std::span<const std::uint8_t>(frame.data(), n));
  // tunnel datagrams
  std::array<hal::CanFrame, 3> fs{};
  fs[0].id = 0x610;
  fs[0].dlc = 8;
  fs[0].data = {0x40, 0x17, 0x10, 0, 0, 0, 0, 0};
  fs[1].id = 0x12345;
  fs[1].extended = true;
  fs[1].dlc = 2;
  fs[1].data[0] = 7;
  fs[2].id = 0x200;
  fs[2].rtr = true;
  fs[2].dlc = 4;
  std::array<std::uint8_t, net::cantunnel::kMaxDatagram> dg{};
  n = net::cantunnel::encode(net::cantunnel::Header{net::cantunnel::kFlagSessionStart, 0, 0}, fs, dg);
  put("can_tunnel", "three_frames", std::span<const std::uint8_t>(dg.data(), n));
  n = net::cantunnel::encode(net::cantunnel::Header{net::cantunnel::with_bus_state(0, net::cantunnel::BusState::BusOff), 9, 0}, {}, dg);
  put("can_tunnel", "bus_off_keepalive", std::span<const std::uint8_t>(dg.data(), n));
  // RSI packets
  put_text("rsi_parser", "full", rsi::test_packets::kFull);
  put_text("rsi_parser", "minimal", rsi::test_packets::kMinimal);
  put_text("rsi_parser", "old_style", rsi::test_packets::kOldStyle);
  put_text("rsi_parser", "old_first", rsi::test_packets::kOldFirst);
  std::printf("fuzz_seeds: wrote %s/{param_record,udp_stack,can_tunnel,rsi_parser}\n", g_dir.c_str());
  return 0;
}
