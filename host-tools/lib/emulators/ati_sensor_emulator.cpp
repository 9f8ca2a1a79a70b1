#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"

#include <bit>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace bf::emulators {

using sensing::ati::Op;

MatrixF mini45_matrix() {
  return MatrixF{{
      {9.49262f, 46.10383f, 120.017f, -7305.217f, -101.522f, 7216.798f},
      {-316.6307f, 9740.911f, 24.62427f, -4844.448f, 181.0819f, -4844.166f},
      {9710.324f, 189.593f, 9892.624f, 184.5277f, 9828.153f, 321.6107f},
      {-2.239367f, 88.73494f, -250.9291f, -41.58825f, 253.1285f, -46.027f},
      {332.4881f, -2.65246f, -173.1079f, 87.20542f, -167.2911f, -87.01929f},
      {2.354514f, -166.1743f, 2.943142f, -169.0722f, 4.256237f, -166.8988f},
  }};
}

std::array<AtiCalibrationSlot, 16> AtiEmulatorConfig::default_slots() {
  std::array<AtiCalibrationSlot, 16> s{};
  s[0].calibrated = true;
  s[0].matrix = mini45_matrix();
  // Slot 1: the same calibration expressed in lbf and lbf-in (outputs divided by the unit size).
  s[1] = s[0];
  s[1].force_unit = 1;
  s[1].torque_unit = 1;
  for (int i = 0; i < 6; ++i)
    for (auto& m : s[1].matrix[i]) m = static_cast<float>(m / (i < 3 ? 4.4482216152605 : 0.112984829027617));
  return s;
}

namespace {

double unit_size(std::uint8_t code, bool force) {
  const auto u = force ? sensing::ati::force_unit_to_newton(code) : sensing::ati::torque_unit_to_newton_metre(code);
  if (u.den == 0) throw std::invalid_argument("emulator: unknown unit code");
  return static_cast<double>(u.num) / static_cast<double>(u.den);
}

void put_be16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}
void put_be32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}

}  // namespace

AtiSensorEmulator::AtiSensorEmulator(AtiEmulatorConfig cfg, WrenchModel model)
    : cfg_(std::move(cfg)), model_(std::move(model)), rng_(cfg_.seed) {
  if (cfg_.base_id > sensing::ati::kMaxBaseId) throw std::invalid_argument("emulator: base ID above 0x7F");
  if (cfg_.serial.size() != 8) throw std::invalid_argument("emulator: serial number must be 8 characters");
  if (!model_) throw std::invalid_argument("emulator: no wrench model");
  base_ = pending_base_ = cfg_.base_id;
  baud_ = pending_baud_ = cfg_.baud_code;
  rebuild_inverse();
}

void AtiSensorEmulator::rebuild_inverse() {
  const AtiCalibrationSlot& s = cfg_.slots[slot_];
  Eigen::Matrix<double, 6, 6> m;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) m(i, j) = s.matrix[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(m);
  inverse_ = lu.isInvertible() ? Eigen::Matrix<double, 6, 6>(lu.inverse()) : Eigen::Matrix<double, 6, 6>::Zero();
}

std::array<double, 6> AtiSensorEmulator::ideal_gages(const WrenchSi& w) const {
  const AtiCalibrationSlot& s = cfg_.slots[slot_];
  Eigen::Matrix<double, 6, 1> out;  // the board's output counts for this wrench
  for (int i = 0; i < 6; ++i) {
    const bool force = i < 3;
    const double cp = force ? s.counts_force : s.counts_torque;
    out(i) = w[static_cast<std::size_t>(i)] / unit_size(force ? s.force_unit : s.torque_unit, force) * cp;
  }
  const Eigen::Matrix<double, 6, 1> g = inverse_ * out;
  return {g(0), g(1), g(2), g(3), g(4), g(5)};
}

