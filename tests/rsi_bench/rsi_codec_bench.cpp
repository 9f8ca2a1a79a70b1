// ns per packet of the RSI codec on the host: parse a full <Rob>, format a <Sen>, and one whole
// link cycle (receive from a memory port, parse, limit, format, send).
#include <benchmark/benchmark.h>

#include <array>
#include <cstring>

#include "firmware/rsi/correction_limiter.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/rsi/rsi_test_packets.hpp"

namespace {

using namespace bf;
using namespace bf::rsi;

void BM_ParseFullRob(benchmark::State& st) {
  RobPacket p;
  for (auto _ : st) {
    benchmark::DoNotOptimize(parse_rob(test_packets::kFull, p));
    benchmark::ClobberMemory();
  }
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations()) * static_cast<std::int64_t>(test_packets::kFull.size()));
}
BENCHMARK(BM_ParseFullRob);

void BM_ParseMinimalRob(benchmark::State& st) {
  RobPacket p;
  for (auto _ : st) benchmark::DoNotOptimize(parse_rob(test_packets::kMinimal, p));
}
BENCHMARK(BM_ParseMinimalRob);

void BM_FormatSen(benchmark::State& st) {
  std::array<char, kMaxReply> out{};
  SenReply r;
  r.rkorr = Pose6{fx::q16::ratio(-1234, 10000), fx::q16::zero(), fx::q16::ratio(25, 1000), fx::q16::zero(), fx::q16::zero(), fx::q16::zero()};
  Ipoc ipoc;
  std::memcpy(ipoc.text.data(), "4208862", 7);
  ipoc.len = 7;
  for (auto _ : st) benchmark::DoNotOptimize(format_sen(SenType{}, r, ipoc, std::span<char>(out)));
}
BENCHMARK(BM_FormatSen);

struct MemPort {
  std::string_view in;
  std::array<std::uint8_t, 600> out{};
  std::size_t out_len = 0;
  std::int32_t receive(std::span<std::uint8_t> b, hal::Endpoint& from) {
    std::memcpy(b.data(), in.data(), in.size());
    from = hal::Endpoint{0x7F000001, 40000};
    return static_cast<std::int32_t>(in.size());
  }
  hal::IoResult send_to(std::span<const std::uint8_t> b, const hal::Endpoint&) {
    std::memcpy(out.data(), b.data(), b.size());
    out_len = b.size();
    return hal::IoResult::Ok;
  }
};

void BM_LinkCycle(benchmark::State& st) {
  MemPort port{test_packets::kFull};
  LinkConfig c;
  c.robot = hal::Endpoint{0x7F000001, 0};
  RsiLink<MemPort> link(port, c);
  LimiterState ls;
  const LimiterConfig lc{};
  const Pose6 req{fx::q16::zero(), fx::q16::zero(), fx::q16::ratio(1, 10000), fx::q16::zero(), fx::q16::zero(), fx::q16::zero()};
  for (auto _ : st) {
    link.poll();
    SenReply r;
    r.rkorr = limit_correction(lc, ls, req).applied;
    if (ls.total_units[2] >= 40000) ls = LimiterState{};
    benchmark::DoNotOptimize(link.reply(r));
  }
}
BENCHMARK(BM_LinkCycle);

}  // namespace

BENCHMARK_MAIN();
