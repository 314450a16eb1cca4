// The plant with a rope length l(t) from the hoist: the fixed rope is the
// old plant bit for bit, momentum is conserved while hoisting, the
// small-swing solution of a pendulum lengthened at constant speed (Bessel
// functions) and the adiabatic invariant of a slowly lengthened one, the
// hoist's motion within its limits, and strict parsing of crane.hoist and of
// a hoist profile.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include "craned/model/hoist.hpp"
#include "craned/model/plant.hpp"

using namespace craned;
using ::testing::HasSubstr;

namespace {

HoistParams lab_hoist() {
  HoistParams h;
  h.configured = true;
  h.min_length_m = 1.0;
  h.max_length_m = 8.0;
  h.speed_max_mps = 0.5;
  h.accel_max_mps2 = 0.5;
  return h;
}

// The plant's equations as they were before the hoist (eqs. 3-4 with a fixed
// rope), written out independently: the fixed-rope plant must give these
// numbers bit for bit.
State old_derivative(const CraneParams& p, const State& s, double f) {
  const double M = p.trolley_mass_kg, m = p.payload_mass_kg, l = p.rope_length_m,
               g = p.gravity_mps2;
  const double st = std::sin(s[kTheta]), ct = std::cos(s[kTheta]);
  const double td = s[kThetaDot];
  const double a = (m * g * st * ct + m * l * td * td * st + f) / (M + m * st * st);
  const double theta_dd = (-std::cos(s[kTheta]) * a - g * std::sin(s[kTheta])) / l;
  State d;
  d << s[kV], a, s[kThetaDot], theta_dd;
  return d;
}

State old_step(const CraneParams& p, const State& s, double f, double duration) {
  const int n = static_cast<int>(std::ceil(duration / NonlinearPlant::kMaxSubstep_s - 1e-9));
  const double h = duration / n;
  State y = s;
  for (int i = 0; i < n; ++i) {
    const State k1 = old_derivative(p, y, f);
    const State k2 = old_derivative(p, y + 0.5 * h * k1, f);
    const State k3 = old_derivative(p, y + 0.5 * h * k2, f);
    const State k4 = old_derivative(p, y + h * k3, f);
    y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return y;
}

TEST(HoistPlant, FixedRopeIsTheOldPlantBitForBit) {
  const CraneParams p;
  const NonlinearPlant plant(p);
  State a = make_state(0.1, 0.2, 0.05, -0.1), b = a, c = a;
  for (int k = 0; k < 400; ++k) {
    const double f = 8.0 * std::sin(0.3 * k);
    a = plant.step(a, f, 0.05);
    b = plant.step(b, f, 0.05, RopeMotion::fixed(p.rope_length_m));
    c = old_step(p, c, f, 0.05);
    for (int i = 0; i < kStateSize; ++i) {
      ASSERT_EQ(a[i], c[i]) << "component " << i << " at step " << k;
      ASSERT_EQ(b[i], c[i]) << "component " << i << " at step " << k;
    }
  }
  // A DrivenPlant without a hoist: the same in both drive modes.
  DrivenPlant driven(p, make_state(0.0, 0.1, 0.01, 0.0));
  State ref = driven.state();
  for (int k = 0; k < 100; ++k) {
    driven.advance(5.0, 0.05);
    ref = old_step(p, ref, 5.0, 0.05 / 50);  // advance() runs 1 ms ticks
    for (int j = 1; j < 50; ++j) ref = old_step(p, ref, 5.0, 0.05 / 50);
    ASSERT_EQ(driven.state()[kX], ref[kX]);
    ASSERT_EQ(driven.state()[kTheta], ref[kTheta]);
  }
  EXPECT_EQ(driven.rope().length_m, p.rope_length_m);
  EXPECT_EQ(driven.rope().speed_mps, 0.0);
}

TEST(HoistPlant, MomentumIsConservedWhileHoistingWithNoForce) {
  CraneParams p;
  p.hoist = lab_hoist();
  const NonlinearPlant plant(p);
  // A large swing, lowering 1 m -> 8 m and back up with the ramps in between.
  HoistMotion hoist(p.hoist, HoistProfile{{{0.5, 0.5, 8.0}, {20.0, 0.4, 1.0}, {40.0, 0.3, 4.0}}},
                    1.0);
  State s = make_state(0.0, 0.2, 0.3, -0.4);
  const double dt = 0.001;
  const double p0 = plant.momentum(s, hoist.now());
  double worst = 0.0, longest = 0.0;
  for (int k = 0; k < 60000; ++k) {
    const RopeMotion r = hoist.tick(k * dt, dt);
    s = plant.step(s, 0.0, dt, r);
    worst = std::max(worst, std::abs(plant.momentum(s, hoist.now()) - p0));
    longest = std::max(longest, hoist.now().length_m);
  }
  EXPECT_LT(worst, 1e-9 * std::abs(p0) + 1e-12);
  EXPECT_NEAR(longest, 8.0, 1e-5);  // it really hoisted the whole range
  EXPECT_NEAR(hoist.now().length_m, 4.0, 1e-5);
  // The l' terms matter: the momentum without them is far from conserved.
  EXPECT_GT(std::abs(plant.momentum(s, RopeMotion::fixed(4.0)) -
                     plant.momentum(s, RopeMotion{4.0, 0.3, 0.0})),
            0.0);
}

// Small swing of a pendulum on a fixed pivot (the trolley's mass made huge)
// lengthened at constant speed c: l theta'' + 2 c theta' + g theta = 0 has
// theta = l^(-1/2) (A J1(z) + B Y1(z)), z = 2 sqrt(g l) / |c|.
TEST(HoistPlant, LengtheningPendulumFollowsTheBesselSolution) {
  for (const double c : {0.35, -0.35}) {
    CraneParams p;
    p.trolley_mass_kg = 1e15;
    const NonlinearPlant plant(p);
    const double g = p.gravity_mps2;
    const double l0 = c > 0 ? 1.0 : 8.0;
    const double theta0 = 1e-4, theta_dot0 = 2e-4;
    auto basis = [&](double l, double& j, double& y, double& dj_dt, double& dy_dt) {
      const double z = 2.0 * std::sqrt(g * l) / std::abs(c);
      const double j1 = std::cyl_bessel_j(1.0, z), y1 = std::cyl_neumann(1.0, z);
      const double dj1 = std::cyl_bessel_j(0.0, z) - j1 / z;
      const double dy1 = std::cyl_neumann(0.0, z) - y1 / z;
      const double dz_dl = z / (2.0 * l);
      j = j1 / std::sqrt(l);
      y = y1 / std::sqrt(l);
      // d/dt = c d/dl.
      dj_dt = c * (-0.5 * j1 / (l * std::sqrt(l)) + dj1 * dz_dl / std::sqrt(l));
      dy_dt = c * (-0.5 * y1 / (l * std::sqrt(l)) + dy1 * dz_dl / std::sqrt(l));
    };
    double j, y, dj, dy;
    basis(l0, j, y, dj, dy);
    const double det = j * dy - y * dj;
    const double A = (theta0 * dy - y * theta_dot0) / det;
    const double B = (j * theta_dot0 - theta0 * dj) / det;
    State s = make_state(0.0, 0.0, theta0, theta_dot0);
    const double dt = 0.01;
    const int steps = static_cast<int>(7.0 / std::abs(c) / dt);  // the whole 1 m .. 8 m
    double worst = 0.0, amplitude = 0.0;
    for (int k = 1; k <= steps; ++k) {
      const RopeMotion r{l0 + c * (k - 1) * dt, c, 0.0};
      s = plant.step(s, 0.0, dt, r);
      basis(l0 + c * k * dt, j, y, dj, dy);
      const double exact = A * j + B * y;
      worst = std::max(worst, std::abs(s[kTheta] - exact));
      amplitude = std::max(amplitude, std::abs(exact));
    }
    EXPECT_LT(worst, 1e-3 * amplitude) << "c = " << c;
    EXPECT_GT(amplitude, 5e-5);
  }
}

// A slowly lengthened pendulum keeps E / omega: its swing amplitude goes as
// l^(-3/4). The trolley free (force mode, no force): the swing frequency is
// sqrt((M + m) g / (M l)) and the invariant gives the same power law.
TEST(HoistPlant, SlowHoistingKeepsTheAdiabaticInvariant) {
  CraneParams p;
  p.hoist = lab_hoist();
  const NonlinearPlant plant(p);
  const auto amplitude = [&](const State& s, double l) {
    const double w2 =
        (p.trolley_mass_kg + p.payload_mass_kg) * p.gravity_mps2 / (p.trolley_mass_kg * l);
    return std::sqrt(s[kTheta] * s[kTheta] + s[kThetaDot] * s[kThetaDot] / w2);
  };
  for (const auto& [from, to] : {std::pair{2.0, 8.0}, std::pair{8.0, 2.0}}) {
    State s = make_state(0.0, 0.0, 0.01, 0.0);
    const double speed = (to - from) / 300.0;  // slow: 300 s against periods of 2.6 .. 5.2 s
    const double a0 = amplitude(s, from);
    const double dt = 0.01;
    for (int k = 0; k < 30000; ++k)
      s = plant.step(s, 0.0, dt, RopeMotion{from + speed * k * dt, speed, 0.0});
    const double expected = a0 * std::pow(from / to, 0.75);
    EXPECT_NEAR(amplitude(s, to), expected, 0.01 * expected) << from << " -> " << to;
  }
}

TEST(HoistMotion, RunsTheProfileWithinTheHoistLimits) {
  const HoistParams h = lab_hoist();
  HoistMotion hoist(h, HoistProfile{{{1.0, 0.5, 8.0}, {18.0, 0.25, 3.0}}}, 1.6);
  const double dt = 0.001;
  double v_max = 0.0, a_max = 0.0, lowest = 99.0, highest = 0.0;
  double length_at_1s = 0.0;
  for (int k = 0; k < 40000; ++k) {
    const RopeMotion r = hoist.tick(k * dt, dt);
    if (k == 999) length_at_1s = hoist.now().length_m;
    v_max = std::max(v_max, std::abs(r.speed_mps));
    a_max = std::max(a_max, std::abs(r.accel_mps2));
    lowest = std::min(lowest, hoist.now().length_m);
    highest = std::max(highest, hoist.now().length_m);
  }
  EXPECT_EQ(length_at_1s, 1.6);  // holds before the first segment
  EXPECT_LE(v_max, 0.5 + 1e-12);
  EXPECT_GT(v_max, 0.5 - 1e-9);  // it reached its segment speed
  EXPECT_LE(a_max, h.accel_max_mps2 + 1e-12);
  EXPECT_LE(highest, 8.0 + 1e-6);
  EXPECT_GT(highest, 8.0 - 1e-5);
  EXPECT_GE(lowest, 1.6 - 1e-12);
  EXPECT_NEAR(hoist.now().length_m, 3.0, 1e-5);
  EXPECT_EQ(hoist.now().speed_mps, 0.0);  // stopped at the target
  hoist.reset(2.0);
  EXPECT_EQ(hoist.now().length_m, 2.0);
}

TEST(HoistMotion, DrivenPlantHoistsAlongsideTheTravelDrive) {
  CraneParams p;
  p.hoist = lab_hoist();
  DrivenPlant crane(p);
  crane.set_hoist(HoistMotion(p.hoist, HoistProfile{{{0.0, 0.5, 6.0}}}, 1.6));
  for (int k = 0; k < 400; ++k) crane.advance(0.0, 0.05);  // 20 s
  EXPECT_NEAR(crane.rope().length_m, 6.0, 1e-5);
  crane.reset(State::Zero());
  EXPECT_EQ(crane.rope().length_m, 1.6);
  crane.advance(0.0, 1.0);
  EXPECT_GT(crane.rope().length_m, 1.6);  // the profile's clock restarted
}

// Velocity mode (the acceleration-input model): the speed loop's force
// includes the rope's terms, so the trolley gets exactly the acceleration
// the drive asks for while the hoist accelerates with the payload swinging
// (without the m l'' sin(theta) term it would be off by ~6e-3 m/s^2 here).
TEST(HoistPlant, VelocityModeGivesTheDrivesAccelerationWhileHoisting) {
  CraneParams p;
  p.hoist = lab_hoist();
  p.drive.mode = DriveParams::Mode::kVelocity;
  p.drive.has_speed_loop = true;
  p.drive.speed_lag_s = 0.05;
  p.drive.accel_limit_mps2 = 0.4;
  p.drive.jerk_limit_mps3 = 100.0;
  DrivenPlant crane(p, make_state(0.0, 0.0, 0.05, 0.0));
  // Lowering with the ramps (l'' = +-0.5) inside the first seconds.
  crane.set_hoist(HoistMotion(p.hoist, HoistProfile{{{0.0, 0.5, 2.0}, {1.5, 0.5, 1.2}}}, 1.6));
  const double h = 1e-4;  // short ticks: the state moves little within one
  double worst = 0.0, longest = 0.0;
  for (int k = 0; k < 30000; ++k) {
    const double setpoint = k < 15000 ? 0.2 : -0.1;
    const double v0 = crane.state()[kV];
    crane.tick_speed(setpoint, h);
    const double realised = (crane.state()[kV] - v0) / h;
    // Within a tick the state moves a little: compare against the applied
    // acceleration with a bound far below the rope terms' 6e-3 m/s^2.
    worst = std::max(worst, std::abs(realised - crane.acceleration_mps2()));
    longest = std::max(longest, crane.rope().length_m);
  }
  EXPECT_LT(worst, 2e-4);
  EXPECT_GT(longest, 1.95);  // it hoisted
}

CraneParams parse_crane(const std::string& hoist) {
  const std::string text =
      "crane:\n"
      "  trolley_mass_kg: 20.0\n"
      "  payload_mass_kg: 5.0\n"
      "  rope_length_m: 1.6\n"
      "  gravity_mps2: 9.8\n"
      "  period_s: 0.05\n"
      "  theta_max_rad: 0.02\n"
      "  force_max_n: 10.0\n"
      "  v_max_mps: 0.3\n" +
      hoist;
  auto root = config::MapReader::from_string(text, "crane.yaml");
  auto section = root.map("crane");
  return read_crane_params(section);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(HoistConfig, CraneHoistIsOptionalAndStrict) {
  EXPECT_FALSE(parse_crane("").hoist.configured);
  const std::string good =
      "  hoist:\n    min_length_m: 1.0\n    max_length_m: 8.0\n    speed_max_mps: 0.5\n"
      "    accel_max_mps2: 0.5\n";
  const CraneParams p = parse_crane(good);
  EXPECT_TRUE(p.hoist.configured);
  EXPECT_EQ(p.hoist.max_length_m, 8.0);
  // The fingerprint of the learned model does not change with the hoist.
  EXPECT_EQ(fingerprint(p), fingerprint(parse_crane("")));
  const auto bad = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return error_of([&] { parse_crane(t); });
  };
  EXPECT_THAT(bad("max_length_m: 8.0", "max_length_m: 0.5"),
              HasSubstr("crane.hoist.max_length_m: = 0.5 m: below min_length_m = 1 m"));
  EXPECT_THAT(bad("min_length_m: 1.0", "min_length_m: 2.0"),
              HasSubstr("crane.hoist.min_length_m: = [2, 8] m does not hold crane.rope_length_m"));
  EXPECT_THAT(bad("speed_max_mps: 0.5", "speed_max_mps: -1"),
              HasSubstr("crane.hoist.speed_max_mps"));
  EXPECT_THAT(bad("accel_max_mps2: 0.5", "accel_max_mps2: .nan"),
              HasSubstr("crane.hoist.accel_max_mps2"));
  EXPECT_THAT(bad("speed_max_mps: 0.5\n", "speed_max_mps: 0.5\n    sped: 1\n"),
              HasSubstr("crane.hoist.sped: unknown key"));
  EXPECT_THAT(bad("    accel_max_mps2: 0.5\n", ""),
              HasSubstr("crane.hoist.accel_max_mps2: required key is missing"));
}

HoistProfile parse_profile(const std::string& segments, const HoistParams& h) {
  auto root = config::MapReader::from_string("world:\n  hoist:\n" + segments, "world.yaml");
  auto world = root.map("world");
  HoistProfile p = read_hoist_profile(world, "hoist", h);
  world.finish();
  return p;
}

TEST(HoistConfig, ProfileIsStrict) {
  const HoistParams h = lab_hoist();
  const HoistProfile p = parse_profile(
      "    - {from_s: 0.0, speed_mps: 0.5, target_m: 8.0}\n"
      "    - {from_s: 20.0, speed_mps: 0.2, target_m: 1.0}\n",
      h);
  ASSERT_EQ(p.segments.size(), 2u);
  EXPECT_EQ(p.segments[1].target_m, 1.0);
  EXPECT_THAT(
      error_of([&] { parse_profile("    - {from_s: 0.0, speed_mps: 0.6, target_m: 8.0}\n", h); }),
      HasSubstr("world.hoist[0].speed_mps"));
  EXPECT_THAT(
      error_of([&] { parse_profile("    - {from_s: 0.0, speed_mps: 0.5, target_m: 9.0}\n", h); }),
      HasSubstr("target_m"));
  EXPECT_THAT(error_of([&] {
                parse_profile(
                    "    - {from_s: 5.0, speed_mps: 0.5, target_m: 8.0}\n"
                    "    - {from_s: 5.0, speed_mps: 0.5, target_m: 2.0}\n",
                    h);
              }),
              HasSubstr("from_s: = 5 s: not after the previous segment's 5 s"));
  EXPECT_THAT(error_of([&] {
                parse_profile("    - {from_s: 0.0, speed_mps: 0.5, target_m: 8.0, up: 1}\n", h);
              }),
              HasSubstr("up: unknown key"));
  EXPECT_THAT(error_of([&] {
                parse_profile("    - {from_s: 0.0, speed_mps: 0.5, target_m: 8.0}\n",
                              HoistParams{});
              }),
              HasSubstr("world.hoist: a hoist profile needs the crane's hoist (crane.hoist"));
}

}  // namespace
