#include "craned/controllers/factory.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "craned/controllers/braking_mpc.hpp"
#include "craned/controllers/fast_positioning_mpc.hpp"
#include "craned/controllers/paper_braking_mpc.hpp"
#include "craned/controllers/positioning_mpc.hpp"
#include "craned/controllers/uniform_acceleration.hpp"

namespace craned {
namespace {
using config::MapReader;
using config::Range;

/// [0, hi): a margin that must stay below the limit it tightens.
Range below(double hi) {
  return {0.0, hi, false, true};
}

std::string fmt_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

int read_int(MapReader& r, const char* key, int lo, int hi) {
  return static_cast<int>(r.integer(key, lo, hi));
}

BrakingMpcConfig read_braking(MapReader r, const CraneParams& crane) {
  BrakingMpcConfig c;
  c.block_lengths.clear();  // absent: derived from the crane
  if (r.has("block_lengths")) {
    const std::vector<double> blocks =
        r.numbers("block_lengths", Range::closed(1.0, 1000.0), 1, 200);
    int horizon = 0;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if (blocks[i] != std::floor(blocks[i])) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "element %zu must be a whole number of periods, got %g", i,
                      blocks[i]);
        r.fail("block_lengths", buf);
      }
      c.block_lengths.push_back(static_cast<int>(blocks[i]));
      horizon += c.block_lengths.back();
    }
    if (horizon < 2 || horizon > 2000) {
      r.fail("block_lengths", "the horizon (their sum) must be in [2, 2000] periods, got " +
                                  std::to_string(horizon));
    }
  }
  c.swing_margin_rad = r.number("swing_margin_rad", below(crane.theta_max_rad));
  c.swing_penalty_per_rad = r.number("swing_penalty_per_rad", Range::positive());
  c.reach_weight_per_m = r.number("reach_weight_per_m", Range::positive());
  c.energy_weight_per_j = r.number("energy_weight_per_j", Range::non_negative());
  c.input_weight_per_n2 = r.number("input_weight_per_n2", Range::positive());
  c.rest_velocity_mps = r.number("rest_velocity_mps", Range::positive());
  c.rest_swing_rad = r.number("rest_swing_rad", Range::positive());
  c.speed_bound = r.choice_or("speed_bound", "vmax", {"vmax", "initial"}) == "initial"
                      ? BrakingMpcConfig::SpeedBound::kInitial
                      : BrakingMpcConfig::SpeedBound::kVmax;
  c.ramp_speed_tolerance_mps = r.number_or("ramp_speed_tolerance_mps", c.ramp_speed_tolerance_mps,
                                           Range::open_closed(0.0, 1.0));
  c.ramp_time_margin_s =
      r.number_or("ramp_time_margin_s", c.ramp_time_margin_s, Range::closed(0.0, 10.0));
  c.speed_penalty_per_mps =
      r.number_or("speed_penalty_per_mps", c.speed_penalty_per_mps, Range::positive());
  // The horizon must suit the crane (BrakingMpc's own check, run here so
  // that craned --check-config refuses it).
  const std::vector<int> blocks = BrakingMpc::block_lengths(crane, c);
  int horizon = 0;
  for (int b : blocks) horizon += b;
  const auto refuse = [&r](const std::string& why) {
    if (r.has("block_lengths")) r.fail("block_lengths", why);
    throw config::ConfigError(
        r.path(), 0,
        r.source() + ": " + r.path() +
            ": the horizon derived for this crane (no block_lengths): " + why);
  };
  if (horizon > 2000) {
    refuse(std::to_string(horizon) + " periods, above 2000; raise crane.period_s");
  }
  try {
    BrakingMpc probe(crane, c);
  } catch (const std::invalid_argument& e) {
    refuse(e.what());
  }
  r.finish();
  return c;
}

void check_moves(MapReader& r, int horizon, int moves) {
  if (moves > horizon) {
    r.fail("control_moves", "must be <= horizon_steps (" + std::to_string(horizon) + "), got " +
                                std::to_string(moves));
  }
}

