#include "craned/safety/offline/learned_model_io.hpp"

#include <openssl/evp.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "craned/controllers/braking_limit.hpp"

namespace craned::safety {
namespace {

using config::ConfigError;
using config::MapReader;
using config::Range;

// A short YAML sequence (the velocity coefficients) is written so that it
// reads back as the same double: with 9 significant digits where that is
// exact, else with 17.
bool exact_in_9_digits(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return std::strtod(buf, nullptr) == v;
}

void emit_numbers(YAML::Emitter& e, const std::vector<double>& values) {
  e << YAML::Flow << YAML::BeginSeq;
  for (double v : values) {
    e.SetDoublePrecision(exact_in_9_digits(v) ? 9 : 17);
    e << v;
  }
  e << YAML::EndSeq;
  e.SetDoublePrecision(17);
}

/// Format 4: a large array is one YAML literal block scalar of numbers
/// separated by spaces (10 a line), so that yaml-cpp builds one node for it
/// instead of one per number (docs/safe-distance.md, section 4). Each number
/// in std::to_chars' shortest form, which reads back (std::from_chars) as
/// the same double (C++20 [charconv.to.chars]); learn() rounds the grid's
/// values to 9 significant digits (state_predictor.cpp), which keeps them short.
constexpr int kNumbersPerLine = 10;

template <class T>
void emit_number_text(YAML::Emitter& e, const std::vector<T>& values) {
  if (values.empty()) {
    e << YAML::DoubleQuoted << "";
    return;
  }
  std::string text;
  text.reserve(values.size() * 12);
  char buf[40];
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text += (i % kNumbersPerLine == 0) ? '\n' : ' ';
    const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, values[i]);
    text.append(buf, r.ptr);
  }
  e << YAML::Literal << text;
}

bool is_separator(char c) {
  return c == ' ' || c == '\n' || c == '\t' || c == '\r';
}

}  // namespace

std::vector<double> parse_number_text(const std::string& text, config::Range range,
                                      std::size_t min_size, std::size_t max_size) {
  std::vector<double> out;
  out.reserve(std::min<std::size_t>(max_size, text.size() / 2 + 1));
  const char* p = text.data();
  const char* const end = p + text.size();
  while (true) {
    while (p != end && is_separator(*p)) ++p;
    if (p == end) break;
    const char* q = p;
    while (q != end && !is_separator(*q)) ++q;
    const std::string token(p, q);
    const std::string where = "value " + std::to_string(out.size() + 1) + " (counting from 1) ";
    if (out.size() == max_size) {
      throw std::invalid_argument(where + "'" + token.substr(0, 40) +
                                  "' is one too many: at most " + std::to_string(max_size) +
                                  " values");
    }
    double v = 0.0;
    const std::from_chars_result r = std::from_chars(p, q, v);
    if (r.ec != std::errc() || r.ptr != q) {
      throw std::invalid_argument(where + "must be a number, got '" + token.substr(0, 40) + "'");
    }
    if (!std::isfinite(v)) {
      throw std::invalid_argument(where + "must be finite, got '" + token + "'");
    }
    if (!range.contains(v)) {
      throw std::invalid_argument(where + range.describe() + ", got '" + token + "'");
    }
    out.push_back(v);
    p = q;
  }
  if (out.size() < min_size) {
    throw std::invalid_argument(
        "must have " +
        (min_size == max_size ? std::to_string(min_size)
                              : std::to_string(min_size) + " to " + std::to_string(max_size)) +
        " values, got " + std::to_string(out.size()));
  }
  return out;
}

