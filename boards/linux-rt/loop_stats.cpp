#include "boards/linux-rt/loop_stats.hpp"

#include <algorithm>
#include <cstdio>

namespace bf::linuxrt {

namespace {
std::uint32_t to_us(std::uint64_t ns) {
  const std::uint64_t us = ns / 1000u;
  return us > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(us);
}
// A bin edge as text into buf ("inf" for the open bin).
const char* edge(std::uint32_t us, char (&buf)[16]) {
  if (us == UINT32_MAX) return "inf";
  std::snprintf(buf, sizeof buf, "%u", us);
  return buf;
}
}  // namespace

void LoopStats::record_reply(std::uint64_t latency_ns) {
  const std::uint32_t us = to_us(latency_ns);
  ++t_.cycles;
  t_.latency_last_us = us;
  if (us > t_.latency_max_us) t_.latency_max_us = us;
  t_.latency_sum_us += us;
  if (us > budget_us_) ++t_.late_replies;
  std::size_t b = 0;
  while (us >= kLatencyEdgesUs[b] && b + 1 < kLatencyEdgesUs.size()) ++b;
  ++t_.histogram[b];
}

void LoopStats::record_packet(std::uint64_t t_ns) {
  if (have_last_ && t_ns >= last_packet_ns_) {
    const std::uint32_t us = to_us(t_ns - last_packet_ns_);
    if (us < t_.interval_min_us) t_.interval_min_us = us;
    if (us > t_.interval_max_us) t_.interval_max_us = us;
    if (us * 2u > cycle_us_ * 3u) {  // > 1.5 cycles
      ++t_.gaps;
      t_.missed_cycles += (us + cycle_us_ / 2u) / cycle_us_ - 1u;
    }
  }
  last_packet_ns_ = t_ns;
  have_last_ = true;
}

std::uint32_t LoopStats::percentile_us(double q) const {
  if (t_.cycles == 0) return 0;
  const double want = q * t_.cycles;
  std::uint64_t acc = 0;
  for (std::size_t b = 0; b < t_.histogram.size(); ++b) {
    acc += t_.histogram[b];
    if (static_cast<double>(acc) >= want) return kLatencyEdgesUs[b];
  }
  return UINT32_MAX;
}

std::size_t LoopStats::report(std::span<char> out) const {
  if (out.empty()) return 0;
  std::size_t n = 0;
  auto put = [&](int r) {  // snprintf's result, kept inside the buffer
    if (r > 0) n = std::min(out.size() - 1, n + static_cast<std::size_t>(r));
  };
  char p50[16], p99[16];
  put(std::snprintf(out.data() + n, out.size() - n,
                    "loop: cycles=%u late_replies=%u (budget %u us) gaps=%u missed_cycles=%u\n"
                    "loop: reply latency us: last=%u mean=%.1f max=%u p50<=%s p99<=%s; packet interval us: min=%u max=%u\n",
                    t_.cycles, t_.late_replies, budget_us_, t_.gaps, t_.missed_cycles, t_.latency_last_us,
                    t_.cycles ? static_cast<double>(t_.latency_sum_us) / t_.cycles : 0.0, t_.latency_max_us,
                    edge(percentile_us(0.5), p50), edge(percentile_us(0.99), p99),
                    t_.interval_min_us == UINT32_MAX ? 0 : t_.interval_min_us, t_.interval_max_us));
  put(std::snprintf(out.data() + n, out.size() - n, "loop: latency histogram (us <= edge: count):"));
  for (std::size_t b = 0; b < t_.histogram.size(); ++b) {
    if (kLatencyEdgesUs[b] == UINT32_MAX) put(std::snprintf(out.data() + n, out.size() - n, " >%u:%u", kLatencyEdgesUs[b - 1], t_.histogram[b]));
    else put(std::snprintf(out.data() + n, out.size() - n, " <%u:%u", kLatencyEdgesUs[b], t_.histogram[b]));
  }
  put(std::snprintf(out.data() + n, out.size() - n, "\n"));
  return n;
}

}  // namespace bf::linuxrt