PaperBrakingMpcConfig read_paper(MapReader r) {
  PaperBrakingMpcConfig c;
  c.lambda_per_s = r.number("lambda_per_s", Range::open_closed(0.0, 100.0));
  c.horizon_steps = read_int(r, "horizon_steps", 1, 1000);
  c.control_moves = read_int(r, "control_moves", 1, 1000);
  check_moves(r, c.horizon_steps, c.control_moves);
  c.weight_theta = r.number("weight_theta", Range::non_negative());
  c.weight_velocity = r.number("weight_velocity", Range::non_negative());
  c.weight_theta_dot = r.number("weight_theta_dot", Range::non_negative());
  c.input_weight_per_n2 = r.number("input_weight_per_n2", Range::positive());
  c.rest_velocity_mps = r.number("rest_velocity_mps", Range::positive());
  c.rest_swing_rad = r.number("rest_swing_rad", Range::positive());
  r.finish();
  return c;
}

PositioningMpcConfig read_positioning(MapReader r, const CraneParams& crane) {
  PositioningMpcConfig c;
  c.c0 = r.number("c0", below(1.0));
  c.beta_per_s2 = r.number("beta_per_s2", Range::non_negative());
  c.horizon_steps = read_int(r, "horizon_steps", 1, 1000);
  c.control_moves = read_int(r, "control_moves", 1, 1000);
  check_moves(r, c.horizon_steps, c.control_moves);
  c.weight_position_per_m2 = r.number("weight_position_per_m2", Range::positive());
  c.weight_velocity = r.number("weight_velocity", Range::non_negative());
  c.weight_theta = r.number("weight_theta", Range::non_negative());
  c.weight_theta_dot = r.number("weight_theta_dot", Range::non_negative());
  c.input_weight_per_n2 = r.number("input_weight_per_n2", Range::positive());
  c.swing_margin_rad = r.number("swing_margin_rad", below(crane.theta_max_rad));
  c.swing_penalty_per_rad = r.number("swing_penalty_per_rad", Range::positive());
  c.velocity_penalty_per_mps = r.number("velocity_penalty_per_mps", Range::positive());
  c.arrive_tolerance_m = r.number("arrive_tolerance_m", Range::positive());
  c.rest_velocity_mps = r.number("rest_velocity_mps", Range::positive());
  c.rest_swing_rad = r.number("rest_swing_rad", Range::positive());
  r.finish();
  return c;
}

FastPositioningConfig read_fast(MapReader r, const CraneParams& crane) {
  FastPositioningConfig c;
  c.horizon_swing_periods = r.number("horizon_swing_periods", Range::closed(1.0, 10.0));
  c.control_moves = read_int(r, "control_moves", 2, 200);
  c.fine_moves = read_int(r, "fine_moves", 1, 200);
  if (c.fine_moves > c.control_moves) {
    r.fail("fine_moves", "must be <= control_moves (" + std::to_string(c.control_moves) +
                             "), got " + std::to_string(c.fine_moves));
  }
  c.swing_margin_rad = r.number("swing_margin_rad", below(crane.theta_max_rad));
  c.swing_penalty_per_rad = r.number("swing_penalty_per_rad", Range::positive());
  c.position_penalty_per_m = r.number("position_penalty_per_m", Range::positive());
  c.progress_weight_per_m = r.number("progress_weight_per_m", Range::positive());
  c.input_weight_per_fmax2 = r.number("input_weight_per_fmax2", Range::positive());
  c.arrive_tolerance_m = r.number("arrive_tolerance_m", Range::positive());
  c.rest_velocity_mps = r.number("rest_velocity_mps", Range::positive());
  c.rest_swing_rad = r.number("rest_swing_rad", Range::positive());
  c.hold_time_s = r.number("hold_time_s", Range::open_closed(0.0, 100.0));
  // The horizon follows the crane's swing period; refuse one the QP cannot
  // hold (memory, solve time) or that cannot stop the crane from v_max
  // within the swing limit (the controller's own check, run here so that
  // craned --check-config refuses it).
  const std::vector<int> blocks = FastPositioningMpc::block_lengths(crane, c);
  int horizon = 0;
  for (int b : blocks) horizon += b;
  if (horizon > 600) {
    r.fail("horizon_swing_periods",
           "gives a horizon of " + std::to_string(horizon) +
               " periods for this crane (swing period " +
               fmt_number(2.0 * 3.14159265358979 / crane.swing_frequency_radps()) +
               " s, T = " + fmt_number(crane.period_s) +
               " s); at most 600 periods: lower it or raise crane.period_s");
  }
  try {
    FastPositioningMpc probe(crane, c);
  } catch (const std::invalid_argument& e) {
    r.fail("horizon_swing_periods", e.what());
  }
  r.finish();
  return c;
}