namespace {

/// A format-4 array field of `r` (a scalar of numbers), strictly.
std::vector<double> number_text(config::MapReader& r, const std::string& key, config::Range range,
                                std::size_t min_size, std::size_t max_size) {
  const YAML::Node n = r.node(key);
  if (!n.IsScalar()) {
    r.fail(key, n.IsSequence() ? "is a YAML sequence (learned-model format 3 or older): this "
                                 "craned reads format 4, numbers separated by spaces in one "
                                 "text; learn the model again with crane-learn"
                               : "must be a text of numbers separated by spaces");
  }
  try {
    return parse_number_text(n.Scalar(), range, min_size, max_size);
  } catch (const std::invalid_argument& e) {
    r.fail(key, e.what());
  }
}

void check_fingerprint(MapReader& r, const std::string& key, const std::string& expected) {
  const std::string found = r.string(key);
  if (found != expected) {
    r.fail(key, "the model was learned for '" + found + "' but this configuration is '" + expected +
                    "'; learn it again with crane-learn for this crane and controllers");
  }
}

// As printf's %.17g (exact), by std::to_chars (C++20 [charconv.to.chars]:
// general format with a precision is printf's %.*g), which is several times
// faster for the half million numbers of a large model.
void append_g17(std::string& out, double v) {
  char buf[40];
  const std::to_chars_result r =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  out.append(buf, r.ptr);
}
std::string g17(double v) {
  std::string out;
  append_g17(out, v);
  return out;
}

void line(std::string& out, const std::string& key, const std::string& value) {
  out += key;
  out += '=';
  out += value;
  out += '\n';
}
void line(std::string& out, const std::string& key, double value) {
  line(out, key, g17(value));
}
void line(std::string& out, const std::string& key, const std::vector<double>& values) {
  out += key;
  out += '=';
  out += std::to_string(values.size());
  out += ':';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    append_g17(out, values[i]);
  }
  out += '\n';
}

/// Periods of the physics check's LP: 1.5 swing periods of the loaded
/// pendulum (the payload's furthest point comes within about one), 40..200.
int physics_horizon(const CraneParams& c) {
  const double omega = std::sqrt((c.trolley_mass_kg + c.payload_mass_kg) * c.gravity_mps2 /
                                 (c.rope_length_m * c.trolley_mass_kg));
  const int n = static_cast<int>(std::ceil(1.5 * 2.0 * M_PI / omega / c.period_s));
  return std::clamp(n, 40, 200);
}

std::string state_text(const State& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "v = %.6g m/s, theta = %.6g rad, theta_dot = %.6g rad/s", s[kV],
                s[kTheta], s[kThetaDot]);
  return buf;
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), digest, &size) != 1 || size != 32) {
    throw std::runtime_error("SHA-256 (OpenSSL EVP) failed");
  }
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < size; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 15];
  }
  return out;
}

std::string content_text(const LearnedModel& m) {
  std::string out =
      "craned learned safe-distance model, format " + std::to_string(kLearnedContentVersion) + "\n";
  line(out, "crane_fingerprint", m.fingerprints.crane);
  line(out, "normal_controller", m.fingerprints.normal_kind);
  line(out, "normal_fingerprint", m.fingerprints.normal);
  line(out, "braking_controller", m.fingerprints.braking_kind);
  line(out, "braking_fingerprint", m.fingerprints.braking);
  line(out, "rope_length_m", m.rope_length_m);
  line(out, "gravity_mps2", m.gravity_mps2);
  line(out, "v_max_mps", m.v_max_mps);
  line(out, "dv_mps", m.dv_mps);
  const SafeDistanceModel& v = m.velocity;
  line(out, "velocity.degree", std::to_string(v.spec().degree));
  line(out, "velocity.through_origin", v.spec().through_origin ? "true" : "false");
  line(out, "velocity.coefficients", v.coefficients());
  line(out, "velocity.rms_m", v.rms_m());
  line(out, "velocity.max_residual_m", v.max_residual_m());
  line(out, "velocity.margin_m", v.margin_m());
  for (std::size_t i = 0; i < v.samples().size(); ++i) {
    const VelocitySample& s = v.samples()[i];
    line(out, "velocity.samples." + std::to_string(i),
         std::vector<double>{s.v_mps, s.trolley_distance_m, s.payload_reach_m, s.stop_time_s,
                             s.max_swing_rad, s.theta_rad, s.theta_dot_radps, s.reversal_mps});
  }
  if (m.state) {
    const StatePredictor& sp = *m.state;
    const StateGridSpec& g = sp.spec();
    const StateGridData& d = sp.data();
    line(
        out, "state.envelope",
        std::vector<double>{sp.envelope().v_mps, sp.envelope().theta_rad, sp.envelope().omega_rad});
    line(out, "state.nodes",
         std::to_string(g.v_nodes) + "," + std::to_string(g.theta_nodes) + "," +
             std::to_string(g.omega_nodes));
    line(out, "state.check_refinement", std::to_string(g.check_refinement));
    line(out, "state.variation_factor", g.variation_factor);
    line(out, "state.reach_extra_m", g.reach_extra_m);
    line(out, "state.stop_time_extra_s", g.stop_time_extra_s);
    line(out, "state.refine",
         std::vector<double>{g.refine_above_m, g.refine_fraction,
                             static_cast<double>(g.refine_depth)});
    line(out, "state.regions",
         std::to_string(g.region_v) + "," + std::to_string(g.region_theta) + "," +
             std::to_string(g.region_omega));
    line(out, "state.reversal_mps", d.reversal_mps);
    line(out, "state.largest_swing_rad", d.largest_swing_rad);
    line(out, "state.reach_m", d.reach_m);
    line(out, "state.stop_time_s", d.stop_time_s);
    line(out, "state.max_swing_rad", d.max_swing_rad);
    line(out, "state.reach_margin_m", d.reach_margin_m);
    line(out, "state.stop_time_margin_s", d.stop_time_margin_s);
    line(out, "state.refined_cells",
         std::vector<double>(d.refined_cells.begin(), d.refined_cells.end()));
    line(out, "state.sub_reach_m", d.sub_reach_m);
    line(out, "state.sub_reach_margin_m", d.sub_reach_margin_m);
    line(out, "state.sub_children",
         std::vector<double>(d.sub_children.begin(), d.sub_children.end()));
  } else {
    line(out, "state", "none");
  }
  return out;
}