std::uint32_t AtiSensorEmulator::frame_bits(const hal::CanFrame& f) {
  // SOF, 11-bit ID, RTR, IDE, r0, DLC, data: then CRC-15 over those; all of it bit-stuffed.
  std::vector<int> bits;
  auto push = [&](std::uint32_t v, int n) {
    for (int i = n - 1; i >= 0; --i) bits.push_back(static_cast<int>((v >> i) & 1u));
  };
  push(0, 1);
  push(f.id & 0x7FFu, 11);
  push(f.rtr ? 1u : 0u, 1);
  push(0, 1);
  push(0, 1);
  push(f.dlc, 4);
  if (!f.rtr)
    for (int i = 0; i < f.dlc && i < 8; ++i) push(f.data[static_cast<std::size_t>(i)], 8);
  std::uint32_t crc = 0;
  for (int b : bits) {
    const std::uint32_t next = static_cast<std::uint32_t>(b) ^ ((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFFu;
    if (next) crc ^= 0x4599u;
  }
  push(crc, 15);
  std::uint32_t stuffed = 0;
  int run = 0, last = -1;
  for (int b : bits) {
    if (b == last) ++run;
    else {
      run = 1;
      last = b;
    }
    if (run == 5) {  // a complementary stuff bit, which starts a new run
      ++stuffed;
      last = 1 - b;
      run = 1;
    }
  }
  // + CRC delimiter, ACK slot, ACK delimiter, 7 EOF, 3 intermission: never stuffed.
  return static_cast<std::uint32_t>(bits.size()) + stuffed + 13u;
}

hal::CanFrame AtiSensorEmulator::frame(Op op, std::uint8_t dlc) const {
  hal::CanFrame f;
  f.id = sensing::ati::can_id(base_, op);
  f.dlc = dlc;
  return f;
}

void AtiSensorEmulator::queue(std::uint64_t now_ns, const hal::CanFrame& request, std::initializer_list<hal::CanFrame> frames) {
  if (!cfg_.model_bus_timing) {
    for (const auto& f : frames) pending_.push_back({now_ns, f});
    return;
  }
  const double ns_per_bit = 1e9 / sensing::ati::bit_rate_of(baud_);
  const auto req_end = now_ns + static_cast<std::uint64_t>(frame_bits(request) * ns_per_bit);
  std::uint64_t t = std::max(req_end + cfg_.turnaround_ns, bus_free_ns_);
  for (const auto& f : frames) {
    t += static_cast<std::uint64_t>(frame_bits(f) * ns_per_bit);
    pending_.push_back({t, f});
  }
  bus_free_ns_ = t;
}

void AtiSensorEmulator::on_frame(const hal::CanFrame& f, std::uint64_t now_ns) {
  if (f.extended || f.rtr || f.id > 0x7FFu || sensing::ati::base_of(f.id) != base_) return;
  const auto op = static_cast<Op>(sensing::ati::opcode_of(f.id));
  // The request and SG frame 1 share an ID: only a 0-byte frame there is a request.
  auto ignore = [&] { ++stats_.ignored; };
  if (faults_.no_answer > 0 && (op != Op::ReadSg || f.dlc == 0)) {
    ++stats_.requests;
    if (faults_.no_answer != AtiFaultInjection::kForever) --faults_.no_answer;
    return;
  }
  const AtiCalibrationSlot& s = cfg_.slots[slot_];
  switch (op) {
    case Op::ReadSg:
      if (f.dlc != 0) return ignore();
      ++stats_.requests;
      answer_sg(now_ns);
      return;
    case Op::MatrixRow: {
      if (f.dlc != 1 || f.data[0] > 5) return ignore();
      ++stats_.requests;
      const auto& row = s.matrix[f.data[0]];
      hal::CanFrame r[3];
      for (int k = 0; k < 3; ++k) {
        r[k] = frame(sensing::ati::matrix_frame_op(k), 8);
        put_be32(&r[k].data[0], std::bit_cast<std::uint32_t>(row[static_cast<std::size_t>(2 * k)]));
        put_be32(&r[k].data[4], std::bit_cast<std::uint32_t>(row[static_cast<std::size_t>(2 * k + 1)]));
      }
      queue(now_ns, f, {r[0], r[1], r[2]});
      return;
    }
    case Op::SerialNumber: {
      if (f.dlc != 0) return ignore();
      ++stats_.requests;
      hal::CanFrame r = frame(Op::SerialNumber, 8);
      for (std::size_t i = 0; i < 8; ++i) r.data[i] = static_cast<std::uint8_t>(cfg_.serial[i]);
      queue(now_ns, f, {r});
      return;
    }
    case Op::SetCalibration: {
      if (f.dlc != 1 || f.data[0] >= sensing::ati::kCalibrationSlots) return ignore();
      ++stats_.requests;
      slot_ = f.data[0];
      rebuild_inverse();
      have_last_ = false;
      hal::CanFrame r = frame(Op::SetCalibration, 1);
      r.data[0] = slot_;
      queue(now_ns, f, {r});
      return;
    }
    case Op::CountsPerUnit: {
      if (f.dlc != 0 || !cfg_.firmware.at_least(3, 7)) return ignore();
      ++stats_.requests;
      hal::CanFrame r = frame(Op::CountsPerUnit, 8);
      put_be32(&r.data[0], s.counts_force);
      put_be32(&r.data[4], s.counts_torque);
      queue(now_ns, f, {r});
      return;
    }
    case Op::UnitCodes: {
      if (f.dlc != 0 || !cfg_.firmware.at_least(3, 7)) return ignore();
      ++stats_.requests;
      hal::CanFrame r = frame(Op::UnitCodes, 2);
      r.data[0] = s.force_unit;
      r.data[1] = s.torque_unit;
      queue(now_ns, f, {r});
      return;
    }
    case Op::DiagnosticAdc: {
      if (f.dlc != 1 || !cfg_.firmware.at_least(3, 8)) return ignore();
      ++stats_.requests;
      hal::CanFrame r = frame(Op::DiagnosticAdc, 2);
      put_be16(&r.data[0], static_cast<std::uint16_t>(0x0800u + f.data[0]));  // a plausible mid-scale reading
      queue(now_ns, f, {r});
      return;
    }
    case Op::Reset:
      if (f.dlc != 0) return ignore();
      ++stats_.requests;
      ++stats_.resets;
      pending_.clear();  // a rebooting board finishes nothing; sends nothing
      slot_ = 0;
      rebuild_inverse();
      have_last_ = false;
      return;
    case Op::SetBaseId:
    case Op::SetBaud: {
      if (f.dlc != 1) return ignore();
      if (op == Op::SetBaseId && f.data[0] > sensing::ati::kMaxBaseId) return ignore();
      ++stats_.requests;
      (op == Op::SetBaseId ? pending_base_ : pending_baud_) = f.data[0];  // effective after power-up
      queue(now_ns, f, {frame(op, 0)});
      return;
    }
    case Op::FirmwareVersion: {
      if (f.dlc != 0) return ignore();
      ++stats_.requests;
      hal::CanFrame r = frame(Op::FirmwareVersion, 4);
      r.data[0] = cfg_.firmware.major;
      r.data[1] = cfg_.firmware.minor;
      put_be16(&r.data[2], cfg_.firmware.build);
      queue(now_ns, f, {r});
      return;
    }
    default:  // 0x1, 0x3, 0x4 occur only in answers; 0xA, 0xB are undefined
      return ignore();
  }
}

void AtiSensorEmulator::answer_sg(std::uint64_t now_ns) {
  const double t = static_cast<double>(now_ns) * 1e-9;
  std::array<std::int16_t, 6> g{};
  if (faults_.stuck && have_last_) {
    g = last_gages_;
  } else {
    const auto ideal = ideal_gages(model_(t));
    for (std::size_t j = 0; j < 6; ++j) {
      double v = ideal[j] + cfg_.gage_offset[j] + cfg_.drift_counts_per_s[j] * t;
      if (cfg_.noise_rms_counts > 0) v += cfg_.noise_rms_counts * noise_(rng_);
      v = std::round(v);
      g[j] = static_cast<std::int16_t>(std::clamp(v, -32768.0, 32767.0));
    }
  }
  if (faults_.saturate_gage >= 0 && faults_.saturate_gage < 6) g[static_cast<std::size_t>(faults_.saturate_gage)] = 32767;
  last_gages_ = g;
  have_last_ = true;

  std::uint16_t st = faults_.status_bits;
  if (!cfg_.slots[slot_].calibrated) st |= sensing::ati::status::kBadCalibration;
  if (st != 0) st |= sensing::ati::status::kAnyError;

  hal::CanFrame f1 = frame(Op::ReadSg, 8);
  put_be16(&f1.data[0], st);
  put_be16(&f1.data[2], static_cast<std::uint16_t>(g[0]));
  put_be16(&f1.data[4], static_cast<std::uint16_t>(g[2]));
  put_be16(&f1.data[6], static_cast<std::uint16_t>(g[4]));
  hal::CanFrame f2 = frame(Op::SgFrame2, 6);
  put_be16(&f2.data[0], static_cast<std::uint16_t>(g[1]));
  put_be16(&f2.data[2], static_cast<std::uint16_t>(g[3]));
  put_be16(&f2.data[4], static_cast<std::uint16_t>(g[5]));
  ++stats_.sg_answers;

  auto take = [](std::uint32_t& n) {
    if (n == 0) return false;
    if (n != AtiFaultInjection::kForever) --n;
    return true;
  };
  if (take(faults_.wrong_dlc)) f2.dlc = 5;
  const hal::CanFrame req = sensing::ati::request(base_, Op::ReadSg);
  if (take(faults_.drop_frame2)) queue(now_ns, req, {f1});
  else if (take(faults_.swap_frames)) queue(now_ns, req, {f2, f1});
  else queue(now_ns, req, {f1, f2});
}

bool AtiSensorEmulator::next_due(std::uint64_t now_ns, hal::CanFrame& out) {
  if (pending_.empty() || pending_.front().due_ns > now_ns) return false;
  out = pending_.front().frame;
  pending_.pop_front();
  return true;
}

void AtiSensorEmulator::power_cycle() {
  base_ = pending_base_;
  baud_ = pending_baud_;
  slot_ = 0;
  rebuild_inverse();
  pending_.clear();
  bus_free_ns_ = 0;
  have_last_ = false;
}

}  // namespace bf::emulators
