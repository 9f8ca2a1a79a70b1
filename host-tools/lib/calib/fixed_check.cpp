#include "host-tools/lib/calib/fixed_check.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "firmware/fixed/trig.hpp"

namespace bf::calib {

FixedCheck check_fixed_against_double(int poses, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  FixedCheck out;
  out.poses = poses;
  GravityParams p;
  for (int i = 0; i < poses; ++i) {
    // New parameters every 10 poses: covers many tools as well as many orientations.
    if (i % 10 == 0) {
      p.weight_n = u(5, 200);
      p.cog_mm = {u(-150, 150), u(-150, 150), u(-150, 150)};
      p.f0 = {u(-5, 5), u(-5, 5), u(-5, 5)};
      p.m0 = {u(-0.3, 0.3), u(-0.3, 0.3), u(-0.3, 0.3)};
      p.tilt_x_deg = (i % 20 == 0) ? u(-5, 5) : 180.0 - u(0, 5);
      p.tilt_y_deg = u(-5, 5);
      p.sensor_abc_deg = {u(-180, 180), u(-10, 10), u(-10, 10)};
      p.belt_abc_deg = {u(-180, 180), u(-90, 90), u(-180, 180)};
    }
    const Eigen::Vector3d abc(u(-180, 180), u(-89, 89), u(-180, 180));
    // The pose the firmware sees is RIst's Q15.16; the simulated sensor uses that same pose so the
    // comparison measures arithmetic, not pose quantisation.
    const Pose6 pose{q16::zero(), q16::zero(), q16::zero(), q16::from_double(abc[0]), q16::from_double(abc[1]),
                     q16::from_double(abc[2])};
    const Eigen::Vector3d abc_q(pose.a.to_double(), pose.b.to_double(), pose.c.to_double());
    // Parameters as the firmware holds them (Q15.16) define the truth for the same reason.
    const sensing::GravityConfig cfg = to_config(p);
    GravityParams pq = p;
    for (int k = 0; k < 3; ++k) {
      const auto j = static_cast<std::size_t>(k);
      pq.f0[k] = cfg.zero[j].to_double();
      pq.m0[k] = cfg.zero[j + 3].to_double();
      pq.cog_mm[k] = cfg.cog_mm[j].to_double();
      pq.sensor_abc_deg[k] = cfg.sensor_abc_deg[j].to_double();
      pq.belt_abc_deg[k] = cfg.belt_abc_deg[j].to_double();
    }
    pq.weight_n = cfg.weight_n.to_double();
    pq.tilt_x_deg = cfg.base_tilt_x_deg.to_double();
    pq.tilt_y_deg = cfg.base_tilt_y_deg.to_double();

    Vector6d contact_belt;
    contact_belt << u(-60, 60), u(-60, 60), u(-60, 60), u(-3, 3), u(-3, 3), u(-3, 3);
    const Eigen::Matrix3d to_sensor = (rot_kuka(pq.belt_abc_deg).transpose() * sensor_rotation(pq, abc_q)).transpose();
    Vector6d raw = predict_raw(pq, abc_q);
    raw.head<3>() += to_sensor * contact_belt.head<3>();
    raw.tail<3>() += to_sensor * contact_belt.tail<3>();

    Wrench6 raw_q;
    for (int k = 0; k < 6; ++k) raw_q[static_cast<std::size_t>(k)] = q16::from_double(raw[k]);
    Vector6d raw_back;
    for (int k = 0; k < 6; ++k) raw_back[k] = raw_q[static_cast<std::size_t>(k)].to_double();

    const Wrench6 fixed = sensing::compensate(sensing::prepare(cfg), raw_q, pose);
    const Vector6d ref = compensate_belt(pq, raw_back, abc_q);
    for (int k = 0; k < 6; ++k) {
      const double e = std::fabs(fixed[static_cast<std::size_t>(k)].to_double() - ref[k]);
      const double c = std::fabs(fixed[static_cast<std::size_t>(k)].to_double() - contact_belt[k]);
      if (k < 3) {
        out.max_force_err_n = std::max(out.max_force_err_n, e);
        out.max_contact_err_n = std::max(out.max_contact_err_n, c);
      } else {
        out.max_torque_err_nm = std::max(out.max_torque_err_nm, e);
      }
    }
  }
  return out;
}

double trig_max_error_exhaustive() {
  double worst = 0;
  for (std::int32_t raw = 0; raw < (360 << 16); ++raw) {
    const fx::SinCos sc = fx::sincos_deg(q16::from_raw(raw));
    const double x = raw / 65536.0 * M_PI / 180.0;
    worst = std::max(worst, std::fabs(sc.sin.to_double() - std::sin(x)));
    worst = std::max(worst, std::fabs(sc.cos.to_double() - std::cos(x)));
  }
  return worst;
}

}  // namespace bf::calib
