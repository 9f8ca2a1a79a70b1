// `beltforce can-ping`: round trips against an echo node (boards/qemu-mps2-an500/can_echo_main.cpp
// answers a frame ID with ID+1 and the same data) over any CAN link the tools know (a SocketCAN
// interface, or a CAN tunnel udp:HOST:PORT). One frame in flight at a time, each waited for up to
// --timeout-ms; late answers (another sequence) are counted and ignored. With --board-stats it
// then asks the echo image for its tunnel counters (frame 0x7E0 -> 0x7E1, see the image).
// Exit status: 0 when at least --min-answers answers came back (default: all), 1 otherwise.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "host-tools/beltforce/command.hpp"
#include "host-tools/lib/params/udp_can_link.hpp"

namespace {

constexpr std::uint32_t kStatsRequest = 0x7E0, kStatsReply = 0x7E1;

void usage() {
  std::printf(
      "usage: beltforce can-ping --can IF [--id ID] [--count N] [--timeout-ms MS] [--interval-ms MS] [--min-answers N]\n"
      "                          [--board-stats]\n"
      "Round trips to an echo node (answers ID with ID+1, same data). IF: SocketCAN name or udp:HOST:PORT.\n"
      "  --id ID          request ID (default 0x321; 0x7E0 is the echo image's counters request)\n"
      "  --count N        requests (default 100)\n"
      "  --timeout-ms MS  wait per request (default 200)\n"
      "  --interval-ms MS pause after each round trip (default 0)\n"
      "  --min-answers N  answers needed for exit status 0 (default: N)\n"
      "  --board-stats    ask the echo image for its counters and print them\n");
}

unsigned be16(const bf::hal::CanFrame& f, int at) { return static_cast<unsigned>(f.data[at] << 8 | f.data[at + 1]); }

int run_can_ping(const bf::cli::Args& args) {
  std::string can;
  std::uint32_t id = 0x321;
  int count = 100, timeout_ms = 200, min_answers = -1, interval_ms = 0;
  bool board_stats = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--can") can = next();
    else if (a == "--id") id = static_cast<std::uint32_t>(std::stoul(next(), nullptr, 0));
    else if (a == "--count") count = std::stoi(next());
    else if (a == "--timeout-ms") timeout_ms = std::stoi(next());
    else if (a == "--min-answers") min_answers = std::stoi(next());
    else if (a == "--interval-ms") interval_ms = std::stoi(next());
    else if (a == "--board-stats") board_stats = true;
    else throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
  }
  if (can.empty() || id >= 0x7FE || id == kStatsRequest || count < 0 || timeout_ms <= 0) {
    usage();
    return 2;
  }
  if (min_answers < 0) min_answers = count;
  auto link = bf::params::host::open_can_link(can);
  std::vector<double> rtt_ms;
  int late = 0;
  using Clock = std::chrono::steady_clock;
  for (int k = 0; k < count; ++k) {
    bf::hal::CanFrame req;
    req.id = id;
    req.dlc = 8;
    const auto seq = static_cast<std::uint32_t>(k);
    for (int b = 0; b < 4; ++b) req.data[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(seq >> (24 - 8 * b));
    req.data[4] = 0xC0, req.data[5] = 0xFF, req.data[6] = 0xEE, req.data[7] = static_cast<std::uint8_t>(k);
    const auto t0 = Clock::now();
    link->send(req);
    const auto end = t0 + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      bf::hal::CanFrame r;
      if (left <= 0 || !link->receive(r, static_cast<int>(left))) break;
      if (r.id != id + 1 || r.dlc != 8) continue;
      if (!std::equal(r.data.begin(), r.data.end(), req.data.begin())) {
        ++late;
        continue;
      }
      rtt_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      break;
    }
    if (interval_ms > 0) {  // keep receiving meanwhile: a keep-alive may be due
      bf::hal::CanFrame r;
      const auto until = Clock::now() + std::chrono::milliseconds(interval_ms);
      while (Clock::now() < until) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
        if (link->receive(r, static_cast<int>(std::max<long long>(left, 1))) && r.id == id + 1) ++late;
      }
    }
  }
  const int answered = static_cast<int>(rtt_ms.size());
  std::printf("can-ping %s: sent %d answered %d lost %d late %d\n", can.c_str(), count, answered, count - answered, late);
  if (!rtt_ms.empty()) {
    std::sort(rtt_ms.begin(), rtt_ms.end());
    auto pct = [&](double p) { return rtt_ms[std::min(rtt_ms.size() - 1, static_cast<std::size_t>(p * static_cast<double>(rtt_ms.size())))]; };
    std::printf("round trip ms: min %.3f median %.3f p99 %.3f max %.3f\n", rtt_ms.front(), pct(0.5), pct(0.99), rtt_ms.back());
  }
  bool stats_ok = true;
  if (board_stats) {
    bf::hal::CanFrame q;
    q.id = kStatsRequest;
    q.dlc = 0;
    link->send(q);
    bf::hal::CanFrame r;
    stats_ok = false;
    const auto end = Clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 500));
    while (Clock::now() < end) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      if (!link->receive(r, static_cast<int>(std::max<long long>(left, 1)))) break;
      if (r.id != kStatsReply || r.dlc != 8) continue;
      std::printf("board: malformed %u lost %u stale %u echoed %u\n", be16(r, 0), be16(r, 2), be16(r, 4), be16(r, 6));
      stats_ok = true;
      break;
    }
    if (!stats_ok) std::printf("board: no counters answer\n");
  }
  return answered >= min_answers && stats_ok ? 0 : 1;
}

const bf::cli::Registration reg{"can-ping", "CAN round trips to an echo node (emulated board over the CAN tunnel)", &run_can_ping};

}  // namespace
