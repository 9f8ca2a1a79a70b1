#include "hal/virtual/virtual_can.hpp"

namespace bf::hal {

IoResult VirtualCanPort::send(const CanFrame& f) {
  if (bus_ == nullptr || f.dlc > 8) return IoResult::Error;
  if (status_.state == CanBusState::BusOff) return IoResult::Error;
  bus_->broadcast(this, f);
  return IoResult::Ok;
}

IoResult VirtualCanPort::receive(CanFrame& f) {
  if (bus_ != nullptr) bus_->deliver_due();
  if (count_ == 0) return IoResult::WouldBlock;
  f = queue_[head_];
  head_ = (head_ + 1) % kQueue;
  --count_;
  return IoResult::Ok;
}

std::size_t VirtualCanPort::pending() const {
  if (bus_ != nullptr) bus_->deliver_due();
  return count_;
}

IoResult VirtualCanPort::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxFilters) return IoResult::Error;
  n_filters_ = 0;
  for (const auto& f : filters) filters_[n_filters_++] = f;
  return IoResult::Ok;
}

void VirtualCanPort::force_bus_off(bool off) {
  if (off && status_.state != CanBusState::BusOff) ++status_.bus_off_count;
  status_.state = off ? CanBusState::BusOff : CanBusState::ErrorActive;
  status_.tx_errors = off ? 256 : 0;
  if (!off) status_.rx_errors = 0;
}

void VirtualCanPort::inject_error_counters(std::uint16_t tec, std::uint16_t rec) {
  ++status_.error_frames;
  status_.tx_errors = tec;
  status_.rx_errors = rec;
  const std::uint16_t worst = tec > rec ? tec : rec;
  CanBusState s = CanBusState::ErrorActive;
  if (tec >= 256) s = CanBusState::BusOff;  // only TEC drives bus-off
  else if (worst >= 128) s = CanBusState::ErrorPassive;
  else if (worst >= 96) s = CanBusState::ErrorWarning;
  if (s == CanBusState::BusOff && status_.state != CanBusState::BusOff) ++status_.bus_off_count;
  status_.state = s;
}

void VirtualCanPort::deliver(const CanFrame& f) {
  if (status_.state == CanBusState::BusOff) return;
  if (!can_filter_accepts(std::span<const CanFilter>(filters_.data(), n_filters_), f)) return;
  if (count_ == kQueue) {
    ++status_.rx_overflows;
    return;
  }
  queue_[(head_ + count_) % kQueue] = f;
  ++count_;
}

VirtualCanPort* VirtualCanBus::attach() {
  if (n_nodes_ == kMaxNodes) return nullptr;
  VirtualCanPort* p = &nodes_[n_nodes_++];
  p->bus_ = this;
  return p;
}

void VirtualCanBus::broadcast(const VirtualCanPort* from, const CanFrame& f) {
  ++sent_;
  if (drop_every_ != 0 && sent_ % drop_every_ == 0) {
    ++dropped_;
    return;
  }
  CanFrame out = f;
  if (corrupt_every_ != 0 && sent_ % corrupt_every_ == 0 && out.dlc > 0) out.data[0] ^= 0x01;
  std::uint64_t wait = delay_ns_;
  if (late_every_ != 0 && sent_ % late_every_ == 0) wait += late_extra_ns_;
  if (clock_ == nullptr || (wait == 0 && n_flight_ == 0)) {
    fan_out(from, out);
    return;
  }
  if (n_flight_ == kMaxInFlight) {
    ++dropped_;
    return;
  }
  std::uint64_t release = clock_->now_ns() + wait;
  if (release < last_release_ns_) release = last_release_ns_;  // keep bus order
  last_release_ns_ = release;
  flight_[(flight_head_ + n_flight_) % kMaxInFlight] = InFlight{release, from, out};
  ++n_flight_;
  deliver_due();
}

void VirtualCanBus::deliver_due() {
  if (clock_ == nullptr) return;
  const std::uint64_t now = clock_->now_ns();
  while (n_flight_ != 0 && flight_[flight_head_].release_ns <= now) {
    const InFlight due = flight_[flight_head_];
    flight_head_ = (flight_head_ + 1) % kMaxInFlight;
    --n_flight_;
    fan_out(due.from, due.frame);
  }
}

void VirtualCanBus::fan_out(const VirtualCanPort* from, const CanFrame& f) {
  if (tap_ != nullptr) tap_(tap_ctx_, f);
  for (std::size_t i = 0; i < n_nodes_; ++i)
    if (&nodes_[i] != from) nodes_[i].deliver(f);
}

}  // namespace bf::hal
