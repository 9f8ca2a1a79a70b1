// hal::CanPort over any hal::DatagramPort, speaking the CAN tunnel format (can_tunnel.hpp). The
// same template is the emulated board's CAN (over firmware/net's UDP stack on the LAN9118) and
// the host's end (over hal::UdpLink, hal/linux/udp_can_port.hpp).
//
// Semantics, against hal/can.hpp's contract:
//   send(f)          one datagram per frame, sent at once to the peer (latency before batching: a
//                    CAN request/answer protocol gains nothing from holding frames). With no peer
//                    known yet the frame is lost, as on a bus nobody else is on: counted
//                    (tx_no_peer), Ok returned. Error when the frame is not encodable or the link
//                    refuses it (counted).
//   receive(f)       the oldest frame of the receive ring; an empty ring first drains up to
//                    kDrainBudget datagrams from the link. Never blocks.
//   set_filters(f)   applied when frames enter the ring (rejected frames counted, never queued).
//   status()         state: the bus state the bridge last reported (the flags' bus state field;
//                    ErrorActive until it reports one), as a controller reports its own; entering
//                    bus-off counts bus_off_count. A lost or silent tunnel is visible in counters()
//                    (lost, rx_datagrams), not as a bus state, so the runtime's sensor/heartbeat
//                    timeouts judge it as they would a silent bus. rx_overflows = frames lost to a
//                    full ring (the controller-FIFO overflow of a real port); error_frames =
//                    malformed datagrams received.
//   request_bus_state(s)  a client's request to the bridge to put the bus in state s (fault
//                    injection in tests): carried by this and every later datagram we send.
// Peer: with learn_peer the peer is whoever sent the latest valid datagram (the board answers
// the host bridge through QEMU's port forward, whose address it cannot know in advance); without
// it only `peer` is heard and datagrams from others are dropped (counted).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/net/can_tunnel.hpp"
#include "hal/can.hpp"
#include "hal/datagram.hpp"

namespace bf::net {

struct CanTunnelConfig {
  hal::Endpoint peer{};     // ipv4 0: none yet (learn it)
  bool learn_peer = true;
};

struct CanTunnelCounters {
  std::uint32_t rx_datagrams = 0, rx_frames = 0, rx_keepalives = 0;
  std::uint32_t malformed = 0;                                       // all kinds
  std::array<std::uint32_t, cantunnel::kMalformedKinds> malformed_by{};  // index = Malformed
  std::uint32_t wrong_peer = 0;     // from another sender (learn_peer off)
  std::uint32_t rx_too_big = 0;     // the link reported a datagram larger than kMaxDatagram
  std::uint32_t filtered = 0;       // frames rejected by the acceptance filters
  std::uint32_t ring_full = 0;      // frames lost to a full receive ring
  std::uint32_t tx_datagrams = 0, tx_no_peer = 0, tx_errors = 0;
};

template <hal::DatagramPort Link>
class CanTunnelPort {
 public:
  static constexpr std::size_t kRing = 32;        // frames; > two full datagrams
  static constexpr int kDrainBudget = 4;          // datagrams per receive() (bounded work)
  static constexpr std::size_t kMaxFilters = 8;

  CanTunnelPort(Link& link, const CanTunnelConfig& cfg) : link_(link), cfg_(cfg), peer_(cfg.peer) {}

  hal::IoResult send(const hal::CanFrame& f) { return send_datagram(std::span<const hal::CanFrame>(&f, 1)); }

  // A frame-less datagram: tells a bridge (or the board) our address before we have a frame to
  // send. The host end sends one at start and then periodically.
  hal::IoResult keepalive() { return send_datagram({}); }

  hal::IoResult receive(hal::CanFrame& f) {
    if (count_ == 0) drain();
    if (count_ == 0) return hal::IoResult::WouldBlock;
    f = ring_[head_];
    head_ = (head_ + 1) % kRing;
    --count_;
    return hal::IoResult::Ok;
  }

  hal::IoResult set_filters(std::span<const hal::CanFilter> filters) {
    if (filters.size() > kMaxFilters) return hal::IoResult::Error;
    for (std::size_t i = 0; i < filters.size(); ++i) filters_[i] = filters[i];
    n_filters_ = filters.size();
    return hal::IoResult::Ok;
  }

  hal::CanStatus status() const {
    hal::CanStatus s;
    s.state = bus_;
    s.bus_off_count = bus_off_count_;
    s.rx_overflows = c_.ring_full;
    s.error_frames = c_.malformed;
    return s;
  }

  hal::IoResult request_bus_state(cantunnel::BusState s) {
    tx_bus_state_ = s;
    return keepalive();
  }

