#include "craned/safety/offline/learned_model_io.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <stdexcept>

namespace craned::safety {
namespace {

using config::MapReader;
using config::Range;

void emit_numbers(YAML::Emitter& e, const std::vector<double>& values) {
  e << YAML::Flow << YAML::BeginSeq;
  for (double v : values) e << v;
  e << YAML::EndSeq;
}

void check_fingerprint(MapReader& r, const std::string& key, const std::string& expected) {
  const std::string found = r.string(key);
  if (found != expected) {
    r.fail(key, "the model was learned for '" + found + "' but this configuration is '" + expected +
                    "'; learn it again with crane-learn for this crane and controllers");
  }
}

}  // namespace

std::string to_yaml(const LearnedModel& m) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);  // round-trips every double exactly
  e << YAML::BeginMap << YAML::Key << "safe_distance_model" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "crane_fingerprint" << YAML::Value << m.fingerprints.crane;
  e << YAML::Key << "normal_controller" << YAML::Value << m.fingerprints.normal_kind;
  e << YAML::Key << "normal_fingerprint" << YAML::Value << m.fingerprints.normal;
  e << YAML::Key << "braking_controller" << YAML::Value << m.fingerprints.braking_kind;
  e << YAML::Key << "braking_fingerprint" << YAML::Value << m.fingerprints.braking;
  e << YAML::Key << "rope_length_m" << YAML::Value << m.rope_length_m;
  e << YAML::Key << "gravity_mps2" << YAML::Value << m.gravity_mps2;
  e << YAML::Key << "v_max_mps" << YAML::Value << m.v_max_mps;
  e << YAML::Key << "dv_mps" << YAML::Value << m.dv_mps;

  const SafeDistanceModel& v = m.velocity;
  e << YAML::Key << "velocity" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "degree" << YAML::Value << v.spec().degree;
  e << YAML::Key << "through_origin" << YAML::Value << v.spec().through_origin;
  e << YAML::Key << "coefficients" << YAML::Value;
  emit_numbers(e, v.coefficients());
  e << YAML::Comment("ascending powers: through the origin [a1, a2, a3], else [a0, a1, ...]");
  e << YAML::Key << "rms_m" << YAML::Value << v.rms_m();
  e << YAML::Key << "max_residual_m" << YAML::Value << v.max_residual_m();
  e << YAML::Key << "margin_m" << YAML::Value << v.margin_m();
  e << YAML::Key << "samples" << YAML::Value << YAML::BeginSeq;
  for (const VelocitySample& s : v.samples()) {
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "v_mps" << YAML::Value << s.v_mps;
    e << YAML::Key << "trolley_distance_m" << YAML::Value << s.trolley_distance_m;
    e << YAML::Key << "payload_reach_m" << YAML::Value << s.payload_reach_m;
    e << YAML::Key << "stop_time_s" << YAML::Value << s.stop_time_s;
    e << YAML::Key << "max_swing_rad" << YAML::Value << s.max_swing_rad;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;

  if (m.state) {
    const StatePredictor& sp = *m.state;
    const StateGridSpec& g = sp.spec();
    e << YAML::Key << "state" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "v_nodes" << YAML::Value << g.v_nodes;
    e << YAML::Key << "amplitude_nodes" << YAML::Value << g.amplitude_nodes;
    e << YAML::Key << "phase_nodes" << YAML::Value << g.phase_nodes;
    e << YAML::Key << "amplitude_max_rad" << YAML::Value << g.amplitude_max_rad;
    e << YAML::Key << "calibration_states" << YAML::Value << g.calibration_states;
    e << YAML::Key << "calibration_seed" << YAML::Value << g.calibration_seed;
    e << YAML::Key << "calibration_max_error_m" << YAML::Value << sp.calibration_max_error_m();
    e << YAML::Key << "margin_extra_m" << YAML::Value << g.margin_extra_m;
    e << YAML::Key << "stop_time_extra_s" << YAML::Value << g.stop_time_extra_s;
    e << YAML::Key << "margin_m" << YAML::Value << sp.margin_m();
    e << YAML::Key << "stop_time_margin_s" << YAML::Value << sp.stop_margin_s();
    e << YAML::Key << "reach_m" << YAML::Value;
    emit_numbers(e, sp.reach_nodes());
    e << YAML::Key << "stop_time_s" << YAML::Value;
    emit_numbers(e, sp.stop_time_nodes());
    e << YAML::EndMap;
  }
  e << YAML::EndMap << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

void save_learned_model(const LearnedModel& model, const std::string& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file + ": cannot write the file");
  out << "# Learned safe-distance model, written by crane-learn (see docs/safe-distance.md).\n"
         "# Distances in m, speeds in m/s, angles in rad, times in s.\n"
      << to_yaml(model);
  if (!out) throw std::runtime_error(file + ": write failed");
}

