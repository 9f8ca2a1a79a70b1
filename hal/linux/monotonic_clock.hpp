// CLOCK_MONOTONIC in nanoseconds (never steps with NTP or date changes).
#pragma once

#include <time.h>

#include <cstdint>

#include "hal/clock.hpp"

namespace bf::hal {

class MonotonicClock {
 public:
  std::uint64_t now_ns() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
  }
};
static_assert(Clock<MonotonicClock>);

}  // namespace bf::hal
