#include "hal/virtual/virtual_can.hpp"

namespace bf::hal {

IoResult VirtualCanPort::send(const CanFrame& f) {
  if (bus_ == nullptr || f.dlc > 8) return IoResult::Error;
  if (status_.state == CanBusState::BusOff) return IoResult::Error;
  bus_->broadcast(this, f);
  return IoResult::Ok;
}

IoResult VirtualCanPort::receive(CanFrame& f) {
  if (count_ == 0) return IoResult::WouldBlock;
  f = queue_[head_];
  head_ = (head_ + 1) % kQueue;
  --count_;
  return IoResult::Ok;
}

IoResult VirtualCanPort::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxFilters) return IoResult::Error;
  n_filters_ = 0;
  for (const auto& f : filters) filters_[n_filters_++] = f;
  return IoResult::Ok;
}

void VirtualCanPort::force_bus_off(bool off) {
  status_.state = off ? CanBusState::BusOff : CanBusState::ErrorActive;
  status_.tx_errors = off ? 256 : 0;
  if (off) ++status_.bus_off_count;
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
  if (tap_ != nullptr) tap_(tap_ctx_, out);
  for (std::size_t i = 0; i < n_nodes_; ++i)
    if (&nodes_[i] != from) nodes_[i].deliver(out);
}

}  // namespace bf::hal