  // Drains the link into the ring (also done by receive() when the ring is empty); a caller with
  // an idle loop may call it to keep the link's own queue short.
  void drain() {
    for (int budget = kDrainBudget; budget > 0 && kRing - count_ >= cantunnel::kMaxFrames; --budget) {
      hal::Endpoint from;
      const std::int32_t n = link_.receive(buf_, from);
      if (n == hal::kNoDatagram) return;
      if (n == hal::kEmptyDatagram) {  // no header: malformed
        ++c_.malformed;
        continue;
      }
      if (n < 0) {
        ++c_.rx_too_big;
        continue;
      }
      ingest(std::span<const std::uint8_t>(buf_.data(), static_cast<std::size_t>(n)), from);
    }
  }

  bool has_peer() const { return peer_.ipv4 != 0; }
  hal::Endpoint peer() const { return peer_; }
  const CanTunnelCounters& counters() const { return c_; }
  const cantunnel::SeqTracker& sequence() const { return seq_; }

 private:
  void ingest(std::span<const std::uint8_t> d, const hal::Endpoint& from) {
    cantunnel::Header h;
    const cantunnel::Malformed m = cantunnel::decode(d, h, frames_);
    if (m != cantunnel::Malformed::None) {
      ++c_.malformed;
      ++c_.malformed_by[static_cast<std::size_t>(m)];
      return;
    }
    if (!(from == peer_)) {
      if (!cfg_.learn_peer && peer_.ipv4 != 0) {
        ++c_.wrong_peer;
        return;
      }
      peer_ = from;
      seq_.reset();  // a new sender starts its own sequence
    }
    if (seq_.check(h) == cantunnel::SeqTracker::Verdict::Stale) return;
    ++c_.rx_datagrams;
    if (const cantunnel::BusState b = cantunnel::bus_state_of(h.flags); b != cantunnel::BusState::NotReported) {
      const hal::CanBusState now = b == cantunnel::BusState::BusOff         ? hal::CanBusState::BusOff
                                   : b == cantunnel::BusState::ErrorPassive ? hal::CanBusState::ErrorPassive
                                                                            : hal::CanBusState::ErrorActive;
      if (now == hal::CanBusState::BusOff && bus_ != hal::CanBusState::BusOff) ++bus_off_count_;
      bus_ = now;
    }
    if (h.count == 0) ++c_.rx_keepalives;
    for (std::size_t k = 0; k < h.count; ++k) {
      const hal::CanFrame& f = frames_[k];
      if (!hal::can_filter_accepts(std::span<const hal::CanFilter>(filters_.data(), n_filters_), f)) {
        ++c_.filtered;
        continue;
      }
      if (count_ == kRing) {
        ++c_.ring_full;
        continue;
      }
      ring_[(head_ + count_) % kRing] = f;
      ++count_;
      ++c_.rx_frames;
    }
  }

  hal::IoResult send_datagram(std::span<const hal::CanFrame> frames) {
    if (peer_.ipv4 == 0) {
      ++c_.tx_no_peer;
      return hal::IoResult::Ok;
    }
    cantunnel::Header h;
    h.seq = tx_seq_;
    h.flags = cantunnel::with_bus_state(tx_seq_ == 0 && !wrapped_ ? cantunnel::kFlagSessionStart : std::uint8_t{0}, tx_bus_state_);
    const std::size_t n = cantunnel::encode(h, frames, out_);
    if (n == 0) {
      ++c_.tx_errors;
      return hal::IoResult::Error;
    }
    const hal::IoResult r = link_.send_to(std::span<const std::uint8_t>(out_.data(), n), peer_);
    if (r != hal::IoResult::Ok) {
      ++c_.tx_errors;
      return r;
    }
    ++tx_seq_;
    if (tx_seq_ == 0) wrapped_ = true;
    ++c_.tx_datagrams;
    return hal::IoResult::Ok;
  }

  Link& link_;
  CanTunnelConfig cfg_;
  hal::Endpoint peer_;
  cantunnel::SeqTracker seq_;
  CanTunnelCounters c_{};
  std::array<hal::CanFilter, kMaxFilters> filters_{};
  std::size_t n_filters_ = 0;
  std::array<hal::CanFrame, kRing> ring_{};
  std::size_t head_ = 0, count_ = 0;
  std::array<hal::CanFrame, cantunnel::kMaxFrames> frames_{};
  std::array<std::uint8_t, cantunnel::kMaxDatagram> buf_{}, out_{};
  std::uint16_t tx_seq_ = 0;
  bool wrapped_ = false;
  hal::CanBusState bus_ = hal::CanBusState::ErrorActive;
  std::uint32_t bus_off_count_ = 0;
  cantunnel::BusState tx_bus_state_ = cantunnel::BusState::NotReported;
};

}  // namespace bf::net
