#include "hal/virtual/virtual_datagram.hpp"

#include <algorithm>

namespace bf::hal {

std::int32_t VirtualDatagramPort::receive(std::span<std::uint8_t> buf, Endpoint& from) {
  if (net_ != nullptr) net_->deliver_due();
  if (count_ == 0) return 0;
  const Datagram& d = queue_[head_];
  head_ = (head_ + 1) % kQueue;
  --count_;
  from = d.from;
  if (d.len > buf.size()) return kDatagramError;  // dropped whole, as the contract says
  if (d.len == 0) return kEmptyDatagram;
  std::copy_n(d.bytes.begin(), d.len, buf.begin());
  return static_cast<std::int32_t>(d.len);
}

IoResult VirtualDatagramPort::send_to(std::span<const std::uint8_t> buf, const Endpoint& to) {
  if (net_ == nullptr) return IoResult::Error;
  return net_->inject(local_, buf, to);
}

std::size_t VirtualDatagramPort::pending() const {
  if (net_ != nullptr) net_->deliver_due();
  return count_;
}

void VirtualDatagramPort::deliver(const Endpoint& from, std::span<const std::uint8_t> buf) {
  if (count_ == kQueue) {
    ++overflows_;
    return;
  }
  Datagram& d = queue_[(head_ + count_) % kQueue];
  d.from = from;
  d.len = static_cast<std::uint16_t>(buf.size());
  std::copy(buf.begin(), buf.end(), d.bytes.begin());
  ++count_;
}

VirtualDatagramPort* VirtualDatagramNet::bind(const Endpoint& at) {
  if (n_ports_ == kMaxPorts) return nullptr;
  for (std::size_t i = 0; i < n_ports_; ++i)
    if (ports_[i].local_ == at) return nullptr;
  VirtualDatagramPort* p = &ports_[n_ports_++];
  p->net_ = this;
  p->local_ = at;
  return p;
}

IoResult VirtualDatagramNet::inject(const Endpoint& from, std::span<const std::uint8_t> buf, const Endpoint& to) {
  if (buf.size() > VirtualDatagramPort::kMaxPayload) return IoResult::Error;  // EMSGSIZE
  ++sent_;
  if (drop_every_ != 0 && sent_ % drop_every_ == 0) {
    ++dropped_;
    return IoResult::Ok;  // UDP: the sender never learns
  }
  std::uint64_t wait = delay_ns_;
  if (late_every_ != 0 && sent_ % late_every_ == 0) wait += late_extra_ns_;
  if (clock_ == nullptr || (wait == 0 && n_flight_ == 0)) {
    route(from, to, buf);
    return IoResult::Ok;
  }
  if (n_flight_ == kMaxInFlight) {
    ++dropped_;
    return IoResult::Ok;
  }
  std::uint64_t release = clock_->now_ns() + wait;
  if (release < last_release_ns_) release = last_release_ns_;
  last_release_ns_ = release;
  InFlight& f = flight_[(flight_head_ + n_flight_) % kMaxInFlight];
  f.release_ns = release;
  f.from = from;
  f.to = to;
  f.len = static_cast<std::uint16_t>(buf.size());
  std::copy(buf.begin(), buf.end(), f.bytes.begin());
  ++n_flight_;
  deliver_due();
  return IoResult::Ok;
}

void VirtualDatagramNet::deliver_due() {
  if (clock_ == nullptr) return;
  const std::uint64_t now = clock_->now_ns();
  while (n_flight_ != 0 && flight_[flight_head_].release_ns <= now) {
    const InFlight& f = flight_[flight_head_];
    route(f.from, f.to, std::span<const std::uint8_t>(f.bytes.data(), f.len));
    flight_head_ = (flight_head_ + 1) % kMaxInFlight;
    --n_flight_;
  }
}

void VirtualDatagramNet::route(const Endpoint& from, const Endpoint& to, std::span<const std::uint8_t> buf) {
  for (std::size_t i = 0; i < n_ports_; ++i)
    if (ports_[i].local_ == to) {
      ports_[i].deliver(from, buf);
      return;
    }
  ++unroutable_;
}

}  // namespace bf::hal
