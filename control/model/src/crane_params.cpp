#include "craned/model/crane_params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace craned {

const char* to_string(DriveParams::Mode mode) {
  return mode == DriveParams::Mode::kVelocity ? "velocity" : "force";
}

double CraneParams::swing_frequency_radps() const {
  if (velocity_mode()) return std::sqrt(gravity_mps2 / rope_length_m);
  return std::sqrt((trolley_mass_kg + payload_mass_kg) * gravity_mps2 /
                   (rope_length_m * trolley_mass_kg));
}

double CraneParams::stopping_deceleration_mps2() const {
  const double drive_limit =
      velocity_mode() ? drive.accel_limit_mps2 : force_max_n / (trolley_mass_kg + payload_mass_kg);
  return std::min(drive_limit, gravity_mps2 * theta_max_rad);
}

double CraneParams::swing_amplitude_rad(double theta_rad, double theta_dot_radps) const {
  return std::sqrt(theta_rad * theta_rad +
                   rope_length_m / gravity_mps2 * theta_dot_radps * theta_dot_radps);
}

CraneParams read_crane_params(config::MapReader& r) {
  using config::Range;
  CraneParams p;
  p.trolley_mass_kg = r.number("trolley_mass_kg", Range::open_closed(0.0, 1e6));
  p.payload_mass_kg = r.number("payload_mass_kg", Range::open_closed(0.0, 1e6));
  p.rope_length_m = r.number("rope_length_m", Range::open_closed(0.0, 100.0));
  p.gravity_mps2 = r.number("gravity_mps2", Range::closed(9.7, 9.9));
  p.period_s = r.number("period_s", Range::closed(0.001, 1.0));
  p.theta_max_rad = r.number("theta_max_rad", Range::open_closed(0.0, 0.5));
  p.force_max_n = r.number("force_max_n", Range::open_closed(0.0, 1e7));
  p.v_max_mps = r.number("v_max_mps", Range::open_closed(0.0, 10.0));
  if (r.has("drive")) {
    auto d = r.map("drive");
    p.drive.mode = d.choice("mode", {"force", "velocity"}) == "velocity"
                       ? DriveParams::Mode::kVelocity
                       : DriveParams::Mode::kForce;
    const bool any = d.has("speed_lag_s") || d.has("accel_limit_mps2") || d.has("jerk_limit_mps3");
    if (any || p.velocity_mode()) {
      // Required together: a speed loop is described by all three or not at all.
      p.drive.speed_lag_s = d.number("speed_lag_s", Range::closed(0.001, 2.0));
      p.drive.accel_limit_mps2 = d.number("accel_limit_mps2", Range::open_closed(0.0, 20.0));
      p.drive.jerk_limit_mps3 = d.number("jerk_limit_mps3", Range::open_closed(0.0, 1e4));
      p.drive.has_speed_loop = true;
      // The controllers' model has no jerk limit: a drive that needs more
      // than a tenth of a control period to reach its acceleration limit
      // makes their plans late (docs/drivers.md: 2.4 % further and the swing
      // limit lost at a twentieth, within 1.5 % at an eighth).
      if (p.drive.jerk_limit_mps3 * p.period_s < 10.0 * p.drive.accel_limit_mps2) {
        char buf[240];
        std::snprintf(buf, sizeof buf,
                      "= %.6g: below 10 accel_limit_mps2 / period_s = %.6g m/s^3; the drive must "
                      "reach its acceleration limit within a tenth of a control period (turn its "
                      "ramp rounding off or shorten it)",
                      p.drive.jerk_limit_mps3, 10.0 * p.drive.accel_limit_mps2 / p.period_s);
        d.fail("jerk_limit_mps3", buf);
      }
      const std::string why = check_speed_loop(p);
      if (!why.empty()) d.fail("accel_limit_mps2", why);
    }
    d.finish();
  }
  if (r.has("hoist")) {
    auto h = r.map("hoist");
    p.hoist.configured = true;
    p.hoist.min_length_m = h.number("min_length_m", Range::open_closed(0.0, 100.0));
    p.hoist.max_length_m = h.number("max_length_m", Range::open_closed(0.0, 100.0));
    p.hoist.speed_max_mps = h.number("speed_max_mps", Range::open_closed(0.0, 10.0));
    p.hoist.accel_max_mps2 = h.number("accel_max_mps2", Range::open_closed(0.0, 20.0));
    char buf[200];
    if (p.hoist.max_length_m < p.hoist.min_length_m) {
      std::snprintf(buf, sizeof buf, "= %.6g m: below min_length_m = %.6g m", p.hoist.max_length_m,
                    p.hoist.min_length_m);
      h.fail("max_length_m", buf);
    }
    if (p.rope_length_m < p.hoist.min_length_m || p.rope_length_m > p.hoist.max_length_m) {
      std::snprintf(buf, sizeof buf,
                    "= [%.6g, %.6g] m does not hold crane.rope_length_m = %.6g m (the nominal "
                    "length must lie in the hoist's range)",
                    p.hoist.min_length_m, p.hoist.max_length_m, p.rope_length_m);
      h.fail("min_length_m", buf);
    }
    h.finish();
  }
  r.finish();
  return p;
}

std::string check_speed_loop(const CraneParams& p) {
  // The force the drive needs to hold the acceleration limit with the
  // payload at the swing limit (linearised eq. 3: F = M a - m g theta).
  const double needed = p.trolley_mass_kg * p.drive.accel_limit_mps2 +
                        p.payload_mass_kg * p.gravity_mps2 * p.theta_max_rad;
  if (needed <= p.force_max_n * (1.0 + 1e-12)) return "";
  char buf[240];
  std::snprintf(
      buf, sizeof buf,
      "= %.6g m/s^2 needs up to M a + m g theta_max = %.6g N of the drive, above "
      "crane.force_max_n = %.6g N (lower it to %.6g m/s^2 or raise force_max_n)",
      p.drive.accel_limit_mps2, needed, p.force_max_n,
      (p.force_max_n - p.payload_mass_kg * p.gravity_mps2 * p.theta_max_rad) / p.trolley_mass_kg);
  return buf;
}

void set_drive_mode(CraneParams& p, DriveParams::Mode mode) {
  if (mode == DriveParams::Mode::kVelocity) {
    if (!p.drive.has_speed_loop) {
      throw std::invalid_argument(
          "velocity mode needs the drive's speed loop: crane.drive.speed_lag_s, "
          "accel_limit_mps2 and jerk_limit_mps3 are not configured");
    }
    const std::string why = check_speed_loop(p);
    if (!why.empty()) throw std::invalid_argument("crane.drive.accel_limit_mps2 " + why);
  }
  p.drive.mode = mode;
}

CraneParams load_crane_params(const std::string& file) {
  auto root = config::MapReader::from_file(file);
  auto section = root.map("crane");
  return read_crane_params(section);
}

std::string fingerprint(const CraneParams& p) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "M=%.6g m=%.6g l=%.6g g=%.6g T=%.6g theta_max=%.6g F_max=%.6g v_max=%.6g",
                p.trolley_mass_kg, p.payload_mass_kg, p.rope_length_m, p.gravity_mps2, p.period_s,
                p.theta_max_rad, p.force_max_n, p.v_max_mps);
  std::string f = buf;
  if (p.velocity_mode()) {
    std::snprintf(buf, sizeof buf, " drive=velocity tau=%.6g a_max=%.6g j_max=%.6g",
                  p.drive.speed_lag_s, p.drive.accel_limit_mps2, p.drive.jerk_limit_mps3);
    f += buf;
  }
  return f;
}

}  // namespace craned
