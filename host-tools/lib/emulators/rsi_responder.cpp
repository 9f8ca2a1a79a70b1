#include "host-tools/lib/emulators/rsi_responder.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "hal/linux/udp_link.hpp"
#include "hal/virtual/virtual_datagram.hpp"

namespace bf::emu {

namespace {

// SCHED_FIFO for the calling thread; false when not permitted (then it runs as before).
bool make_realtime(int prio) {
  if (prio <= 0) return false;
  sched_param sp{};
  sp.sched_priority = prio;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

// One firmware cycle: poll the link, limit the request, reply. Returns whether a reply went out.
template <class Port>
bool serve_one(rsi::RsiLink<Port>& link, const ResponderConfig& cfg, rsi::LimiterState& lim, ResponderStats& st,
               std::uint64_t& replies) {
  const rsi::PollResult r = link.poll();
  if (r.event != rsi::LinkEvent::Packet) return false;
  const rsi::LimitResult l = rsi::limit_correction(cfg.limits, lim, cfg.request);
  if (l.flags & rsi::kTotalClipped) ++st.total_clipped;
  rsi::SenReply rep;
  rep.rkorr = l.applied;
  rep.stop = cfg.stop_after != 0 && replies + 1 == cfg.stop_after;
  if (link.reply(rep) == hal::IoResult::Ok) ++replies;
  return true;
}

}  // namespace

struct VirtualRsiResponder::Impl {
  explicit Impl(const ResponderConfig& c) : cfg(c) {
    sensor = net.bind(kSensor);
    robot = net.bind(kRobot);
    stranger = net.bind(hal::Endpoint{0xC0A80163, 40000});
    link = std::make_unique<rsi::RsiLink<hal::VirtualDatagramPort>>(*sensor, cfg.link);
  }
  ResponderConfig cfg;
  hal::VirtualDatagramNet net;
  hal::VirtualDatagramPort* sensor = nullptr;
  hal::VirtualDatagramPort* robot = nullptr;
  hal::VirtualDatagramPort* stranger = nullptr;
  std::unique_ptr<rsi::RsiLink<hal::VirtualDatagramPort>> link;
  rsi::LimiterState lim;
  ResponderStats st;
  std::uint64_t replies = 0;

  std::optional<std::string> roundtrip(hal::VirtualDatagramPort& from, std::string_view p) {
    if (from.send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), kSensor) !=
        hal::IoResult::Ok)
      return std::nullopt;
    serve_one(*link, cfg, lim, st, replies);
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint src{};
    const std::int32_t n = from.receive(buf, src);
    if (n <= 0) return std::nullopt;
    return std::string(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n));
  }
};

VirtualRsiResponder::VirtualRsiResponder(ResponderConfig cfg) {
  if (cfg.link.robot.ipv4 == 0) cfg.link.robot = hal::Endpoint{kRobot.ipv4, 0};
  impl_ = std::make_unique<Impl>(cfg);
}
VirtualRsiResponder::~VirtualRsiResponder() = default;

std::optional<std::string> VirtualRsiResponder::answer(std::string_view packet) { return impl_->roundtrip(*impl_->robot, packet); }

std::optional<std::string> VirtualRsiResponder::answer_from_stranger(std::string_view packet) {
  return impl_->roundtrip(*impl_->stranger, packet);
}

ResponderStats VirtualRsiResponder::stats() const {
  ResponderStats s = impl_->st;
  s.link = impl_->link->counters();
  return s;
}

struct UdpRsiResponder::Link {
  hal::UdpLink udp;
  std::unique_ptr<rsi::RsiLink<hal::UdpLink>> rsi;
};

UdpRsiResponder::UdpRsiResponder(ResponderConfig cfg, hal::Endpoint bind) : cfg_(std::move(cfg)), link_(std::make_unique<Link>()) {
  if (!link_->udp.open(bind)) throw std::runtime_error("rsi responder: " + link_->udp.error());
  local_ = link_->udp.local();
  fd_ = link_->udp.fd();
  link_->rsi = std::make_unique<rsi::RsiLink<hal::UdpLink>>(link_->udp, cfg_.link);
  thread_ = std::thread([this] { run(); });
}

UdpRsiResponder::~UdpRsiResponder() { stop(); }

void UdpRsiResponder::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

ResponderStats UdpRsiResponder::stats() const {
  ResponderStats s = stats_;
  s.link = link_->rsi->counters();
  return s;
}

void UdpRsiResponder::run() {
  make_realtime(cfg_.rt_priority);
  rsi::LimiterState lim;
  std::uint64_t replies = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 20) <= 0) continue;
    // Drain everything waiting: one datagram per poll() of the link.
    while (link_->rsi->poll().event != rsi::LinkEvent::Idle) {
      if (link_->rsi->reply_pending()) {
        const rsi::LimitResult l = rsi::limit_correction(cfg_.limits, lim, cfg_.request);
        if (l.flags & rsi::kTotalClipped) ++stats_.total_clipped;
        rsi::SenReply rep;
        rep.rkorr = l.applied;
        rep.stop = cfg_.stop_after != 0 && replies + 1 == cfg_.stop_after;
        if (link_->rsi->reply(rep) == hal::IoResult::Ok) ++replies;
      }
    }
  }
}

struct UdpEcho::Link {
  hal::UdpLink udp;
};

UdpEcho::UdpEcho(hal::Endpoint bind, std::size_t reply_size, int rt_priority)
    : link_(std::make_unique<Link>()), reply_size_(reply_size) {
  if (!link_->udp.open(bind)) throw std::runtime_error("udp echo: " + link_->udp.error());
  local_ = link_->udp.local();
  thread_ = std::thread([this, rt_priority] {
    make_realtime(rt_priority);
    std::vector<std::uint8_t> reply(reply_size_, static_cast<std::uint8_t>('x'));
    std::array<std::uint8_t, 2048> buf{};
    while (!stop_.load(std::memory_order_relaxed)) {
      pollfd p{link_->udp.fd(), POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      hal::Endpoint from{};
      std::int32_t n = 0;
      while ((n = link_->udp.receive(buf, from)) > 0) {
        // The request's tail (its IPOC) goes to the reply's tail: a copy, no parsing.
        const std::size_t tail = std::min<std::size_t>({static_cast<std::size_t>(n), reply.size(), 40});
        std::memcpy(reply.data() + reply.size() - tail, buf.data() + static_cast<std::size_t>(n) - tail, tail);
        if (link_->udp.send_to(reply, from) == hal::IoResult::Ok) answered_.fetch_add(1);
      }
    }
  });
}

UdpEcho::~UdpEcho() { stop(); }

void UdpEcho::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace bf::emu