std::string content_digest(const LearnedModel& m) {
  return sha256_hex(content_text(m));
}

std::string to_yaml(const LearnedModel& m) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);  // round-trips every double exactly
  e << YAML::BeginMap << YAML::Key << "safe_distance_model" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "format" << YAML::Value << kLearnedModelFormat;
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
    e << YAML::Key << "theta_rad" << YAML::Value << s.theta_rad;
    e << YAML::Key << "theta_dot_radps" << YAML::Value << s.theta_dot_radps;
    e << YAML::Key << "reversal_mps" << YAML::Value << s.reversal_mps;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;

  if (m.state) {
    const StatePredictor& sp = *m.state;
    const StateGridSpec& g = sp.spec();
    const StateGridData& d = sp.data();
    e << YAML::Key << "state" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "envelope" << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "v_mps" << YAML::Value << sp.envelope().v_mps;
    e << YAML::Key << "theta_rad" << YAML::Value << sp.envelope().theta_rad;
    e << YAML::Key << "omega_rad" << YAML::Value << sp.envelope().omega_rad;
    e << YAML::EndMap;
    e << YAML::Comment("|v|, |theta|, |sqrt(l/g) theta_dot| bounds of the learned box");
    e << YAML::Key << "v_nodes" << YAML::Value << g.v_nodes;
    e << YAML::Key << "theta_nodes" << YAML::Value << g.theta_nodes;
    e << YAML::Key << "omega_nodes" << YAML::Value << g.omega_nodes;
    e << YAML::Key << "check_refinement" << YAML::Value << g.check_refinement;
    e << YAML::Key << "variation_factor" << YAML::Value << g.variation_factor;
    e << YAML::Key << "reach_extra_m" << YAML::Value << g.reach_extra_m;
    e << YAML::Key << "stop_time_extra_s" << YAML::Value << g.stop_time_extra_s;
    e << YAML::Key << "refine_above_m" << YAML::Value << g.refine_above_m;
    e << YAML::Key << "refine_fraction" << YAML::Value << g.refine_fraction;
    e << YAML::Key << "refine_depth" << YAML::Value << g.refine_depth;
    e << YAML::Key << "region_v" << YAML::Value << g.region_v;
    e << YAML::Key << "region_theta" << YAML::Value << g.region_theta;
    e << YAML::Key << "region_omega" << YAML::Value << g.region_omega;
    e << YAML::Key << "reversal_mps" << YAML::Value << d.reversal_mps;
    e << YAML::Key << "largest_swing_rad" << YAML::Value << d.largest_swing_rad;
    // yaml-cpp reads a comment after a literal block as part of its text: the
    // comments on the arrays all go before the first.
    e << YAML::Comment(
        "each array one text of numbers separated by spaces, 10 a line (format 4):\n"
        "reach_m, stop_time_s, max_swing_rad: per node, index (iv * theta_nodes + it) * "
        "omega_nodes + io\n"
        "reach_margin_m, stop_time_margin_s: per cell, index (iv * (theta_nodes-1) + it) * "
        "(omega_nodes-1) + io\n"
        "sub_reach_m: 27 per block (the first: one per refined cell), index (a * 3 + b) * 3 + c\n"
        "sub_reach_margin_m: 8 per block, index (a * 2 + b) * 2 + c\n"
        "sub_children: 8 per block: the block that splits that sub-cell again, -1 none");
    auto array = [&e](const char* key, const auto& values) {
      e << YAML::Key << key << YAML::Value;
      emit_number_text(e, values);
    };
    array("reach_m", d.reach_m);
    array("stop_time_s", d.stop_time_s);
    array("max_swing_rad", d.max_swing_rad);
    array("reach_margin_m", d.reach_margin_m);
    array("stop_time_margin_s", d.stop_time_margin_s);
    array("refined_cells", d.refined_cells);
    array("sub_reach_m", d.sub_reach_m);
    array("sub_reach_margin_m", d.sub_reach_margin_m);
    array("sub_children", d.sub_children);
    e << YAML::EndMap;
  }
  e << YAML::Key << "content_sha256" << YAML::Value << content_digest(m);
  e << YAML::Comment("SHA-256 of every learned value (learned_model.hpp: content_text)");
  e << YAML::EndMap << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

