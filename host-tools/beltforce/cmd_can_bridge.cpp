// `beltforce can-bridge`: a virtual CAN bus on the host joining CAN tunnel peers (the emulated
// board behind QEMU's UDP port forward) and clients (`beltforce param --can udp:...`,
// `beltforce sim sensor --can udp:...`). host-tools/lib/can_tunnel/can_bridge.hpp has the rules,
// docs/emulated-mcu.md the set-up.
#include <csignal>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "host-tools/beltforce/command.hpp"
#include "host-tools/lib/can_tunnel/can_bridge.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

bf::hal::Endpoint parse_endpoint(const std::string& s) {
  const auto colon = s.rfind(':');
  std::uint32_t ip = 0;
  if (colon == std::string::npos || !bf::hal::parse_ipv4(s.substr(0, colon), ip))
    throw std::invalid_argument("want HOST:PORT (dotted quad), got '" + s + "'");
  const unsigned long port = std::stoul(s.substr(colon + 1));
  if (port > 65535) throw std::invalid_argument("port out of range in '" + s + "'");
  return bf::hal::Endpoint{ip, static_cast<std::uint16_t>(port)};
}

void usage() {
  std::printf(
      "usage: beltforce can-bridge --listen HOST:PORT [--peer HOST:PORT ...] [--duration S] [--lose-every N]\n"
      "A virtual CAN bus of CAN tunnel members (UDP; format in docs/emulated-mcu.md): every frame one member\n"
      "sends reaches all others.\n"
      "  --listen HOST:PORT  where clients reach the bus: --can udp:HOST:PORT (PORT 0: a free one, printed)\n"
      "  --peer HOST:PORT    a fixed member greeted every 0.5 s (the emulated board's port forward)\n"
      "  --duration S        stop after S seconds (default: until SIGINT/SIGTERM)\n"
      "  --lose-every N      test: lose every Nth datagram towards the fixed peers (its sequence used)\n"
      "Prints 'can-bridge: listening on HOST:PORT' when ready and its counters when it stops.\n");
}

int run_can_bridge(const bf::cli::Args& args) {
  bf::cantunnel_host::BridgeOptions o;
  double duration_s = 0;
  bool have_listen = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--listen") {
      o.listen = parse_endpoint(next());
      have_listen = true;
    } else if (a == "--peer") o.peers.push_back(parse_endpoint(next()));
    else if (a == "--duration") duration_s = std::stod(next());
    else if (a == "--lose-every") o.lose_every = static_cast<std::uint32_t>(std::stoul(next()));
    else throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
  }
  if (!have_listen) {
    usage();
    return 2;
  }
  bf::cantunnel_host::CanBridge bridge;
  if (!bridge.open(o)) {
    std::fprintf(stderr, "can-bridge: %s\n", bridge.error().c_str());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("can-bridge: listening on %s:%u\n", bf::hal::format_ipv4(bridge.local().ipv4).c_str(), bridge.local().port);
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  while (g_stop == 0) {
    if (duration_s > 0 && std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(duration_s)) break;
    bridge.run_once(50);
  }
  const auto& s = bridge.stats();
  std::printf(
      "can-bridge: rx %llu datagrams %llu frames, tx %llu datagrams %llu frames, malformed %llu, lost %llu, stale %llu, "
      "tx errors %llu, injected losses %llu, clients joined %llu expired %llu; members: %s\n",
      static_cast<unsigned long long>(s.rx_datagrams), static_cast<unsigned long long>(s.rx_frames),
      static_cast<unsigned long long>(s.tx_datagrams), static_cast<unsigned long long>(s.tx_frames),
      static_cast<unsigned long long>(s.malformed), static_cast<unsigned long long>(s.lost),
      static_cast<unsigned long long>(s.stale), static_cast<unsigned long long>(s.tx_errors),
      static_cast<unsigned long long>(s.injected_losses), static_cast<unsigned long long>(s.clients_joined),
      static_cast<unsigned long long>(s.clients_expired), bridge.describe().c_str());
  return 0;
}

const bf::cli::Registration reg{"can-bridge", "virtual CAN bus of CAN-over-UDP tunnel peers (emulated board)", &run_can_bridge};

}  // namespace
