// The grinding process a cell simulation runs against: the blade profile, its manufacturing
// deviation, the robot's positioning error, the contact (wheel + belt stiffness along the
// profile), the force disturbances, and Preston-type material removal. Host only, double.
// docs/cell-simulation.md gives each parameter's source or reasoning.
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "host-tools/lib/cell_sim/scenario.hpp"

namespace bf::cellsim {

struct ProfilePoint {
  double s_mm, normal_deg, stiffness_scale;
};

class BladeProfile {
 public:
  // Reads `s_mm,normal_deg,stiffness_scale` (header line, '#' comments); throws on bad lines
  // naming file and line.
  static BladeProfile load(const std::string& path);
  ProfilePoint at(double s_mm) const;  // linear interpolation, clamped to the ends
  double length_mm() const { return pts_.empty() ? 0.0 : pts_.back().s_mm; }
  const std::vector<ProfilePoint>& points() const { return pts_; }

 private:
  std::vector<ProfilePoint> pts_;
};

// A smooth seeded random function of arc length: a sum of sinusoids with wavelengths in
// [min_wl, max_wl], scaled so its peak over [0, length] is `peak`.
class SmoothRandom {
 public:
  SmoothRandom(std::uint64_t seed, double peak, double min_wl_mm, double max_wl_mm, double length_mm);
  double operator()(double s) const;

 private:
  struct Wave {
    double k, phase, amp;
  };
  std::vector<Wave> waves_;
  double scale_ = 1.0;
};

// Band-limited noise (first-order low-pass of white noise), unit-less steps of one cycle.
class ColouredNoise {
 public:
  ColouredNoise(std::uint64_t seed, double sigma, double corr_time_s, double dt_s);
  double next();

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  double a_ = 0, b_ = 0, x_ = 0;
};

class ProcessModel {
 public:
  ProcessModel(const Scenario& sc, const BladeProfile& profile);

  // Where the material surface is along the belt normal at path position s (mm, + toward the
  // robot: proud material and a robot positioned too close both make contact earlier).
  double surface_offset_mm(double s_mm) const { return deviation_(s_mm) + positioning_(s_mm); }
  // True normal contact force (N) for the robot's actual position along the normal (mm, + into
  // the belt, 0 = nominal surface touching) at path position s.
  double contact_force_n(double normal_pos_mm, double s_mm) const;
  // Contact stiffness at s: L_p times the profile's contact-width scale (N/mm), times the
  // scenario's stiffness step from its position on.
  double contact_stiffness_n_mm(double s_mm) const;
  // Force disturbance of the grinding process this cycle (grit, belt joint): added to the true force.
  double process_noise_n() { return process_.next(); }

  // Removal: Preston-type h = K * F * v_belt / v_feed, with F averaged over the contact patch.
  void add_removal_sample(double s_mm, double force_n, double dt_s);
  // What scales the removal of the next samples beyond the scenario's K and belt speed: the belt's
  // wear and actual speed, the edge's narrowed patch (1 when the realism keys are off).
  void set_removal_scale(double scale) { removal_scale_ = scale; }
  // A new pass: its removal is measured from zero (the depth removed before is not modelled).
  void clear_removal() { std::fill(impulse_.begin(), impulse_.end(), 0.0); }
  // Removal depth (mm) along the path, sampled every `step_mm`, between s0 and s1.
  std::vector<std::pair<double, double>> removal_profile(double s0, double s1, double step_mm) const;
  // Depth the reference force removes at the scenario's belt and feed speed.
  double expected_removal_mm() const;
  // The operating point removal_at_ref_mm refers to: the paper expects 0.0362 mm at 15 N; it gives
  // no belt or feed speed, so the default scenario's (20 m/s, 20 mm/s) are taken as that point.
  static constexpr double kRefForceN = 15.0, kRefBeltMS = 20.0, kRefFeedMmS = 20.0;

  const BladeProfile& profile() const { return profile_; }

 private:
  Scenario sc_;
  BladeProfile profile_;
  SmoothRandom deviation_, positioning_;
  ColouredNoise process_;
  // Force-time accumulated per 0.1 mm bin of s: removal depth of a point is k' * (sum over the
  // patch of F dt) — equivalent to Preston with the patch-averaged force.
  std::vector<double> impulse_;  // N*s per bin
  double bin_mm_ = 0.1;
  double k_preston_ = 0;         // mm per (N * m/s / (mm/s))
  double removal_scale_ = 1.0;
};

}  // namespace bf::cellsim