void save_learned_model(const LearnedModel& model, const std::string& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file + ": cannot write the file");
  out << "# Learned safe-distance model, written by crane-learn (see docs/safe-distance.md).\n"
         "# Distances in m, speeds in m/s, angles in rad, times in s. Do not edit: the\n"
         "# digest (content_sha256) and the physics check at load refuse a changed value.\n"
      << to_yaml(model);
  if (!out) throw std::runtime_error(file + ": write failed");
}

LearnedModel read_learned_model(MapReader& root, const ModelFingerprints* expected) {
  MapReader r = root.map("safe_distance_model");
  LearnedModel m;
  if (!r.has("format")) {
    r.fail("format",
           "missing: this model was written by an older crane-learn (format 1, no "
           "digest); learn it again with crane-learn");
  }
  const std::int64_t format = r.integer("format", 1, 1000);
  if (format != kLearnedModelFormat) {
    r.fail("format",
           "is " + std::to_string(format) + ", this craned reads format " +
               std::to_string(kLearnedModelFormat) +
               (format == 3 ? " (format 4 writes each large array as one text of numbers, which "
                              "loads several times faster)"
                            : "") +
               "; learn the model again with crane-learn");
  }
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
    m.fingerprints.normal_kind = r.choice("normal_controller", {"fast", "mpc", "ua"});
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
      b.theta_rad = s.number("theta_rad");
      b.theta_dot_radps = s.number("theta_dot_radps");
      b.reversal_mps = s.number("reversal_mps", Range::non_negative());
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
    StateEnvelope env;
    {
      MapReader en = s.map("envelope");
      env.v_mps = en.number("v_mps", Range::positive());
      env.theta_rad = en.number("theta_rad", Range::positive());
      env.omega_rad = en.number("omega_rad", Range::positive());
      en.finish();
    }
    StateGridSpec g;
    g.v_nodes = static_cast<int>(s.integer("v_nodes", 2, 1000));
    g.theta_nodes = static_cast<int>(s.integer("theta_nodes", 2, 1000));
    g.omega_nodes = static_cast<int>(s.integer("omega_nodes", 2, 1000));
    g.check_refinement = static_cast<int>(s.integer("check_refinement", 1, 100));
    g.variation_factor = s.number("variation_factor", Range::non_negative());
    g.reach_extra_m = s.number("reach_extra_m", Range::non_negative());
    g.stop_time_extra_s = s.number("stop_time_extra_s", Range::non_negative());
    g.refine_above_m = s.number("refine_above_m");
    g.refine_fraction = s.number("refine_fraction", Range::non_negative());
    g.refine_depth = static_cast<int>(s.integer("refine_depth", 0, kMaxRefineDepth));
    g.region_v = static_cast<int>(s.integer("region_v", 1, 2 * (g.v_nodes - 1)));
    g.region_theta = static_cast<int>(s.integer("region_theta", 1, g.theta_nodes - 1));
    g.region_omega = static_cast<int>(s.integer("region_omega", 1, g.omega_nodes - 1));
    StateGridData d;
    d.reversal_mps = s.number("reversal_mps", Range::non_negative());
    d.largest_swing_rad = s.number("largest_swing_rad", Range::non_negative());
    // Two halves of the speed axis (v < 0 and v > 0), v_nodes nodes each.
    const std::size_t nodes =
        static_cast<std::size_t>(2 * g.v_nodes * g.theta_nodes * g.omega_nodes);
    const std::size_t cells =
        static_cast<std::size_t>(2 * (g.v_nodes - 1) * (g.theta_nodes - 1) * (g.omega_nodes - 1));
    d.reach_m = number_text(s, "reach_m", Range::non_negative(), nodes, nodes);
    d.stop_time_s = number_text(s, "stop_time_s", Range::non_negative(), nodes, nodes);
    d.max_swing_rad = number_text(s, "max_swing_rad", Range::non_negative(), nodes, nodes);
    d.reach_margin_m = number_text(s, "reach_margin_m", Range::non_negative(), cells, cells);
    d.stop_time_margin_s =
        number_text(s, "stop_time_margin_s", Range::non_negative(), cells, cells);
    for (double c : number_text(s, "refined_cells",
                                Range::closed(0.0, static_cast<double>(cells) - 1.0), 0, cells)) {
      if (c != std::floor(c)) s.fail("refined_cells", "must be cell indices (integers)");
      d.refined_cells.push_back(static_cast<int>(c));
    }
    const std::size_t refined = d.refined_cells.size(),
                      most = 27 * cells * 73;  // 1 + 8 + 64 blocks per cell
    d.sub_reach_m = number_text(s, "sub_reach_m", Range::non_negative(), 27 * refined, most);
    const std::size_t blocks = d.sub_reach_m.size() / 27;
    d.sub_reach_margin_m =
        number_text(s, "sub_reach_margin_m", Range::non_negative(), 8 * blocks, 8 * blocks);
    for (double c : number_text(s, "sub_children", Range::closed(-1.0, static_cast<double>(blocks)),
                                8 * blocks, 8 * blocks)) {
      if (c != std::floor(c)) s.fail("sub_children", "must be block indices or -1 (integers)");
      d.sub_children.push_back(static_cast<int>(c));
    }
    try {
      m.state = StatePredictor::from_parts(m.rope_length_m, m.gravity_mps2, env, g, std::move(d));
    } catch (const std::invalid_argument& e) {
      s.fail("reach_m", e.what());
    }
    s.finish();
  }
  const std::string digest = r.string("content_sha256");
  r.finish();
  root.finish();
  const std::string computed = content_digest(m);
  if (digest != computed) {
    r.fail("content_sha256",
           "the learned content does not match its digest (the file says " + digest +
               ", the content is " + computed +
               "): a value was changed after crane-learn wrote the file; learn the model again "
               "with crane-learn");
  }
  m.content_sha256 = digest;
  return m;
}

