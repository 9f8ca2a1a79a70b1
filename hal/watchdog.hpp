// Watchdog contract: started once with a timeout, kicked every healthy control cycle.
// caused_last_reset() lets the firmware raise Fault::WatchdogReset after a watchdog reboot.
#pragma once

#include <concepts>
#include <cstdint>

namespace bf::hal {

template <class T>
concept Watchdog = requires(T& w, std::uint32_t timeout_ms) {
  { w.start(timeout_ms) } -> std::same_as<bool>;
  { w.kick() } -> std::same_as<void>;
  { w.caused_last_reset() } -> std::same_as<bool>;
};

}  // namespace bf::hal
