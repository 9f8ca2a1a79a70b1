// Cortex-M7 instruction counts of the sensing hot path (mps2-an500 + the benchcount TCG plugin,
// see tests/ati/run-m7-bench.sh). Groups, closed by bench_group():
//   0  empty bracket (subtracted)
//   1  ati::gages_to_wrench (bias subtraction + 6x6 block-fixed-point matrix)
//   2  WrenchLowpass: six Butterworth biquads
//   3  one SG answer through AtiDriverCore: next_tx (request) + frame 1 + frame 2 (validation,
//      status/saturation/stuck checks, conversion, FIFO) + pop
//   4  ati::prepare_calibration (start-up only: float32 decode, integer division per entry)
// Answers are built here byte by byte; no emulator runs on the target.
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_calibration.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/biquad.hpp"

using namespace bf;
using namespace bf::sensing;
using namespace bf::sensing::ati;

extern "C" __attribute__((noipa, used)) void bench_begin() { asm volatile("nop"); }
extern "C" __attribute__((noipa, used)) void bench_end() { asm volatile("nop\n nop"); }
extern "C" __attribute__((noipa, used)) void bench_group() { asm volatile("nop\n nop\n nop"); }

namespace {

template <class T>
inline void opaque(T& v) { asm volatile("" : : "r"(&v) : "memory"); }

// Mini45-like matrix as IEEE 754 bits (host-tools/lib/emulators/ati_sensor_emulator.cpp).
constexpr std::uint32_t kBits[6][6] = {
    {0x4117E1C6u, 0x42386A52u, 0x42F008B4u, 0xC5E449BCu, 0xC2CB0B44u, 0x45E18662u},
    {0xC39E50BBu, 0x461833A5u, 0x41C4FE81u, 0xC5976396u, 0x433514F7u, 0xC5976154u},
    {0x4617B94Cu, 0x433D97CFu, 0x461A927Fu, 0x43388717u, 0x4619909Du, 0x43A0CE2Bu},
    {0xC00F51CAu, 0x42B1784Au, 0xC37AEDD9u, 0xC2265A5Eu, 0x437D20E5u, 0xC2381BA6u},
    {0x43A63E7Au, 0xC029C1E8u, 0xC32D1B9Fu, 0x42AE692Du, 0xC3274A86u, 0xC2AE09E0u},
    {0x4016B05Bu, 0xC3262C9Fu, 0x403C5C70u, 0xC329127Cu, 0x40883318u, 0xC326E618u},
};

std::uint32_t g_lcg = 12345;
std::int16_t noise() {
  g_lcg = g_lcg * 1664525u + 1013904223u;
  return static_cast<std::int16_t>(static_cast<std::int32_t>(g_lcg >> 17) - 16384);
}

hal::CanFrame frame(std::uint32_t id, std::uint8_t dlc) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

// Walks the driver through its start-up with hand-built answers (firmware 3.8, slot 0, SI units).
bool start_driver(AtiDriverCore& core, std::uint64_t& t) {
  core.start(t);
  hal::CanFrame r;
  for (int i = 0; i < 64 && core.state() == AtiState::Startup; ++i, t += 100'000) {
    if (!core.next_tx(t, r)) continue;
    switch (r.id) {
      case 0x20F: { auto f = frame(0x20F, 4); f.data = {3, 8, 0, 12}; core.on_frame(f, t); break; }
      case 0x206: { auto f = frame(0x206, 1); f.data[0] = r.data[0]; core.on_frame(f, t); break; }
      case 0x202:
        for (std::uint8_t k = 0; k < 3; ++k) {
          auto f = frame(0x202u + k, 8);
          for (int h = 0; h < 2; ++h) {
            const std::uint32_t b = kBits[r.data[0]][2 * k + h];
            for (int n = 0; n < 4; ++n) f.data[static_cast<std::size_t>(4 * h + n)] = static_cast<std::uint8_t>(b >> (24 - 8 * n));
          }
          core.on_frame(f, t);
        }
        break;
      case 0x205: { auto f = frame(0x205, 8); f.data = {'F', 'T', '2', '4', '0', '1', '8', 'A'}; core.on_frame(f, t); break; }
      case 0x207: { auto f = frame(0x207, 8); f.data = {0x00, 0x0F, 0x42, 0x40, 0x00, 0x0F, 0x42, 0x40}; core.on_frame(f, t); break; }
      case 0x208: { auto f = frame(0x208, 2); f.data[0] = 2; f.data[1] = 3; core.on_frame(f, t); break; }
      default: break;
    }
  }
  return core.state() == AtiState::Running;
}

}  // namespace

int main() {
  constexpr int kN = 200;
  for (int k = 0; k < kN; ++k) {
    bench_begin();
    bench_end();
  }
  bench_group();

  RawCalibration raw;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) raw.matrix_bits[i][j] = kBits[i][j];
  Calibration cal;
  if (prepare_calibration(raw, cal) != CalibrationError::None) semihost::exit(3);
  GageBias bias;
  bias.q8 = {30720, -87040, 14080, 104960, -19200, 58880};
  std::int32_t sink = 0;
  for (int k = 0; k < kN; ++k) {
    RawGages g;
    for (auto& x : g) x = noise();
    opaque(g);
    bench_begin();
    Wrench6 w = gages_to_wrench(cal, g, bias);
    bench_end();
    opaque(w);
    sink ^= w[2].raw();
  }
  bench_group();

  WrenchLowpass lp;
  lp.coeffs = design_butterworth_lowpass(30.0, 1000.0);
  for (int k = 0; k < kN; ++k) {
    Wrench6 w;
    for (std::size_t i = 0; i < 6; ++i) w[i] = q16::from_raw(static_cast<std::int32_t>(noise()) * 4096);
    opaque(w);
    bench_begin();
    Wrench6 y = lowpass_step(lp, w);
    bench_end();
    opaque(y);
    sink ^= y[0].raw();
  }
  bench_group();

  FaultLog log;
  AtiDriverConfig cfg;
  AtiDriverCore core(cfg, log);
  std::uint64_t t = 0;
  if (!start_driver(core, t)) semihost::exit(4);
  for (int k = 0; k < kN; ++k) {
    t += 1'000'000;
    hal::CanFrame f1 = frame(0x200, 8), f2 = frame(0x201, 6), req;
    for (std::size_t b = 2; b < 8; b += 2) {
      const auto v = static_cast<std::uint16_t>(noise());
      f1.data[b] = static_cast<std::uint8_t>(v >> 8);
      f1.data[b + 1] = static_cast<std::uint8_t>(v);
    }
    for (std::size_t b = 0; b < 6; b += 2) {
      const auto v = static_cast<std::uint16_t>(noise());
      f2.data[b] = static_cast<std::uint8_t>(v >> 8);
      f2.data[b + 1] = static_cast<std::uint8_t>(v);
    }
    AtiSample s;
    opaque(f1);
    opaque(f2);
    bench_begin();
    const bool sent = core.next_tx(t, req);
    core.on_frame(f1, t);
    core.on_frame(f2, t);
    const bool got = core.pop(s);
    bench_end();
    if (!sent || !got) semihost::exit(5);
    opaque(s);
    sink ^= s.wrench[0].raw();
  }
  bench_group();

  for (int k = 0; k < 20; ++k) {
    opaque(raw);
    bench_begin();
    const CalibrationError e = prepare_calibration(raw, cal);
    bench_end();
    opaque(cal);
    sink ^= static_cast<std::int32_t>(e);
  }
  bench_group();

  opaque(sink);
  semihost::exit(0);
}