LearnedModel load_learned_model(const std::string& file, const ModelFingerprints* expected) {
  MapReader root = MapReader::from_file(file);
  return read_learned_model(root, expected);
}

PhysicsCheckReport check_learned_physics(const LearnedModel& model, const CraneParams& crane,
                                         const std::string& source,
                                         const PhysicsCheckOptions& options, bool compute_bounds) {
  const auto started = std::chrono::steady_clock::now();
  PhysicsCheckReport report;
  BrakingLimitOptions lp;
  lp.horizon_steps = physics_horizon(crane);
  lp.tolerance_m = 1e-5;
  BrakingLimitProblem problem(crane, lp, /*warm_start=*/true);
  const double l = crane.rope_length_m;
  report.smallest_ratio = compute_bounds ? std::numeric_limits<double>::infinity() : 0.0;

  // One question: can any plan within the relaxed limits reach no more than
  // the learned value (plus the tolerances)? Proven "no" refuses the model.
  auto ask = [&](const State& s, double learned_m, double swing_rad, double reversal_mps,
                 const std::string& key, const std::string& what) {
    LimitConstraints c;
    // Relaxed by the same tolerances (a larger bound only lowers the LP).
    c.theta_bound_rad =
        std::max(crane.theta_max_rad, swing_rad) * (1.0 + options.relative_tolerance) + 1e-4;
    c.reversal_mps = reversal_mps * (1.0 + options.relative_tolerance) + 1e-4;
    c.require_rest = false;
    // The LP's reach is from the trolley position, the learned one from the payload's.
    const double from_trolley = learned_m + l * std::sin(s[kTheta]);
    const double question =
        from_trolley * (1.0 + options.relative_tolerance) + options.absolute_tolerance_m;
    ++report.checked;
    const Feasibility f = problem.reach_feasible(s, question, c);
    if (f == Feasibility::kUnknown) ++report.unknown;
    if (f == Feasibility::kInfeasible) {
      const BrakingLimit bound = problem.limit(s, c);
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "%s (%s) = %.6g m is physically impossible: within |F| <= %g N, |theta| <= "
                    "%.4g rad and reversing at most %.3g m/s no braking reaches less than %.6g m "
                    "(the braking-limit LP, crane-limit); the learned table is corrupted or "
                    "scaled: learn the model again with crane-learn",
                    what.c_str(), state_text(s).c_str(), learned_m, crane.force_max_n,
                    c.theta_bound_rad, c.reversal_mps,
                    bound.ok ? bound.payload_reach_m - l * std::sin(s[kTheta]) : question);
      throw ConfigError("safe_distance_model." + key, 0,
                        source + ": safe_distance_model." + key + ": " + buf);
    }
    if (compute_bounds) {
      const BrakingLimit bound = problem.limit(s, c);
      if (bound.ok && bound.payload_reach_m > 1e-4) {
        report.smallest_ratio =
            std::min(report.smallest_ratio, from_trolley / bound.payload_reach_m);
      }
    }
  };

  if (options.check_velocity_samples) {
    const auto& samples = model.velocity.samples();
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const VelocitySample& v = samples[i];
      if (!(v.v_mps > 0.0)) continue;
      ask(make_state(0.0, v.v_mps, v.theta_rad, v.theta_dot_radps), v.payload_reach_m,
          v.max_swing_rad, v.reversal_mps, "velocity.samples",
          "sample " + std::to_string(i) + " payload_reach_m");
    }
  }
  if (model.state) {
    const StatePredictor& sp = *model.state;
    const StateGridSpec& g = sp.spec();
    const int stride = std::max(1, options.stride);
    auto picks = [&](int n) {
      std::vector<int> out;
      for (int i = 0; i < n; i += stride) out.push_back(i);
      if (out.back() != n - 1) out.push_back(n - 1);
      return out;
    };
    const std::vector<int> pv = picks(sp.v_node_count()), pt = picks(g.theta_nodes),
                           po = picks(g.omega_nodes);
    for (int iv : pv) {
      if (!(sp.node_v(iv) > 0.0)) continue;  // braking in +x only: reaches are along +x
      for (int it : pt) {
        for (int io : po) {
          const std::size_t n = sp.node_index(iv, it, io);
          ask(sp.node_state(iv, it, io), sp.data().reach_m[n], sp.data().max_swing_rad[n],
              sp.data().reversal_mps, "state.reach_m", "node " + std::to_string(n));
        }
      }
    }
    // The sub-nodes of the refinement blocks (their runs' swing is not kept:
    // the largest swing of the whole learning bounds it): all, or the centre
    // of each block.
    for (std::size_t blk = 0; blk < sp.data().sub_reach_m.size() / 27; ++blk) {
      for (int i = 0; i < 27; ++i) {
        if (!options.all_sub_nodes && i != 13) continue;
        const State s = sp.sub_node_state(static_cast<int>(blk), i / 9, (i / 3) % 3, i % 3);
        if (!(s[kV] > 1e-6)) continue;
        ask(s, sp.data().sub_reach_m[27 * blk + static_cast<std::size_t>(i)],
            sp.data().largest_swing_rad, sp.data().reversal_mps, "state.sub_reach_m",
            "refinement block " + std::to_string(blk) + " sub-node " + std::to_string(i));
      }
    }
  }
  if (compute_bounds && !std::isfinite(report.smallest_ratio)) report.smallest_ratio = 0.0;
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}

