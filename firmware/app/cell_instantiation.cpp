// Compiles every member of app::Cell under the portable core's rules (-Werror, no exceptions, no
// RTTI) and for the Cortex-M7 target, with stand-in HAL types that satisfy the concepts. Nothing
// references this object, so it is never linked into an image.
#include "firmware/app/cell.hpp"

namespace bf::app::check {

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

static_assert(hal::CanPort<NullCan> && hal::DatagramPort<NullLink> && hal::Clock<NullClock>);
static_assert(CellLink<Cell<NullCan, NullLink, NullClock>>);

}  // namespace bf::app::check

template class bf::app::Cell<bf::app::check::NullCan, bf::app::check::NullLink, bf::app::check::NullClock>;
