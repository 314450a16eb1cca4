#include "craned/metrics/metrics_sink.hpp"

#include <prometheus/text_serializer.h>

#include <algorithm>
#include <cmath>

#include "craned/daemon/telemetry.hpp"
#include "craned/safety/supervisor.hpp"
#include "craned/version/version.hpp"

namespace craned::metrics {

namespace {

using daemon::LoopCounters;
using Getter = std::uint64_t (*)(const LoopCounters&);

// The label of each braking reason (safety::BrakeReason; kNone has none).
constexpr std::array<const char*, daemon::kBrakeReasonCount> kBrakeReasonNames = {
    nullptr, "obstacle", "stop", "fault", "estop", "uncovered"};

constexpr std::array<safety::Mode, 6> kModes = {safety::Mode::kIdle,    safety::Mode::kMoving,
                                                safety::Mode::kBraking, safety::Mode::kHolding,
                                                safety::Mode::kFault,   safety::Mode::kEstop};

}  // namespace

std::vector<double> cycle_buckets_s(double period_s) {
  // Literals, so that each le label prints as written ("2.5e-05").
  std::vector<double> b = {1e-5,   2.5e-5, 5e-5, 1e-4,   2.5e-4, 5e-4, 1e-3,
                           2.5e-3, 5e-3,   1e-2, 2.5e-2, 5e-2,   1e-1};
  if (std::isfinite(period_s) && period_s > 0.0) b.push_back(period_s);
  std::sort(b.begin(), b.end());
  // The period may coincide with a boundary (0.05 s): one of them only.
  b.erase(std::unique(b.begin(), b.end(),
                      [](double x, double y) { return std::abs(x - y) <= 1e-12 * std::max(x, y); }),
          b.end());
  return b;
}

// The loop's counters, in the order update() walks them (consume()).
struct LoopCounterSpec {
  prometheus::Family<prometheus::Counter>* family;
  prometheus::Labels labels;
  Getter get;
};

MetricsSink::MetricsSink(prometheus::Registry& registry, double period_s) {
  using prometheus::BuildCounter;
  using prometheus::BuildGauge;
  using prometheus::BuildHistogram;

  BuildGauge()
      .Name("craned_build_info")
      .Help("craned's version (value 1; the labels carry it)")
      .Register(registry)
      .Add({{"version", version::project_version()}, {"git_describe", version::git_describe()}})
      .Set(1.0);

  const std::vector<double> buckets = cycle_buckets_s(period_s);
  latency_ = &BuildHistogram()
                  .Name("craned_cycle_latency_seconds")
                  .Help("Wake-up latency of the control cycle: wake-up minus release, seconds")
                  .Register(registry)
                  .Add({}, buckets);
  exec_ = &BuildHistogram()
               .Name("craned_cycle_execution_seconds")
               .Help("Execution time of the control cycle: wake-up to the end of its work, seconds")
               .Register(registry)
               .Add({}, buckets);

  auto& cycles = BuildCounter()
                     .Name("craned_cycles_total")
                     .Help("Control cycles completed")
                     .Register(registry);
  auto& overruns = BuildCounter()
                       .Name("craned_overruns_total")
                       .Help("Control cycles that missed their deadline")
                       .Register(registry);
  auto& skipped = BuildCounter()
                      .Name("craned_skipped_releases_total")
                      .Help("Releases skipped to re-synchronise after an overrun")
                      .Register(registry);
  auto& faults = BuildCounter()
                     .Name("craned_faults_total")
                     .Help("Raises of each fault input of the loop (a rising edge each), by cause")
                     .Register(registry);
  auto& stale = BuildCounter()
                    .Name("craned_stale_samples_total")
                    .Help("Cycles whose sample of the stream was stale (late, repeated or invalid)")
                    .Register(registry);
  auto& lost = BuildCounter()
                   .Name("craned_lost_samples_total")
                   .Help("Samples of the stream skipped, by its sequence number")
                   .Register(registry);
  auto& brakes = BuildCounter()
                     .Name("craned_brake_decisions_total")
                     .Help("Braking decisions (the braking controller started), by reason")
                     .Register(registry);
  auto& dropped = BuildCounter()
                      .Name("craned_queue_dropped_total")
                      .Help(
                          "Records a full fixed-size queue could not take (dropped, never waited "
                          "for), by queue")
                      .Register(registry);
  auto& quick_stops = BuildCounter()
                          .Name("craned_drive_quick_stops_total")
                          .Help("Quick stops of the drive the loop ordered")
                          .Register(registry);
  auto& commands = BuildCounter()
                       .Name("craned_commands_total")
                       .Help("Commands the loop took from its command queues")
                       .Register(registry);
  auto& reinit = BuildCounter()
                     .Name("craned_estimator_reinitialisations_total")
                     .Help(
                         "Re-initialisations of the state estimate (after a gap or a "
                         "non-finite estimate)")
                     .Register(registry);

  std::vector<LoopCounterSpec> specs = {
      {&cycles, {}, [](const LoopCounters& n) { return n.cycles; }},
      {&overruns, {}, [](const LoopCounters& n) { return n.overruns; }},
      {&skipped, {}, [](const LoopCounters& n) { return n.skipped_releases; }},
      {&stale, {{"stream", "swing_sensor"}}, [](const LoopCounters& n) { return n.swing_stale; }},
      {&stale,
       {{"stream", "range_scanner"}},
       [](const LoopCounters& n) { return n.scanner_stale; }},
      {&stale, {{"stream", "trolley_drive"}}, [](const LoopCounters& n) { return n.drive_stale; }},
      {&lost, {{"stream", "swing_sensor"}}, [](const LoopCounters& n) { return n.swing_lost; }},
      {&lost, {{"stream", "range_scanner"}}, [](const LoopCounters& n) { return n.scanner_lost; }},
      {&lost, {{"stream", "trolley_drive"}}, [](const LoopCounters& n) { return n.drive_lost; }},
      {&dropped,
       {{"queue", "dds_state"}},
       [](const LoopCounters& n) { return n.state_records_dropped; }},
      {&dropped,
       {{"queue", "loop_events"}},
       [](const LoopCounters& n) { return n.event_records_dropped; }},
      {&dropped,
       {{"queue", "telemetry"}},
       [](const LoopCounters& n) { return n.telemetry_dropped; }},
      {&dropped, {{"queue", "metrics"}}, [](const LoopCounters& n) { return n.metrics_dropped; }},
      {&dropped,
       {{"queue", "stop_monitor"}},
       [](const LoopCounters& n) { return n.stops_dropped; }},
      {&dropped,
       {{"queue", "supervisor_events"}},
       [](const LoopCounters& n) { return n.supervisor_events_dropped; }},
      {&quick_stops, {}, [](const LoopCounters& n) { return n.drive_quick_stops; }},
      {&commands, {}, [](const LoopCounters& n) { return n.commands; }},
      {&reinit, {}, [](const LoopCounters& n) { return n.estimator_reinitialisations; }},
  };
  // Faults by cause and brakings by reason: one series per array element
  // (a capture-free getter each, so the index is a template argument).
  const auto add_fault = [&]<std::size_t... I>(std::index_sequence<I...>) {
    (specs.push_back({&faults,
                      {{"cause", daemon::fault_flag_name(1u << I)}},
                      [](const LoopCounters& n) { return n.faults_raised[I]; }}),
     ...);
  };
  add_fault(std::make_index_sequence<daemon::kFaultFlagCount>{});
  const auto add_brake = [&]<std::size_t... I>(std::index_sequence<I...>) {
    ((I == 0 ? void()
             : specs.push_back({&brakes,
                                {{"reason", kBrakeReasonNames[I]}},
                                [](const LoopCounters& n) { return n.brake_decisions[I]; }})),
     ...);
  };
  add_brake(std::make_index_sequence<daemon::kBrakeReasonCount>{});
  for (const LoopCounterSpec& s : specs) {
    loop_.emplace_back(s.family->Add(s.labels));
    getters_.push_back(s.get);
  }

  auto& mode = BuildGauge()
                   .Name("craned_mode")
                   .Help("The supervisor's mode after the last cycle: 1 for it, 0 for the others")
                   .Register(registry);
  for (std::size_t i = 0; i < kModes.size(); ++i) {
    mode_[i] = &mode.Add({{"mode", safety::to_string(kModes[i])}});
  }
  // Every mode 0 until the first cycle's record: no mode is claimed before.
  homing_ = &BuildGauge()
                 .Name("craned_homing")
                 .Help(
                     "The trolley's position reference: 0 unhomed, 1 homing, 2 homed (or "
                     "absolute), 3 homing failed (HomingState)")
                 .Register(registry)
                 .Add({});
  auto& inputs = BuildGauge()
                     .Name("craned_fault_input")
                     .Help("1 while the loop raises this fault input (FaultFlag), by cause")
                     .Register(registry);
  for (int bit = 0; bit < daemon::kFaultFlagCount; ++bit) {
    fault_input_[static_cast<std::size_t>(bit)] =
        &inputs.Add({{"cause", daemon::fault_flag_name(1u << bit)}});
  }

  auto& published = BuildCounter()
                        .Name("craned_dds_published_total")
                        .Help("Samples the DDS bridge wrote, by topic")
                        .Register(registry);
  auto& write_errors = BuildCounter()
                           .Name("craned_dds_write_errors_total")
                           .Help("DDS writes that failed")
                           .Register(registry);
  auto& rejected = BuildCounter()
                       .Name("craned_dds_commands_rejected_total")
                       .Help("DDS commands the command reader rejected (invalid, rate, queue full)")
                       .Register(registry);
  dds_.emplace_back(published.Add({{"topic", "craned/state"}}));
  dds_.emplace_back(published.Add({{"topic", "craned/event"}}));
  dds_.emplace_back(write_errors.Add({}));
  dds_.emplace_back(rejected.Add({}));
  event_posts_.emplace_back(dropped.Add({{"queue", "event_posts"}}));

  auto& events = BuildCounter()
                     .Name("craned_events_total")
                     .Help("Events of the daemon (craned/event), by kind")
                     .Register(registry);
  for (int k = 0; k < dds::kEventKinds; ++k) {
    events_[static_cast<std::size_t>(k)] =
        &events.Add({{"kind", dds::to_string(static_cast<dds::EventKind>(k))}});
  }
}

void MetricsSink::consume(const daemon::MetricsRecord& r) {
  latency_->Observe(std::max(r.latency_us, 0.0) * 1e-6);
  exec_->Observe(std::max(r.exec_us, 0.0) * 1e-6);
  for (std::size_t i = 0; i < loop_.size(); ++i) loop_[i].update(getters_[i](r.counters));
  for (std::size_t i = 0; i < kModes.size(); ++i) mode_[i]->Set(r.mode == kModes[i] ? 1.0 : 0.0);
  homing_->Set(static_cast<double>(r.homing));
  for (int bit = 0; bit < daemon::kFaultFlagCount; ++bit) {
    fault_input_[static_cast<std::size_t>(bit)]->Set((r.fault_flags >> bit) & 1u ? 1.0 : 0.0);
  }
  records_.fetch_add(1, std::memory_order_relaxed);
}

void MetricsSink::update_dds(const dds::DdsBridgeStats& s) {
  dds_[0].update(s.states_published);
  dds_[1].update(s.events_published);
  dds_[2].update(s.write_errors);
  dds_[3].update(s.commands_rejected);
}

void MetricsSink::update_event_posts_dropped(std::uint64_t total) {
  event_posts_[0].update(total);
}

void MetricsSink::on_event(const dds::EventRecord& e, std::uint64_t /*now_ns*/) {
  const auto k = static_cast<std::size_t>(e.kind);
  if (k < events_.size()) events_[k]->Increment();
}

std::string to_text(prometheus::Registry& registry) {
  return prometheus::TextSerializer().Serialize(registry.Collect());
}

}  // namespace craned::metrics
