// Instruction-budget benchmark image: one full control step of the force loop, as the firmware
// runs it every RSI cycle, bracketed by marker calls that the benchcount TCG plugin
// (benchcount.c) turns into exact per-call guest instruction counts. run-bench.sh runs it
// under qemu-system-arm -M mps2-an500 and checks the budget.
//
// Groups (bench_group() closes one):
//   0  empty bracket (marker overhead, subtracted from every other group)
//   1  full control step: sensing::compensate + app::step in FORCE (supervisor, state machine,
//      speed-gain limit, FC1/FC2/PID, selection matrix, rotation into the correction frame,
//      POSCORR limits): what one RSI cycle computes between parsing and formatting
//   2  the force-loop core: sensing::compensate + control::correction_limit + control::update
//   3  control::update alone (FC1 + FC2 + PID + output clamp)
//   4  gravity compensation + belt-frame transform alone (sensing::compensate)
//   5  sensing::rot_from_pose alone (the per-cycle KUKA rotation R(A, B, C): 3 sincos + products)
//   6  fx::sincos_deg alone (random angles over +-2048 deg)
//   7  control::correction_limit alone (speed gain loop)
//   8  app::step alone (FORCE)
//   9  rsi::parse_rob of the full RSI 3 packet (firmware/rsi/rsi_test_packets.hpp kFull)
//  10  rsi::format_sen of a reply with RKorr
// Exit status 3 when the cell left FORCE during groups 1 or 8 (the counts would then be of
// another state's path).
// Gravity compensation and the belt-frame transform are sensing::compensate (eqs. 1-3, one KUKA
// rotation per cycle from the reported flange pose). The input sequence walks through the FC2 switch-on region,
// saturation and sign changes so the counts cover the expensive paths, not one easy one.
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"
#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/control/defaults.hpp"
#include "firmware/rsi/rsi_formatter.hpp"
#include "firmware/rsi/rsi_parser.hpp"
#include "firmware/rsi/rsi_test_packets.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/speed_gain.hpp"
#include "firmware/fixed/trig.hpp"
#include "firmware/sensing/gravity_compensation.hpp"

using namespace bf;
using namespace bf::fx::literals;

// Markers: distinct bodies and noipa so identical-code folding cannot merge them.
extern "C" __attribute__((noipa, used)) void bench_begin() { asm volatile("nop"); }
extern "C" __attribute__((noipa, used)) void bench_end() { asm volatile("nop\n nop"); }
extern "C" __attribute__((noipa, used)) void bench_group() { asm volatile("nop\n nop\n nop"); }

namespace {

// Gravity parameters of a typical blade gripper + blade (4.2 kg), floor-mounted robot, sensor
// turned 30 degrees in the flange, belt frame taught tilted.
sensing::GravityConfig tool_gravity() {
  sensing::GravityConfig g{};
  g.zero[0] = 1.5_q16;
  g.zero[2] = -3.25_q16;
  g.zero[5] = 0.02_q16;
  g.weight_n = 41.2_q16;
  g.cog_mm = {3.5_q16, -1.25_q16, 92_q16};
  g.sensor_abc_deg = {30_q16, 0_q16, 0_q16};
  g.belt_abc_deg = {0_q16, 90_q16, 180_q16};
  return g;
}

struct Step {
  control::FuzzyPidConfig pid = control::default_fuzzy_pid_config();
  control::SpeedGainConfig sg = control::default_speed_gain_config();
  control::FuzzyPidState st{};
  control::FuzzyPidOutput out{};  // written in place every cycle, as the cell's step does
  sensing::GravityModel grav = sensing::prepare(tool_gravity());
  q16 f_ref = 20_q16;
};

struct CellBench {
  app::CellConfig cfg = app::default_cell_config();
  app::CellModel model{};
  app::CellLoopState st{};
  app::CellInputs in{};
  int left_force = 0;
  // Contact as a spring (15 N/mm, docs/controller.md's wheel): the cell's own corrections move
  // the blade, so the loop stays closed and inside FORCE's envelope like on the machine.
  q16 depth_mm = 0.2_q16;
  q16 contact_force(q16 disturbance) const { return depth_mm * 15 + disturbance; }
  // The robot moves by RKorr in its base frame; the blade's motion along Z_T is R1^T RKorr (-Z_T
  // presses in).
  void moved(const app::CellOutputs& o) {
    depth_mm = depth_mm - sensing::rot_apply_transposed(model.belt_in_base, {o.rkorr.x, o.rkorr.y, o.rkorr.z})[2];
  }

