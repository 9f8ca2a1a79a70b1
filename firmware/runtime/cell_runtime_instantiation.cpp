// Compiles every member of runtime::CellRuntime under the portable core's rules (-Werror, no
// exceptions, no RTTI) and for the Cortex-M7 target, with stand-in HAL types that satisfy the
// concepts. Nothing references this object, so it is never linked into an image.
#include "firmware/runtime/cell_runtime.hpp"

namespace bf::runtime::check {

struct NullCan {
  hal::IoResult send(const hal::CanFrame&) { return hal::IoResult::WouldBlock; }
  hal::IoResult receive(hal::CanFrame&) { return hal::IoResult::WouldBlock; }
  hal::IoResult set_filters(std::span<const hal::CanFilter>) { return hal::IoResult::Ok; }
  hal::CanStatus status() const { return {}; }
};
struct NullLink {
  std::int32_t receive(std::span<std::uint8_t>, hal::Endpoint&) { return 0; }
  hal::IoResult send_to(std::span<const std::uint8_t>, const hal::Endpoint&) { return hal::IoResult::Ok; }
};
struct NullClock {
  std::uint64_t now_ns() const { return 0; }
};
struct NullStore {
  std::int32_t load(std::span<std::uint8_t>) { return 0; }
  hal::IoResult save(std::span<const std::uint8_t>) { return hal::IoResult::Ok; }
};
struct NullWatchdog {
  bool start(std::uint32_t) { return true; }
  void kick() {}
  bool caused_last_reset() const { return false; }
};

static_assert(hal::CanPort<NullCan> && hal::DatagramPort<NullLink> && hal::Clock<NullClock> &&
              hal::ParamStore<NullStore> && hal::Watchdog<NullWatchdog>);
using Rt = CellRuntime<NullCan, NullLink, NullClock, NullStore, NullWatchdog>;
static_assert(params::CellLink<Rt::Glue>);

}  // namespace bf::runtime::check

template class bf::runtime::CellRuntime<bf::runtime::check::NullCan, bf::runtime::check::NullLink,
                                        bf::runtime::check::NullClock, bf::runtime::check::NullStore,
                                        bf::runtime::check::NullWatchdog>;