LearnedModel read_learned_model(MapReader& root, const ModelFingerprints* expected) {
  MapReader r = root.map("safe_distance_model");
  LearnedModel m;
  if (expected) {
    check_fingerprint(r, "crane_fingerprint", expected->crane);
    m.fingerprints.crane = expected->crane;
    const std::string normal_kind = r.string("normal_controller");
    if (normal_kind != expected->normal_kind) {
      r.fail("normal_controller", "the model was learned with the normal controller '" +
                                      normal_kind + "' but this configuration uses '" +
                                      expected->normal_kind + "'");
    }
    check_fingerprint(r, "normal_fingerprint", expected->normal);
    const std::string braking_kind = r.string("braking_controller");
    if (braking_kind != expected->braking_kind) {
      r.fail("braking_controller", "the model was learned with the braking controller '" +
                                       braking_kind + "' but this configuration uses '" +
                                       expected->braking_kind + "'");
    }
    check_fingerprint(r, "braking_fingerprint", expected->braking);
    m.fingerprints = *expected;
  } else {
    m.fingerprints.crane = r.string("crane_fingerprint");
    m.fingerprints.normal_kind = r.choice("normal_controller", {"mpc", "ua"});
    m.fingerprints.normal = r.string("normal_fingerprint");
    m.fingerprints.braking_kind = r.choice("braking_controller", {"optimal", "paper", "ua"});
    m.fingerprints.braking = r.string("braking_fingerprint");
  }
  m.rope_length_m = r.number("rope_length_m", Range::positive());
  m.gravity_mps2 = r.number("gravity_mps2", Range::positive());
  m.v_max_mps = r.number("v_max_mps", Range::positive());
  m.dv_mps = r.number("dv_mps", Range::positive());

  {
    MapReader v = r.map("velocity");
    PolynomialSpec spec;
    spec.degree = static_cast<int>(v.integer("degree", 1, 6));
    spec.through_origin = v.boolean("through_origin");
    std::vector<double> coefficients = v.numbers("coefficients", Range::any(), 1, 7);
    v.number("rms_m", Range::non_negative());           // recomputed from the samples
    v.number("max_residual_m", Range::non_negative());  // recomputed from the samples
    const double margin = v.number("margin_m", Range::non_negative());
    std::vector<VelocitySample> samples;
    for (MapReader& s : v.maps("samples")) {
      VelocitySample b;
      b.v_mps = s.number("v_mps", Range::non_negative());
      b.trolley_distance_m = s.number("trolley_distance_m");
      b.payload_reach_m = s.number("payload_reach_m", Range::non_negative());
      b.stop_time_s = s.number("stop_time_s", Range::non_negative());
      b.max_swing_rad = s.number("max_swing_rad", Range::non_negative());
      s.finish();
      samples.push_back(b);
    }
    try {
      m.velocity =
          SafeDistanceModel::from_parts(std::move(samples), spec, std::move(coefficients), margin);
    } catch (const std::invalid_argument& e) {
      v.fail("coefficients", e.what());
    }
    v.finish();
  }

  if (r.has("state")) {
    MapReader s = r.map("state");
    StateGridSpec g;
    g.v_nodes = static_cast<int>(s.integer("v_nodes", 2, 1000));
    g.amplitude_nodes = static_cast<int>(s.integer("amplitude_nodes", 2, 1000));
    g.phase_nodes = static_cast<int>(s.integer("phase_nodes", 3, 1000));
    g.amplitude_max_rad = s.number("amplitude_max_rad", Range::positive());
    g.calibration_states = static_cast<int>(s.integer("calibration_states", 0, 1000000));
    g.calibration_seed = static_cast<std::uint64_t>(s.integer("calibration_seed", 0, INT64_MAX));
    const double calibration_error = s.number("calibration_max_error_m");
    g.margin_extra_m = s.number("margin_extra_m", Range::non_negative());
    g.stop_time_extra_s = s.number("stop_time_extra_s", Range::non_negative());
    const double margin = s.number("margin_m", Range::non_negative());
    const double stop_margin = s.number("stop_time_margin_s", Range::non_negative());
    const std::size_t n = static_cast<std::size_t>(g.v_nodes * g.amplitude_nodes * g.phase_nodes);
    std::vector<double> reach = s.numbers("reach_m", Range::any(), n, n);
    std::vector<double> stop = s.numbers("stop_time_s", Range::non_negative(), n, n);
    if (margin < calibration_error + g.margin_extra_m - 1e-9) {
      s.fail("margin_m", "must be at least calibration_max_error_m + margin_extra_m");
    }
    try {
      m.state = StatePredictor::from_parts(m.v_max_mps, m.rope_length_m, m.gravity_mps2, g,
                                           std::move(reach), std::move(stop), margin, stop_margin,
                                           calibration_error);
    } catch (const std::invalid_argument& e) {
      s.fail("reach_m", e.what());
    }
    s.finish();
  }
  r.finish();
  root.finish();
  return m;
}

LearnedModel load_learned_model(const std::string& file, const ModelFingerprints* expected) {
  MapReader root = MapReader::from_file(file);
  return read_learned_model(root, expected);
}

std::unique_ptr<SafetyCycle> load_safety_cycle(const CraneParams& crane,
                                               std::shared_ptr<const ControllersConfig> controllers,
                                               const std::string& normal_kind,
                                               const std::string& braking_kind,
                                               const SafetySettings& settings) {
  if (!controllers) throw std::invalid_argument("SafetyCycle: no controllers configuration");
  const ModelFingerprints expected =
      SafetyCycle::expected_fingerprints(crane, *controllers, normal_kind, braking_kind);
  LearnedModel model = load_learned_model(settings.safe_distance.file, &expected);
  return std::make_unique<SafetyCycle>(crane, std::move(controllers), normal_kind, braking_kind,
                                       settings, std::move(model));
}

}  // namespace craned::safety
