#include "craned/drivers/canopen/cia406_encoder.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/nmt.hpp"
#include "craned/drivers/parameter_reader.hpp"

namespace craned::drivers::canopen {
namespace {
constexpr TimeNs kMs = 1'000'000;
constexpr int kMaxFramesPerDrain = 256;
constexpr std::uint16_t kTpdo1Comm = 0x1800;
constexpr std::uint8_t kTransmissionEvent = 254;
}  // namespace

Cia406Config read_cia406_config(config::MapReader& p) {
  Cia406Config c;
  c.interface = p.string("interface");
  if (c.interface.empty() || c.interface.size() > 15) {
    p.fail("interface",
           "'" + c.interface + "' must be a network interface name of 1..15 characters");
  }
  c.can_log = read_can_log_key(p);
  c.node_id = static_cast<std::uint8_t>(p.integer("node_id", kMinNodeId, kMaxNodeId));
  c.scaling.steps_per_rev = static_cast<std::uint32_t>(p.integer("steps_per_rev", 4, 1LL << 30));
  c.scaling.total_range = static_cast<std::uint32_t>(
      p.integer_or("total_range", c.scaling.steps_per_rev, 4, 0xFFFFFFFFLL));
  if (c.scaling.total_range < c.scaling.steps_per_rev) {
    p.fail("total_range", "= " + std::to_string(c.scaling.total_range) +
                              ": must be at least steps_per_rev (" +
                              std::to_string(c.scaling.steps_per_rev) + ")");
  }
  c.scaling.zero_offset_counts =
      static_cast<std::uint32_t>(p.integer_or("zero_offset_counts", 0, 0, 0xFFFFFFFFLL));
  if (c.scaling.zero_offset_counts >= c.scaling.total_range) {
    p.fail("zero_offset_counts", "= " + std::to_string(c.scaling.zero_offset_counts) +
                                     ": must be below total_range (" +
                                     std::to_string(c.scaling.total_range) + ")");
  }
  const std::int64_t dir = p.integer_or("direction", 1, -1, 1);
  if (dir == 0) p.fail("direction", "= 0: must be 1 or -1");
  c.scaling.direction = static_cast<int>(dir);
  c.max_rate_radps = p.number_or("max_rate_radps", 5.0, config::Range::positive());
  c.cyclic_period_ms = static_cast<std::uint16_t>(p.integer_or("cyclic_period_ms", 10, 1, 1000));
  c.stale_ms = static_cast<std::uint16_t>(p.integer_or("stale_ms", 100, 2, 10000));
  if (c.stale_ms < 2 * c.cyclic_period_ms) {
    p.fail("stale_ms", "= " + std::to_string(c.stale_ms) +
                           ": must be at least twice cyclic_period_ms (" +
                           std::to_string(c.cyclic_period_ms) + ")");
  }
  c.sdo_timeout_ms = static_cast<std::uint16_t>(p.integer_or("sdo_timeout_ms", 100, 5, 5000));
  c.start_timeout_ms =
      static_cast<std::uint16_t>(p.integer_or("start_timeout_ms", 1000, 10, 30000));
  c.check_steps_per_rev = p.boolean_or("check_steps_per_rev", true);
  c.signed_position = p.boolean_or("signed_position", false);
  p.finish();
  return c;
}

Cia406Encoder::Cia406Encoder(DriverEnvironment env) : env_(std::move(env)) {}
Cia406Encoder::~Cia406Encoder() = default;

void Cia406Encoder::configure(const DriverParameters& parameters) {
  config::MapReader params = read_parameters(parameters);
  configure(read_cia406_config(params));
}

void Cia406Encoder::configure(const Cia406Config& config) {
  bus_.reset();
  cfg_ = config;
  // Two encoder steps of tolerance cover quantisation and bunched frames.
  plausibility_ =
      RatePlausibility(cfg_.max_rate_radps, 2.0 * 2.0 * std::numbers::pi /
                                                static_cast<double>(cfg_.scaling.steps_per_rev));
  configured_ = true;
}

void Cia406Encoder::on_frame(const CanFrame& f) {
  if (f.is_error()) {
    if (!health_.on_error_frame(f)) ++counters_.malformed_frames;
    return;
  }
  if (!f.is_standard_data()) {
    ++counters_.malformed_frames;
    return;
  }
  const std::uint8_t n = cfg_.node_id;
  const std::uint16_t id = f.cob_id();
  if (id == kCobTpdo1 + n) {
    if (f.len < 4) {  // position value first; some encoders append the speed
      ++counters_.malformed_frames;
      return;
    }
    const std::int64_t raw = cfg_.signed_position ? std::int64_t{get_i32(&f.data[0])}
                                                  : std::int64_t{get_u32(&f.data[0])};
    const double theta = cfg_.scaling.angle_rad(raw);
    const bool plausible = plausibility_.check(f.stamp_ns, theta);
    if (!plausible) ++counters_.implausible;
    ++counters_.samples;
    sample_.header.stamp_ns = f.stamp_ns;
    sample_.header.sequence++;
    sample_.header.valid = plausible;
    sample_.theta_rad = theta;
    have_sample_ = true;
  } else if (id == kCobEmcy + n) {
    const auto e = decode_emcy(f, n);
    if (!e) {
      ++counters_.malformed_frames;
      return;
    }
    ++counters_.emcy_received;
    emcy_code_ = e->code;
  } else if (id == kCobSdoTx + n) {
    sdo_.on_frame(f);
  } else {
    ++counters_.unexpected_frames;
  }
}

void Cia406Encoder::drain(TimeNs now) {
  if (!bus_) return;
  const DrainResult r =
      drain_bus(*bus_, now, kMaxFramesPerDrain, [this](const CanFrame& f) { on_frame(f); });
  counters_.malformed_frames += static_cast<std::uint64_t>(r.malformed);
  if (r.read_error) bus_read_error_ = true;
}

Result Cia406Encoder::activate(TimeNs now) {
  if (!configured_) return Result::failure("canopen_cia406: activate() before configure()");
  bus_.reset();
  health_ = BusHealth{};
  plausibility_.reset();
  sdo_ = SdoClient(cfg_.node_id, cfg_.sdo_timeout_ms * kMs);
  bus_read_error_ = false;
  emcy_code_ = 0;
  have_sample_ = false;
  sample_ = SwingSample{};

  char prefix[96];
  std::snprintf(prefix, sizeof prefix, "canopen_cia406 node %u on %s: ", cfg_.node_id,
                cfg_.interface.c_str());
  const auto fail = [&](const std::string& why) {
    bus_.reset();
    return Result::failure(prefix + why);
  };
  const std::uint8_t n = cfg_.node_id;
  const std::uint16_t rx_ids[] = {static_cast<std::uint16_t>(kCobTpdo1 + n),
                                  static_cast<std::uint16_t>(kCobEmcy + n),
                                  static_cast<std::uint16_t>(kCobSdoTx + n)};
  try {
    bus_ = env_.open_bus(cfg_.interface, rx_ids);
    bus_ = with_can_log(std::move(bus_), cfg_.interface, cfg_.can_log, can_log_opened_);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  StartupLink link(
      *bus_, env_.clock, now, [this](const CanFrame& f, TimeNs) { on_frame(f); }, nullptr);
  if (bus_->send(make_nmt(NmtCommand::kEnterPreOperational, n)) != TxStatus::kOk) {
    return fail("cannot send NMT pre-operational");
  }
  if (cfg_.check_steps_per_rev) {
    std::uint32_t steps = 0;
    if (auto err = link.upload(sdo_, kObjStepsPerRevolution, 0, steps); !err.empty())
      return fail(err);
    if (steps != cfg_.scaling.steps_per_rev) {
      return fail("steps per revolution 0x6001 = " + std::to_string(steps) + ", configured " +
                  std::to_string(cfg_.scaling.steps_per_rev));
    }
  }
  if (auto err = link.download(sdo_, kTpdo1Comm, 2, kTransmissionEvent, 1); !err.empty())
    return fail(err);
  if (auto err = link.download(sdo_, kObjCyclicTimer, 0, cfg_.cyclic_period_ms, 2); !err.empty())
    return fail(err);
  if (bus_->send(make_nmt(NmtCommand::kStart, n)) != TxStatus::kOk)
    return fail("cannot send NMT start");
  const std::uint32_t before = sample_.header.sequence;
  // Two samples: the second one has a rate to check.
  if (!link.run_until(cfg_.start_timeout_ms * kMs,
                      [&](TimeNs) { return sample_.header.sequence >= before + 2; })) {
    return fail("no position value (TPDO1) within start_timeout_ms = " +
                std::to_string(cfg_.start_timeout_ms));
  }
  return Result::success();
}

void Cia406Encoder::deactivate(TimeNs /*now*/) {
  if (bus_) (void)bus_->send(make_nmt(NmtCommand::kEnterPreOperational, cfg_.node_id));
  bus_.reset();
}

SwingSample Cia406Encoder::read(TimeNs now) {
  drain(now);
  SwingSample s = sample_;
  const bool fresh = have_sample_ && now - s.header.stamp_ns <= cfg_.stale_ms * kMs;
  s.header.valid =
      s.header.valid && fresh && bus_ && !bus_read_error_ && !health_.bus_off() && emcy_code_ == 0;
  return s;
}

}  // namespace craned::drivers::canopen
