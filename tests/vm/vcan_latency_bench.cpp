// vcan_latency_bench: CAN frame-in -> processed latency on a real SocketCAN interface.
//   vcan_latency_bench [--frames N] [--period-us P] [IFNAME]
// A sender thread plays the ATI NETCANOEM board: every P us (default 250 = a 4 kHz sample rate,
// about what 1 Mbit/s carries) it writes SG frame 1 and frame 2 of one sample on a raw socket,
// noting CLOCK_MONOTONIC just before frame 2's write(). The measured path is the daemon's:
// epoll_wait wakes on the SocketCanPort fd, receive() through the kernel filter, the ATI frames
// are parsed and the gages reordered; the clock is read again when the sample is complete.
// Prints min/p50/p99/p99.9/max in microseconds. Inside the TCG VM this is an emulated figure, a
// regression check, not a real-time claim. Exit 1 when samples are lost or out of order.
#include <linux/can.h>
#include <net/if.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "firmware/sensing/ati_protocol.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_port.hpp"

namespace ati = bf::sensing::ati;

int main(int argc, char** argv) {
  std::string ifname = "vcan0";
  int frames = 20000, period_us = 250;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (a == "--period-us" && i + 1 < argc) period_us = std::atoi(argv[++i]);
    else if (a == "-h" || a == "--help") {
      std::puts("usage: vcan_latency_bench [--frames N] [--period-us P] [IFNAME]");
      return 0;
    } else ifname = a;
  }
  if (frames <= 0 || frames > 1'000'000 || period_us <= 0) {
    std::fprintf(stderr, "vcan_latency_bench: bad --frames or --period-us\n");
    return 2;
  }
  bf::hal::SocketCanPort port;
  if (!port.open(ifname)) {
    std::fprintf(stderr, "vcan_latency_bench: %s\n", port.error().c_str());
    return 1;
  }
  const bf::hal::CanFilter board = ati::base_filter(ati::kDefaultBaseId);
  if (port.set_filters(std::span<const bf::hal::CanFilter>(&board, 1)) != bf::hal::IoResult::Ok) {
    std::fprintf(stderr, "vcan_latency_bench: filters refused\n");
    return 1;
  }

  const int tx = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
  if (tx < 0 || bind(tx, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    std::perror("vcan_latency_bench: sender socket");
    return 1;
  }
  const int ep = epoll_create1(EPOLL_CLOEXEC);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.fd = port.fd();
  epoll_ctl(ep, EPOLL_CTL_ADD, port.fd(), &ev);

  std::vector<std::uint64_t> t_sent(static_cast<std::size_t>(frames), 0);
  std::vector<double> lat;
  lat.reserve(static_cast<std::size_t>(frames));
  std::atomic<bool> done{false};
  const bf::hal::MonotonicClock clock;

  std::thread sender([&] {
    timespec next{};
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (int i = 0; i < frames; ++i) {
      next.tv_nsec += period_us * 1000L;
      while (next.tv_nsec >= 1'000'000'000L) { next.tv_nsec -= 1'000'000'000L; ++next.tv_sec; }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
      const auto seq = static_cast<std::uint16_t>(i);
      can_frame f1{}, f2{};
      f1.can_id = ati::can_id(ati::kDefaultBaseId, ati::Op::ReadSg);
      f1.can_dlc = 8;  // status 0, sg0 = seq, sg2, sg4
      f1.data[2] = static_cast<std::uint8_t>(seq >> 8);
      f1.data[3] = static_cast<std::uint8_t>(seq);
      f2.can_id = ati::can_id(ati::kDefaultBaseId, ati::Op::SgFrame2);
      f2.can_dlc = 6;  // sg1 = seq
      f2.data[0] = static_cast<std::uint8_t>(seq >> 8);
      f2.data[1] = static_cast<std::uint8_t>(seq);
      if (write(tx, &f1, sizeof f1) != sizeof f1) continue;
      t_sent[static_cast<std::size_t>(i)] = clock.now_ns();
      if (write(tx, &f2, sizeof f2) != sizeof f2) t_sent[static_cast<std::size_t>(i)] = 0;
    }
    done = true;
  });

  int complete = 0, bad = 0;
  bool have1 = false;
  ati::SgFrame1 s1{};
  int expect = 0;
  while (complete + bad < frames) {
    epoll_event got{};
    const int n = epoll_wait(ep, &got, 1, 1000);
    if (n == 0 && done) break;  // sender finished and nothing more arrives: frames lost
    bf::hal::CanFrame f;
    while (port.receive(f) == bf::hal::IoResult::Ok) {
      if (ati::check_frame(f, ati::can_id(ati::kDefaultBaseId, ati::Op::ReadSg), 8) == ati::Check::Ok) {
        s1 = ati::parse_sg1(f);
        have1 = true;
      } else if (have1 && ati::check_frame(f, ati::can_id(ati::kDefaultBaseId, ati::Op::SgFrame2), 6) == ati::Check::Ok) {
        const ati::Gages g = ati::reorder(s1, ati::parse_sg2(f));
        const std::uint64_t now = clock.now_ns();
        have1 = false;
        const int seq = static_cast<std::uint16_t>(g[0]);
        if (seq != (expect & 0xFFFF) || g[1] != g[0]) {
          ++bad;
        } else {
          const std::uint64_t t0 = t_sent[static_cast<std::size_t>(expect)];
          if (t0 != 0 && now >= t0) lat.push_back(static_cast<double>(now - t0) / 1000.0);
          ++complete;
        }
        ++expect;
      } else {
        ++bad;
      }
    }
  }
  sender.join();
  std::sort(lat.begin(), lat.end());
  auto pct = [&](double p) { return lat.empty() ? 0.0 : lat[std::min(lat.size() - 1, static_cast<std::size_t>(p * static_cast<double>(lat.size())))]; };
  utsname u{};
  uname(&u);
  std::printf("vcan_latency_bench on %s %s (%s), %d samples every %d us\n", u.release, u.version, ifname.c_str(), frames, period_us);
  std::printf("frame-in -> processed (epoll wake + receive + ATI SG decode), us: n=%zu min=%.1f p50=%.1f p99=%.1f p99.9=%.1f max=%.1f\n",
              lat.size(), pct(0), pct(0.5), pct(0.99), pct(0.999), lat.empty() ? 0.0 : lat.back());
  std::printf("lost or out-of-order samples: %d, socket drops: %u\n", frames - complete, port.status().rx_overflows);
  close(tx);
  close(ep);
  return complete == frames ? 0 : 1;
}
