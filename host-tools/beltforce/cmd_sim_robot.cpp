// `beltforce sim robot`: the KUKA robot controller emulator (host-tools/lib/emulators).
//   real time (default): sends <Rob> over UDP every 4/12 ms to a sensor (beltforced, or any RSI
//     server) and reports late/missing replies, IPOC errors and reply latency percentiles;
//   --lockstep: deterministic, in-process, against the firmware's RsiLink + correction limiter
//     over hal/virtual (a self-test of the firmware path, no network).
// Exit code 0 when the run passed (no late, stale, malformed or wrong-type reply; not stopped by
// Timeout or POSCORR), 1 otherwise, 2 on usage errors.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hal/linux/udp_link.hpp"
#include "host-tools/beltforce/sim_dispatch.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "host-tools/lib/emulators/rsi_responder.hpp"

namespace {

bf::hal::Endpoint parse_endpoint(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument("expected HOST:PORT, got '" + s + "'");
  bf::hal::Endpoint e;
  if (!bf::hal::parse_ipv4(s.substr(0, colon), e.ipv4)) throw std::invalid_argument("bad IPv4 address in '" + s + "'");
  const long port = std::stol(s.substr(colon + 1));
  if (port < 0 || port > 65535) throw std::invalid_argument("bad port in '" + s + "'");
  e.port = static_cast<std::uint16_t>(port);
  return e;
}

void print_summary(const bf::emu::RobotSummary& s, double cycle_s) {
  const auto& c = s.counters;
  std::printf("cycles %llu  replies ok %llu  late (Delay) %llu  stale IPOC %llu  duplicates %llu  wrong Type %llu  malformed %llu\n",
              static_cast<unsigned long long>(c.cycles), static_cast<unsigned long long>(c.replies_ok),
              static_cast<unsigned long long>(c.late), static_cast<unsigned long long>(c.stale_ipoc),
              static_cast<unsigned long long>(c.duplicates), static_cast<unsigned long long>(c.wrong_type),
              static_cast<unsigned long long>(c.malformed));
  std::printf("foreign datagrams %llu  HOLDON repeats %llu  emulator slips %llu\n", static_cast<unsigned long long>(c.foreign),
              static_cast<unsigned long long>(c.holdon_repeats), static_cast<unsigned long long>(c.sender_slips));
  std::printf("total correction X %.4f Y %.4f Z %.4f mm  A %.4f B %.4f C %.4f deg\n", s.total_correction[0],
              s.total_correction[1], s.total_correction[2], s.total_correction[3], s.total_correction[4], s.total_correction[5]);
  if (!s.latency_ns.empty()) {
    std::printf("reply latency (us): p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f  (cycle %.0f us)\n",
                static_cast<double>(bf::emu::percentile(s.latency_ns, 0.50)) / 1e3,
                static_cast<double>(bf::emu::percentile(s.latency_ns, 0.99)) / 1e3,
                static_cast<double>(bf::emu::percentile(s.latency_ns, 0.999)) / 1e3,
                static_cast<double>(bf::emu::percentile(s.latency_ns, 1.0)) / 1e3, cycle_s * 1e6);
  }
  std::printf("stopped: %s\n%s\n", bf::emu::to_string(s.stop), s.passed() ? "PASS" : "FAIL");
}

int run_sim_robot(const bf::cli::Args& args) {
  bf::emu::RobotEmulatorConfig cfg;
  bf::emu::UdpRunOptions udp;
  udp.record_latency = true;
  udp.fifo_priority = 80;  // the robot's timing is not the host's: SCHED_FIFO when permitted (a robot for another machine)
  bool lockstep = false, loopback = false;
  double korr_z = 0.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      return args[++i];
    };
    if (a == "--help") {
      std::printf(
          "usage: beltforce sim robot [--sensor HOST:PORT] [--bind HOST:PORT] [--cycle-ms 4|12] [--cycles N]\n"
          "                           [--timeout N] [--sen-type S] [--no-holdon] [--old-rsi] [--no-rt]\n"
          "       beltforce sim robot --lockstep [--cycles N] [--korr-z MM] [...]\n"
          "       beltforce sim robot --loopback [--cycles N] [--korr-z MM] [...]\n"
          "Emulates the KUKA controller's RSI side: one <Rob> packet per IPO cycle, IPOC check, late\n"
          "replies counted (Delay) up to Timeout, RELATIVE RKorr integrated through the position-loop lag,\n"
          "POSCORR +-5 mm / +-5 deg monitored, <Stop>1</Stop> honoured. Default sensor 127.0.0.1:49152.\n"
          "--lockstep answers with the firmware's RsiLink in-process (requesting --korr-z mm per cycle);\n"
          "--loopback runs that firmware path in a thread on a 127.0.0.1 UDP port, the robot in real time.\n"
          "Runs SCHED_FIFO 80 when permitted (CAP_SYS_NICE; --no-rt: never). Prints a summary and PASS/FAIL (exit 0/1).\n");
      return 0;
    } else if (a == "--sensor") udp.sensor = parse_endpoint(next());
    else if (a == "--bind") udp.bind = parse_endpoint(next());
    else if (a == "--cycle-ms") {
      const double ms = std::stod(next());
      if (ms != 4.0 && ms != 12.0) throw std::invalid_argument("--cycle-ms must be 4 (IPO_FAST) or 12 (IPO)");
      cfg.cycle_s = ms / 1000.0;
      cfg.t_pos_s = cfg.cycle_s;
    } else if (a == "--cycles") udp.cycles = std::stoull(next());
    else if (a == "--timeout") cfg.timeout = static_cast<std::uint32_t>(std::stoul(next()));
    else if (a == "--sen-type") cfg.sen_type = next();
    else if (a == "--no-holdon") cfg.holdon = false;
    else if (a == "--old-rsi") cfg.old_rsi_greeting = true;
    else if (a == "--no-rt") udp.fifo_priority = 0;
    else if (a == "--lockstep") lockstep = true;
    else if (a == "--loopback") loopback = true;
    else if (a == "--korr-z") korr_z = std::stod(next());
    else throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
  }
  bf::emu::RobotEmulator emu(cfg);
  bf::emu::RobotSummary s;
  if (lockstep) {
    bf::emu::ResponderConfig rc;
    if (!rc.link.sen_type.set(cfg.sen_type)) throw std::invalid_argument("--sen-type: letters, digits, '_' and '-' only");
    rc.request.z = bf::fx::q16::from_double(korr_z);
    bf::emu::VirtualRsiResponder responder(rc);
    s = bf::emu::run_lockstep(emu, [&](std::string_view p) { return responder.answer(p); }, udp.cycles);
    const auto st = responder.stats();
    std::printf("firmware link: accepted %u  replies %u  greetings %u  malformed %u  POSCORR-clipped replies %llu\n",
                st.link.accepted, st.link.replies, st.link.greetings, st.link.malformed,
                static_cast<unsigned long long>(st.total_clipped));
  } else if (loopback) {
    bf::emu::ResponderConfig rc;
    if (!rc.link.sen_type.set(cfg.sen_type)) throw std::invalid_argument("--sen-type: letters, digits, '_' and '-' only");
    rc.link.robot = bf::hal::Endpoint{udp.bind.ipv4, 0};
    rc.request.z = bf::fx::q16::from_double(korr_z);
    rc.rt_priority = udp.fifo_priority;
    bf::emu::UdpRsiResponder fw(rc, bf::hal::Endpoint{0x7F000001, 0});
    udp.sensor = fw.local();
    std::printf("robot emulator -> firmware RsiLink on 127.0.0.1:%u, cycle %.0f ms, %llu cycles\n", udp.sensor.port,
                cfg.cycle_s * 1e3, static_cast<unsigned long long>(udp.cycles));
    s = bf::emu::run_udp(emu, udp);
    fw.stop();
    const auto st = fw.stats();
    std::printf("firmware link: datagrams %u  accepted %u  replies %u  wrong peer %u  malformed %u\n", st.link.datagrams,
                st.link.accepted, st.link.replies, st.link.wrong_peer, st.link.malformed);
  } else {
    std::printf("robot emulator -> %s:%u, cycle %.0f ms, %llu cycles\n", bf::hal::format_ipv4(udp.sensor.ipv4).c_str(),
                udp.sensor.port, cfg.cycle_s * 1e3, static_cast<unsigned long long>(udp.cycles));
    s = bf::emu::run_udp(emu, udp);
  }
  print_summary(s, cfg.cycle_s);
  return s.passed() ? 0 : 1;
}

const bf::cli::SimRegistration reg{"robot", "KUKA RSI robot controller emulator (UDP real time or lockstep)", &run_sim_robot};

}  // namespace
