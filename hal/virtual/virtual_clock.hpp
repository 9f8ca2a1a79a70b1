// Deterministic clock for tests and lockstep simulation: time moves only when advanced.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace bf::hal {

class VirtualClock {
 public:
  std::uint64_t now_ns() const { return now_ns_; }
  void advance_ns(std::uint64_t dt) { now_ns_ += dt; }
  void advance_us(std::uint64_t dt) { now_ns_ += dt * 1000u; }

 private:
  std::uint64_t now_ns_ = 0;
};
static_assert(Clock<VirtualClock>);

}  // namespace bf::hal
