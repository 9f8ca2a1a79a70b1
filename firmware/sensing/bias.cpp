#include "firmware/sensing/bias.hpp"

#include "firmware/fixed/fixed.hpp"

namespace bf::sensing {

TareResult BiasCapture::start(const BiasCaptureConfig& cfg, bool in_contact) {
  if (in_contact) return TareResult::RefusedInContact;
  if (active_) return TareResult::RefusedBusy;
  if (cfg.samples == 0 || cfg.samples > kMaxBiasSamples) return TareResult::InvalidConfig;
  sum_ = {};
  n_ = 0;
  target_ = cfg.samples;
  active_ = true;
  return TareResult::Started;
}

bool BiasCapture::add(const RawGages& g, GageBias& out) {
  if (!active_) return false;
  for (std::size_t j = 0; j < 6; ++j) sum_[j] += g[j];
  if (++n_ < target_) return false;
  // |sum| <= 2^16 * 2^15 = 2^31, so sum * 2^8 fits easily in int64.
  for (std::size_t j = 0; j < 6; ++j)
    out.q8[j] = static_cast<std::int32_t>(fx::detail::div_round(sum_[j] * (std::int64_t{1} << kBiasFracBits), n_));
  out.captured = true;
  active_ = false;
  return true;
}

}  // namespace bf::sensing
