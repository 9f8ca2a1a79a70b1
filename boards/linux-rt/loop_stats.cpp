#include "boards/linux-rt/loop_stats.hpp"

#include <cstdio>

namespace bf::linuxrt {

namespace {
std::uint32_t to_us(std::uint64_t ns) {
  const std::uint64_t us = ns / 1000u;
  return us > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(us);
}
std::string edge(std::uint32_t us) { return us == UINT32_MAX ? "inf" : std::to_string(us); }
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

std::string LoopStats::report() const {
  char line[256];
  std::string s;
  std::snprintf(line, sizeof line,
                "loop: cycles=%u late_replies=%u (budget %u us) gaps=%u missed_cycles=%u\n"
                "loop: reply latency us: last=%u mean=%.1f max=%u p50<=%s p99<=%s; packet interval us: min=%u max=%u\n",
                t_.cycles, t_.late_replies, budget_us_, t_.gaps, t_.missed_cycles, t_.latency_last_us,
                t_.cycles ? static_cast<double>(t_.latency_sum_us) / t_.cycles : 0.0, t_.latency_max_us,
                edge(percentile_us(0.5)).c_str(), edge(percentile_us(0.99)).c_str(), t_.interval_min_us == UINT32_MAX ? 0 : t_.interval_min_us,
                t_.interval_max_us);
  s += line;
  s += "loop: latency histogram (us <= edge: count):";
  for (std::size_t b = 0; b < t_.histogram.size(); ++b) {
    if (kLatencyEdgesUs[b] == UINT32_MAX) std::snprintf(line, sizeof line, " >%u:%u", kLatencyEdgesUs[b - 1], t_.histogram[b]);
    else std::snprintf(line, sizeof line, " <%u:%u", kLatencyEdgesUs[b], t_.histogram[b]);
    s += line;
  }
  s += "\n";
  return s;
}

}  // namespace bf::linuxrt