UniformAccelerationConfig read_ua(MapReader r) {
  UniformAccelerationConfig c;
  c.accel_mps2 = r.number("accel_mps2", Range::open_closed(0.0, 10.0));
  c.ramp_swing_periods = r.number("ramp_swing_periods", Range::closed(0.0, 10.0));
  c.velocity_gain_n_per_mps = r.number("velocity_gain_n_per_mps", Range::positive());
  c.position_gain_per_s = r.number("position_gain_per_s", Range::non_negative());
  c.arrive_tolerance_m = r.number("arrive_tolerance_m", Range::positive());
  c.rest_velocity_mps = r.number("rest_velocity_mps", Range::positive());
  c.rest_swing_rad = r.number("rest_swing_rad", Range::positive());
  r.finish();
  return c;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

std::shared_ptr<const ControllersConfig> read_controllers_config(config::MapReader& root,
                                                                 const CraneParams& crane) {
  auto c = std::make_shared<ControllersConfig>();
  c->braking_mpc = read_braking(root.map("braking_mpc"), crane);
  c->paper_braking_mpc = read_paper(root.map("paper_braking_mpc"));
  c->positioning_mpc = read_positioning(root.map("positioning_mpc"), crane);
  c->fast_positioning = read_fast(root.map("fast_positioning"), crane);
  c->uniform_acceleration = read_ua(root.map("uniform_acceleration"));
  return c;
}

std::unique_ptr<Controller> make_braking_controller(const std::string& kind,
                                                    const CraneParams& crane,
                                                    const ControllersConfig& config) {
  if (kind == "optimal") return std::make_unique<BrakingMpc>(crane, config.braking_mpc);
  if (kind == "paper") return std::make_unique<PaperBrakingMpc>(crane, config.paper_braking_mpc);
  if (kind == "ua") {
    return std::make_unique<UniformAcceleration>(crane, config.uniform_acceleration,
                                                 UniformAcceleration::Mode::kBraking);
  }
  throw std::invalid_argument("unknown braking controller '" + kind +
                              "' (expected optimal, paper or ua)");
}

std::unique_ptr<NominalController> make_nominal_controller(const std::string& kind,
                                                           const CraneParams& crane,
                                                           const ControllersConfig& config) {
  if (kind == "mpc") return std::make_unique<PositioningMpc>(crane, config.positioning_mpc);
  if (kind == "fast") {
    return std::make_unique<FastPositioningMpc>(crane, config.fast_positioning);
  }
  if (kind == "ua") {
    return std::make_unique<UniformAcceleration>(crane, config.uniform_acceleration,
                                                 UniformAcceleration::Mode::kPositioning);
  }
  throw std::invalid_argument("unknown nominal controller '" + kind +
                              "' (expected fast, mpc or ua)");
}

// The revision of each controller's behaviour. Bump it whenever a change to a
// controller's code changes how it moves the crane: learned safe-distance
// models store the fingerprint, so a model learned with the old behaviour is
// then refused instead of silently predicting the wrong distance.
//   optimal 2: velocity capped at max(v_max, v0) while braking
//   mpc 2:     soften-factor reference rate-limited to v_max
//   fast 1:    the first version (issue 17)
namespace {
int controller_revision(const std::string& kind) {
  if (kind == "optimal" || kind == "mpc") return 2;
  return 1;
}
}  // namespace

std::string fingerprint(const std::string& kind, const ControllersConfig& config) {
  std::string f = "controller=" + kind + " revision=" + std::to_string(controller_revision(kind));
  const auto add = [&f](const char* key, double v) { f += std::string(" ") + key + "=" + fmt(v); };
  if (kind == "optimal") {
    const BrakingMpcConfig& c = config.braking_mpc;
    f += " block_lengths=";
    if (c.block_lengths.empty()) f += "derived";  // the crane's fingerprint fixes them
    for (std::size_t i = 0; i < c.block_lengths.size(); ++i) {
      if (i > 0) f += ',';
      f += std::to_string(c.block_lengths[i]);
    }
    add("swing_margin_rad", c.swing_margin_rad);
    add("swing_penalty_per_rad", c.swing_penalty_per_rad);
    add("reach_weight_per_m", c.reach_weight_per_m);
    add("energy_weight_per_j", c.energy_weight_per_j);
    add("input_weight_per_n2", c.input_weight_per_n2);
    add("rest_velocity_mps", c.rest_velocity_mps);
    add("rest_swing_rad", c.rest_swing_rad);
    if (c.speed_bound == BrakingMpcConfig::SpeedBound::kInitial) {
      // Only when set: the text of the default (vmax) is what it always was.
      f += " speed_bound=initial";
      add("ramp_speed_tolerance_mps", c.ramp_speed_tolerance_mps);
      add("ramp_time_margin_s", c.ramp_time_margin_s);
      add("speed_penalty_per_mps", c.speed_penalty_per_mps);
    }
  } else if (kind == "paper") {
    const PaperBrakingMpcConfig& c = config.paper_braking_mpc;
    add("lambda_per_s", c.lambda_per_s);
    add("horizon_steps", c.horizon_steps);
    add("control_moves", c.control_moves);
    add("weight_theta", c.weight_theta);
    add("weight_velocity", c.weight_velocity);
    add("weight_theta_dot", c.weight_theta_dot);
    add("input_weight_per_n2", c.input_weight_per_n2);
    add("rest_velocity_mps", c.rest_velocity_mps);
    add("rest_swing_rad", c.rest_swing_rad);
  } else if (kind == "mpc") {
    const PositioningMpcConfig& c = config.positioning_mpc;
    add("c0", c.c0);
    add("beta_per_s2", c.beta_per_s2);
    add("horizon_steps", c.horizon_steps);
    add("control_moves", c.control_moves);
    add("weight_position_per_m2", c.weight_position_per_m2);
    add("weight_velocity", c.weight_velocity);
    add("weight_theta", c.weight_theta);
    add("weight_theta_dot", c.weight_theta_dot);
    add("input_weight_per_n2", c.input_weight_per_n2);
    add("swing_margin_rad", c.swing_margin_rad);
    add("swing_penalty_per_rad", c.swing_penalty_per_rad);
    add("velocity_penalty_per_mps", c.velocity_penalty_per_mps);
    add("arrive_tolerance_m", c.arrive_tolerance_m);
    add("rest_velocity_mps", c.rest_velocity_mps);
    add("rest_swing_rad", c.rest_swing_rad);
  } else if (kind == "fast") {
    const FastPositioningConfig& c = config.fast_positioning;
    add("horizon_swing_periods", c.horizon_swing_periods);
    add("control_moves", c.control_moves);
    add("fine_moves", c.fine_moves);
    add("swing_margin_rad", c.swing_margin_rad);
    add("swing_penalty_per_rad", c.swing_penalty_per_rad);
    add("position_penalty_per_m", c.position_penalty_per_m);
    add("progress_weight_per_m", c.progress_weight_per_m);
    add("input_weight_per_fmax2", c.input_weight_per_fmax2);
    add("arrive_tolerance_m", c.arrive_tolerance_m);
    add("rest_velocity_mps", c.rest_velocity_mps);
    add("rest_swing_rad", c.rest_swing_rad);
    add("hold_time_s", c.hold_time_s);
  } else if (kind == "ua") {
    const UniformAccelerationConfig& c = config.uniform_acceleration;
    add("accel_mps2", c.accel_mps2);
    add("ramp_swing_periods", c.ramp_swing_periods);
    add("velocity_gain_n_per_mps", c.velocity_gain_n_per_mps);
    add("position_gain_per_s", c.position_gain_per_s);
    add("arrive_tolerance_m", c.arrive_tolerance_m);
    add("rest_velocity_mps", c.rest_velocity_mps);
    add("rest_swing_rad", c.rest_swing_rad);
  } else {
    throw std::invalid_argument("unknown controller '" + kind +
                                "' (expected optimal, paper, fast, mpc or ua)");
  }
  return f;
}

}  // namespace craned