  app::CellOutputs run(const app::Command& cmd = {}) {
    in.command = cmd;
    const app::CellOutputs o = app::step(cfg, model, st, in);
    in.command = {};
    return o;
  }
  // IDLE -> enable -> APPROACH -> contact -> FORCE, as the cell tests do it.
  void enter_force(const sensing::GravityConfig& g) {
    cfg.gravity = g;
    // A taught belt frame tilted on all three axes: the correction along Z_T lands on X, Y and Z of
    // the base (the robot's correction frame), so the limiter works on three moving axes.
    cfg.gravity.belt_abc_deg = {15_q16, 20_q16, 170_q16};
    model = app::prepare(cfg);
    app::init(cfg, st);
    in.force.health = {true, 1000, 0, false};
    in.force.belt[2] = 0_q16;
    run({app::CommandKind::Enable, 1_q16});
    run({app::CommandKind::Approach, {}});
    in.force.belt[2] = contact_force(q16::zero());
    moved(run());
  }
};

// Disturbance on the contact force for the cell groups (N): blade profile bumps and a step.
q16 cell_profile(int k) {
  if (k < 100) return q16::from_int((k % 9) - 4);
  if (k < 200) return 8_q16;
  return q16::from_int((k % 5) - 2);
}

// Gravity compensation + belt-frame transform (eqs. 1-3): contact force along the belt normal, N.
q16 belt_normal_force(const Step& s, const Wrench6& raw, const Pose6& flange) {
  return sensing::compensate(s.grav, raw, flange)[2];
}

// One full control step: correction along the belt normal, mm for this cycle.
q16 control_step(Step& s, const Wrench6& raw, const Pose6& flange) {
  const q16 f_n = belt_normal_force(s, raw, flange);
  const q16 u_lim = control::correction_limit(s.sg, fx::abs(s.f_ref - f_n));
  control::update(s.pid, s.st, s.f_ref, f_n, u_lim, s.out);
  return s.out.u;
}

std::uint32_t g_lcg = 12345u;
q16 noise(std::int32_t amplitude_raw) {  // uniform in +-amplitude_raw LSB
  g_lcg = g_lcg * 1664525u + 1013904223u;
  return q16::from_raw(static_cast<std::int32_t>((g_lcg >> 8) % static_cast<std::uint32_t>(2 * amplitude_raw + 1)) -
                       amplitude_raw);
}

// A robot pose that moves every cycle with fractional degrees on all three angles (as RIst reports
// them, e.g. -179.9832), so every sincos_deg of the per-cycle rotation takes its full path.
Pose6 moving_flange(int k) {
  return Pose6{400_q16, 0_q16, 900_q16, q16::from_int(k % 90) + noise(30000), 45_q16 + noise(200000),
               q16::from_int(170 + k % 20) + noise(30000)};
}

// Contact force profile: approach (0 N), step to 45 N (FC2 region), overshoot, settle near 20 N.
q16 profile(int k) {
  if (k < 20) return 0_q16;
  if (k < 60) return 45_q16;
  if (k < 100) return q16::from_int(20 + (k % 7) - 3);
  if (k < 140) return -5_q16;  // lost contact (sign flip)
  return 20_q16;
}

// Stack high-water mark: the stack is painted below the current frame at start, scanned at the
// end (the images run with the 8 KiB stack of linker/sections.ld, the nucleo image's size).
extern "C" std::uint32_t _estack;
extern "C" char _stack_size;  // linker symbol: its address is the value
constexpr std::uint32_t kPaint = 0xA5C3E1F7u;
std::uint32_t* stack_bottom() {
  return reinterpret_cast<std::uint32_t*>(reinterpret_cast<char*>(&_estack) - reinterpret_cast<std::uintptr_t>(&_stack_size));
}
__attribute__((noinline)) void paint_stack() {
  std::uint32_t here = 0;
  asm volatile("mov %0, sp" : "=r"(here));
  for (std::uint32_t* p = stack_bottom(); reinterpret_cast<std::uint32_t>(p) < here - 64; ++p) *p = kPaint;
}
std::uint32_t stack_used() {
  const std::uint32_t* p = stack_bottom();
  while (p < &_estack && *p == kPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<const char*>(&_estack) - reinterpret_cast<const char*>(p));
}

rsi::Ipoc make_ipoc(std::uint32_t v) {  // decimal text, as the robot sends it
  char d[10];
  std::uint8_t n = 0;
  do {
    d[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  rsi::Ipoc ip;
  for (std::uint8_t i = 0; i < n; ++i) ip.text[i] = d[n - 1 - i];
  ip.len = n;
  return ip;
}

template <typename T>
inline void opaque(T& v) {  // keeps input generation out of the measured span
  asm volatile("" : "+m"(v));
}

}  // namespace

namespace {
// Groups 1 and 11: sensing::compensate + the cell's whole app::step in FORCE, kN cycles along the
// cell profile on a moving flange.
void full_step_group(CellBench& cell, Step& s, int kN, std::int32_t& sink) {
  for (int k = 0; k < kN; ++k) {
    Wrench6 raw{};
    // raw = contact (belt frame -> sensor frame is the model's job; feed a plausible raw wrench)
    raw[2] = cell_profile(k % 300) + noise(40000);
    raw[0] = noise(20000);
    raw[1] = noise(20000);
    Pose6 flange = moving_flange(k);
    q16 spring = cell.contact_force(cell_profile(k % 300));  // the contact, computed outside the span
    opaque(raw);
    opaque(flange);
    opaque(spring);
    bench_begin();
    cell.in.force.belt = sensing::compensate(s.grav, raw, flange);
    cell.in.force.belt[2] = spring;  // the spring stands in for the contact
    cell.in.robot_pose = flange;
    const app::CellOutputs o = cell.run();
    bench_end();
    cell.moved(o);
    if (o.state != app::CellState::Force) ++cell.left_force;
    sink ^= o.rkorr.z.raw();
  }
  bench_group();
}
}  // namespace

int main() {
  paint_stack();
  constexpr int kN = 400;
  Step s;
  std::int32_t sink = 0;

  for (int k = 0; k < kN; ++k) {
    bench_begin();
    bench_end();
  }
  bench_group();

  static CellBench cell;
  cell.enter_force(tool_gravity());
  full_step_group(cell, s, kN, sink);

  for (int k = 0; k < kN; ++k) {
    Wrench6 raw{};
    raw[2] = profile(k % 200) + noise(40000);
    raw[0] = noise(20000);
    raw[1] = noise(20000);
    Pose6 flange = moving_flange(k);
    opaque(raw);
    opaque(flange);
    bench_begin();
    q16 u = control_step(s, raw, flange);
    bench_end();
    opaque(u);
    sink ^= u.raw();
  }
  bench_group();

  control::reset(s.st);
  for (int k = 0; k < kN; ++k) {
    q16 f = profile(k % 200) + noise(40000);
    q16 lim = 0.3_q16;
    opaque(f);
    opaque(lim);
    bench_begin();
    control::update(s.pid, s.st, s.f_ref, f, lim, s.out);
    q16 u = s.out.u;
    bench_end();
    opaque(u);
    sink ^= u.raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    Wrench6 raw{};
    raw[2] = profile(k % 200) + noise(40000);
    Pose6 flange = moving_flange(k);
    opaque(raw);
    opaque(flange);
    bench_begin();
    q16 f = belt_normal_force(s, raw, flange);
    bench_end();
    opaque(f);
    sink ^= f.raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    Pose6 flange = moving_flange(k);
    opaque(flange);
    bench_begin();
    Rot3 r = sensing::rot_from_pose(flange);
    bench_end();
    opaque(r);
    sink ^= r.m[1][2].raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    q16 a = q16::from_raw(static_cast<std::int32_t>(g_lcg >> 4)) + noise(200000);  // any angle, +-2048 deg
    opaque(a);
    bench_begin();
    fx::SinCos t = fx::sincos_deg(a);
    bench_end();
    opaque(t);
    sink ^= t.sin.raw() ^ t.cos.raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    q16 abs_e = fx::abs(profile(k % 200) + noise(40000) - s.f_ref);
    opaque(abs_e);
    bench_begin();
    q16 lim = control::correction_limit(s.sg, abs_e);
    bench_end();
    opaque(lim);
    sink ^= lim.raw();
  }
  bench_group();

  cell.enter_force(tool_gravity());
  for (int k = 0; k < kN; ++k) {
    cell.in.force.belt[2] = cell.contact_force(cell_profile(k % 300) + noise(40000));
    cell.in.robot_pose = moving_flange(k);
    opaque(cell.in);
    bench_begin();
    const app::CellOutputs o = cell.run();
    bench_end();
    cell.moved(o);
    if (o.state != app::CellState::Force) ++cell.left_force;
    sink ^= o.rkorr.z.raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    static rsi::RobPacket pkt;
    std::string_view in = rsi::test_packets::kFull;
    opaque(in);
    bench_begin();
    const rsi::ParseError e = rsi::parse_rob(in, pkt);
    bench_end();
    if (e != rsi::ParseError::Ok) return 4;
    sink ^= pkt.rist.x.raw();
  }
  bench_group();

  for (int k = 0; k < kN; ++k) {
    static std::array<char, rsi::kMaxReply> out;
    rsi::SenReply r{};
    r.rkorr.z = q16::from_raw(-1311) + noise(600);
    r.rkorr.x = noise(300);
    const rsi::Ipoc ipoc = make_ipoc(4208862u + static_cast<std::uint32_t>(k));
    opaque(r);
    bench_begin();
    const std::size_t n = rsi::format_sen(rsi::SenType{}, r, ipoc, out);
    bench_end();
    if (n == 0) return 5;
    sink ^= static_cast<std::int32_t>(n);
  }
  bench_group();

  // Group 11: group 1's full step with the learned feedforward on (control.pass_learning, off by
  // default), a table learnt by an earlier pass: after the reference ramp every cycle reads and
  // sends it and learns (one division per bin).
  static CellBench learning;
  learning.cfg.pass_learning.enabled = true;
  learning.enter_force(tool_gravity());
  learning.st.learn.passes = 1;
  learning.st.learn.valid_lo = 0;
  learning.st.learn.valid_hi = control::kPassBins;
  for (std::uint16_t b = 0; b < control::kPassBins; ++b) learning.st.learn.table[b] = noise(6000);
  full_step_group(learning, s, kN, sink);

  if (cell.left_force != 0 || learning.left_force != 0) {
    semihost::puts("bench: the cell left FORCE in ");
    semihost::put_dec(static_cast<std::uint64_t>(cell.left_force));
    semihost::puts(" cycles: counts are not of the FORCE path\n");
    return 3;
  }
  semihost::puts("bench: stack high-water mark ");
  semihost::put_dec(stack_used());
  semihost::puts(" of ");
  semihost::put_dec(reinterpret_cast<std::uintptr_t>(&_stack_size));
  semihost::puts(" bytes\n");
  semihost::puts("bench: control step output checksum ");
  semihost::put_hex(static_cast<std::uint32_t>(sink));
  semihost::puts("\n");
  return 0;
}
