// `beltforce sim sensor`: the ATI NETCANOEM emulator (host-tools/lib/emulators).
//   --can IFACE : answers on a SocketCAN interface (e.g. vcan0) in real time, as a board would, so
//                 beltforced or candump/cansend can talk to it; or on a CAN tunnel udp:HOST:PORT
//                 (the emulated board or a `beltforce can-bridge`, docs/emulated-mcu.md);
//   --virtual   : runs the firmware driver against the emulator on hal/virtual in virtual time and
//                 prints the achieved sample rate, the counted faults and the conversion error
//                 against double (a self-test of the firmware sensing path, no OS CAN needed).
// Exit code: 0 ok, 1 failure (virtual: a latched fault that the injection did not ask for, or a
// conversion error above 1.5 LSB), 2 usage error.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "firmware/sensing/ati_driver.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "host-tools/beltforce/sim_dispatch.hpp"
#include "host-tools/lib/can_tunnel/udp_can_port.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#if __has_include("hal/linux/socketcan_port.hpp")
#include "hal/linux/socketcan_port.hpp"
#define BF_HAVE_SOCKETCAN 1
#endif

namespace {

using bf::emulators::WrenchSi;

struct Options {
  std::string can;
  bool virtual_run = false;
  bf::emulators::AtiEmulatorConfig emu;
  WrenchSi load{};
  double sine_amp = 0, sine_hz = 0;
  double duration_s = 1.0;  // 0 = forever (CAN mode)
  double load_at_s = 0.5;   // virtual: the load appears then (the tare, 256 samples, happens before, in free air)
  bool load_at_given = false;  // CAN: unloaded until --load-at when it is given, loaded from the start otherwise
  double rate_hz = 1000;
  std::string inject;  // kind[:value]
  double inject_at_s = -1;
};

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

void apply_injection(const std::string& spec, bf::emulators::AtiFaultInjection& f) {
  if (spec.empty()) return;
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string val = colon == std::string::npos ? "" : spec.substr(colon + 1);
  auto count = [&]() -> std::uint32_t {
    return val.empty() || val == "forever" ? bf::emulators::AtiFaultInjection::kForever
                                           : static_cast<std::uint32_t>(std::stoul(val));
  };
  if (kind == "no-answer") f.no_answer = count();
  else if (kind == "wrong-dlc") f.wrong_dlc = count();
  else if (kind == "swap") f.swap_frames = count();
  else if (kind == "drop2") f.drop_frame2 = count();
  else if (kind == "status") f.status_bits = static_cast<std::uint16_t>(std::stoul(val, nullptr, 0));
  else if (kind == "saturate") f.saturate_gage = std::stoi(val);
  else if (kind == "stuck") f.stuck = true;
  else throw std::invalid_argument("unknown --inject kind '" + kind + "'");
}

void usage() {
  std::printf(
      "usage: beltforce sim sensor (--can IFACE | --virtual) [options]\n"
      "ATI F/T sensor behind a NETCANOEM board (manual 9610-05-1030), Mini45-like calibration.\n"
      "  --can IFACE        answer on SocketCAN (e.g. vcan0) or a CAN tunnel udp:HOST:PORT, real time\n"
      "  --virtual          firmware driver vs emulator on the in-process bus, virtual time; prints figures\n"
      "  --base ID          base ID at power-up (default 0x20; IDs base<<4 | opcode)\n"
      "  --baud-code C      bit rate 2 Mbit/s / (C+1) for the bus-time model (default 1 = 1 Mbit/s)\n"
      "  --fw MAJ.MIN       firmware version reported (default 3.8; < 3.7: no counts/unit codes)\n"
      "  --load Fx,Fy,Fz,Tx,Ty,Tz   constant wrench in N, N*m (sensor frame)\n"
      "  --load-at S        load applied from S (virtual: default 0.5 s, tare at start-up, unloaded;\n"
      "                     CAN: from the start unless given, so a board can tare in free air first)\n"
      "  --sine AMP,HZ      adds AMP*sin(2 pi HZ t) newtons on Fz\n"
      "  --noise COUNTS     gage noise, rms counts (default 1.5)\n"
      "  --no-timing        answer at once instead of modelling bus and turnaround time\n"
      "  --duration S       run time (default 1 s; 0 = until killed, CAN mode)\n"
      "  --rate HZ          driver poll rate (virtual; default 1000)\n"
      "  --inject KIND[:N]  no-answer[:N], wrong-dlc[:N], swap[:N], drop2[:N], status:MASK, saturate:GAGE, stuck\n"
      "  --inject-at S      when to inject (virtual: default half the duration; CAN: from the start)\n");
}

WrenchSi load_at(const Options& o, double t) {
  WrenchSi w = o.load;
  if (o.sine_hz > 0) w[2] += o.sine_amp * std::sin(2.0 * 3.14159265358979 * o.sine_hz * t);
  return w;
}

int run_virtual(const Options& o) {
  using namespace bf::sensing::ati;
  bf::hal::VirtualCanBus bus;
  auto* dp = bus.attach();
  auto* ep = bus.attach();
  bf::emulators::AtiSensorEmulator emu(o.emu, [&o](double t) { return t < o.load_at_s ? WrenchSi{} : load_at(o, t); });
  AtiDriverConfig dc;
  dc.base_id = o.emu.base_id;
  dc.baud_code = o.emu.baud_code;
  dc.poll_period_ns = static_cast<std::uint32_t>(1e9 / o.rate_hz);
  dc.response_timeout_ns = std::max<std::uint32_t>(2 * dc.poll_period_ns, 2'000'000);
  if (!validate(dc)) {
    std::fprintf(stderr, "sim sensor: a %.0f Hz poll does not fit %u bit/s (one sample needs up to %.3f ms)\n", o.rate_hz,
                 bit_rate_of(dc.baud_code), static_cast<double>(min_poll_period_ns(dc.baud_code)) / 1e6);
    return 2;
  }
  bf::FaultLog log;
  AtiDriver<bf::hal::VirtualCanPort> drv(*dp, dc, log);
  const std::uint64_t tick = 10'000;
  const auto end = static_cast<std::uint64_t>(o.duration_s * 1e9);
  const auto inject_at = static_cast<std::uint64_t>((o.inject_at_s >= 0 ? o.inject_at_s : o.duration_s / 2) * 1e9);
  bool tare_asked = false, injected = false;
  std::uint64_t running_since = 0;
  std::size_t n = 0, n_trusted = 0;
  double worst = 0, sum_fz = 0, sum_fz2 = 0;
  const auto& m = o.emu.slots[0].matrix;  // the driver uses slot 0, in N and N*m
  drv.start(0);
  for (std::uint64_t t = 0; t < end; t += tick) {
    if (!injected && t >= inject_at) {
      apply_injection(o.inject, emu.faults());
      injected = true;
    }
    drv.poll(t);
    emu.pump(*ep, t);
    if (drv.core().state() == AtiState::Running && running_since == 0) running_since = t;
    if (!tare_asked && drv.core().state() == AtiState::Running) tare_asked = drv.tare(false) == bf::sensing::TareResult::Started;
    AtiSample s;
    while (drv.pop(s)) {
      ++n;
      // 10 ms after the load step: a sample requested before it may arrive after it.
      if (!s.trusted || !s.tared || t < static_cast<std::uint64_t>((o.load_at_s + 0.01) * 1e9)) continue;
      ++n_trusted;
      const auto& b = drv.core().bias();
      for (int i = 0; i < 6; ++i) {
        double acc = 0;
        for (int j = 0; j < 6; ++j) acc += m[i][j] * (s.gages[j] - b.q8[j] / 256.0);
        worst = std::max(worst, std::fabs(acc / 1e6 - s.wrench[i].to_double()));
      }
      sum_fz += s.wrench[2].to_double();
      sum_fz2 += s.wrench[2].to_double() * s.wrench[2].to_double();
    }
  }
  const auto& st = drv.core().stats();
  const double run_s = static_cast<double>(end - running_since) / 1e9;
  std::printf("virtual run %.3f s at %u bit/s, poll %.0f Hz: start-up %.2f ms, %zu samples (%.1f /s), %zu trusted, tared, loaded\n",
              o.duration_s, bit_rate_of(dc.baud_code), o.rate_hz, running_since / 1e6, n, n / run_s, n_trusted);
  std::printf("requests %u  dropped %u  untrusted %u  start-ups %u  FIFO overruns %u  emulator answers %u\n", st.requests,
              st.dropped, st.untrusted, st.startups, st.fifo_overruns, emu.stats().sg_answers);
  if (n_trusted > 1) {
    const double mean = sum_fz / static_cast<double>(n_trusted);
    std::printf("Fz mean %.4f N, std %.4f N; conversion vs double: worst %.3g (N or N*m) = %.2f LSB of Q15.16\n", mean,
                std::sqrt(std::max(0.0, sum_fz2 / static_cast<double>(n_trusted) - mean * mean)), worst, worst * 65536.0);
  }
  std::printf("faults:");
  for (const auto& fi : bf::kFaultTable)
    if (log.count(fi.code) > 0) std::printf(" %u %.*s x%u;", static_cast<unsigned>(fi.code), static_cast<int>(fi.name.size()),
                                            fi.name.data(), log.count(fi.code));
  std::printf(" latched: %u\n", static_cast<unsigned>(log.latched()));
  const bool fault_expected = !o.inject.empty();
  if (worst > 1.5 / 65536.0) return 1;
  if (!fault_expected && log.latched() != bf::Fault::None) return 1;
  return 0;
}

// Answers on any CanPort in real time until the duration ends.
template <bf::hal::CanPort Port>
int serve(Port& port, const Options& o) {
  bf::emulators::AtiSensorEmulator emu(
      o.emu, [&o](double t) { return o.load_at_given && t < o.load_at_s ? WrenchSi{} : load_at(o, t); });
  apply_injection(o.inject, emu.faults());
  std::printf("ATI NETCANOEM emulator on %s: base 0x%02X (IDs 0x%03X-0x%03X), serial %s, fw %u.%u\n", o.can.c_str(),
              o.emu.base_id, o.emu.base_id << 4, (o.emu.base_id << 4) | 0xF, o.emu.serial.c_str(), o.emu.firmware.major,
              o.emu.firmware.minor);
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const auto now = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
    if (o.duration_s > 0 && now >= static_cast<std::uint64_t>(o.duration_s * 1e9)) break;
    emu.pump(port, now);
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  std::printf("requests %u  SG answers %u  ignored %u  resets %u\n", emu.stats().requests, emu.stats().sg_answers,
              emu.stats().ignored, emu.stats().resets);
  return 0;
}

int run_can(const Options& o) {
  if (bf::cantunnel_host::is_udp_spec(o.can)) {
    bf::cantunnel_host::UdpCanPort port;
    if (!port.open(o.can)) {
      std::fprintf(stderr, "sim sensor: cannot open %s: %s\n", o.can.c_str(), port.error().c_str());
      return 1;
    }
    return serve(port, o);
  }
#ifdef BF_HAVE_SOCKETCAN
  bf::hal::SocketCanPort port;
  if (!port.open(o.can)) {
    std::fprintf(stderr, "sim sensor: cannot open %s: %s\n", o.can.c_str(), port.error().c_str());
    return 1;
  }
  return serve(port, o);
#else
  (void)o;
  std::fprintf(stderr, "sim sensor: built without hal/linux SocketCAN\n");
  return 1;
#endif
}

int run_sim_sensor(const bf::cli::Args& args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--can") o.can = next();
    else if (a == "--virtual") o.virtual_run = true;
    else if (a == "--base") {
      const unsigned long b = std::stoul(next(), nullptr, 0);
      if (b > 0x7F) throw std::invalid_argument("--base must be 0x00..0x7F");
      o.emu.base_id = static_cast<std::uint8_t>(b);
    } else if (a == "--baud-code") {
      const unsigned long c = std::stoul(next(), nullptr, 0);
      if (c > 15) throw std::invalid_argument("--baud-code must be 0..15");
      o.emu.baud_code = static_cast<std::uint8_t>(c);
    } else if (a == "--fw") {
      const std::string v = next();
      const auto dot = v.find('.');
      if (dot == std::string::npos) throw std::invalid_argument("--fw wants MAJOR.MINOR");
      o.emu.firmware.major = static_cast<std::uint8_t>(std::stoul(v.substr(0, dot)));
      o.emu.firmware.minor = static_cast<std::uint8_t>(std::stoul(v.substr(dot + 1)));
    } else if (a == "--load") {
      const auto v = parse_list(next());
      if (v.size() != 6) throw std::invalid_argument("--load wants six comma-separated numbers");
      for (int k = 0; k < 6; ++k) o.load[static_cast<std::size_t>(k)] = v[static_cast<std::size_t>(k)];
    } else if (a == "--sine") {
      const auto v = parse_list(next());
      if (v.size() != 2) throw std::invalid_argument("--sine wants AMP,HZ");
      o.sine_amp = v[0];
      o.sine_hz = v[1];
    } else if (a == "--noise") o.emu.noise_rms_counts = std::stod(next());
    else if (a == "--no-timing") o.emu.model_bus_timing = false;
    else if (a == "--duration") o.duration_s = std::stod(next());
    else if (a == "--load-at") {
      o.load_at_s = std::stod(next());
      o.load_at_given = true;
    }
    else if (a == "--rate") o.rate_hz = std::stod(next());
    else if (a == "--inject") o.inject = next();
    else if (a == "--inject-at") o.inject_at_s = std::stod(next());
    else throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
  }
  if (o.virtual_run == !o.can.empty()) {
    usage();
    return 2;
  }
  if (o.virtual_run && !(o.duration_s > 0)) throw std::invalid_argument("--virtual needs --duration > 0");
  if (!(o.rate_hz > 0)) throw std::invalid_argument("--rate must be positive");
  bf::emulators::AtiFaultInjection probe;
  apply_injection(o.inject, probe);  // reject a bad spec before anything runs
  return o.virtual_run ? run_virtual(o) : run_can(o);
}

const bf::cli::SimRegistration reg{"sensor", "ATI F/T sensor (NETCANOEM board) emulator on SocketCAN or virtual CAN",
                                   &run_sim_sensor};

}  // namespace