PhysicsCheckOptions default_load_physics_check() {
  PhysicsCheckOptions o;
  o.stride = 1;             // every node of the grid with v > 0 ...
  o.all_sub_nodes = false;  // ... and the centre of every refined cell
  return o;
}

LearnedModel load_checked_model(const std::string& file, const CraneParams& crane,
                                const ModelFingerprints& expected, PhysicsCheckReport* report) {
  LearnedModel m = load_learned_model(file, &expected);
  const PhysicsCheckReport r = check_learned_physics(m, crane, file, default_load_physics_check());
  if (report) *report = r;
  return m;
}

std::unique_ptr<SafetyCycle> load_safety_cycle(const CraneParams& crane,
                                               std::shared_ptr<const ControllersConfig> controllers,
                                               const std::string& normal_kind,
                                               const std::string& braking_kind,
                                               const SafetySettings& settings) {
  if (!controllers) throw std::invalid_argument("SafetyCycle: no controllers configuration");
  const ModelFingerprints expected =
      SafetyCycle::expected_fingerprints(crane, *controllers, normal_kind, braking_kind);
  LearnedModel model = load_checked_model(settings.safe_distance.file, crane, expected);
  return std::make_unique<SafetyCycle>(crane, std::move(controllers), normal_kind, braking_kind,
                                       settings, std::move(model));
}

}  // namespace craned::safety
