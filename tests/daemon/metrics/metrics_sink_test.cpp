// MetricsSink without HTTP: the loop's cumulative counters become Prometheus
// counters (a dropped record loses no count), the per-cycle timing becomes
// two histograms in seconds, the mode and the fault inputs gauges; the
// events, the DDS counters and the hub's drops are counted; every name
// follows Prometheus' conventions.
#include "craned/metrics/metrics_sink.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <prometheus/registry.h>

#include <regex>

#include "craned/version/version.hpp"
#include "exposition.hpp"

namespace craned::metrics {
namespace {

using daemon::MetricsRecord;
using testing::parse_exposition;

struct Fixture {
  prometheus::Registry registry;
  MetricsSink sink{registry, 0.05};
  testing::Exposition scrape() { return parse_exposition(to_text(registry)); }
};

MetricsRecord record(std::uint64_t cycles) {
  MetricsRecord r;
  r.counters.cycles = cycles;
  r.latency_us = 80.0;
  r.exec_us = 900.0;
  return r;
}

TEST(MetricsSink, CountersFollowTheLoopsCumulativeCountsAcrossADroppedRecord) {
  Fixture f;
  MetricsRecord r = record(1);
  f.sink.consume(r);
  // Records 2 and 3 were dropped by the full queue; 4 carries every count on.
  r = record(4);
  r.counters.overruns = 2;
  r.counters.metrics_dropped = 2;
  f.sink.consume(r);
  const auto e = f.scrape();
  EXPECT_EQ(e.at("craned_cycles_total"), 4.0);
  EXPECT_EQ(e.at("craned_overruns_total"), 2.0);
  EXPECT_EQ(e.at("craned_queue_dropped_total{queue=\"metrics\"}"), 2.0);
  // Only the two records seen are in the histograms.
  EXPECT_EQ(e.at("craned_cycle_latency_seconds_count"), 2.0);
  EXPECT_EQ(e.at("craned_cycle_execution_seconds_count"), 2.0);
  EXPECT_EQ(f.sink.records(), 2u);
}

TEST(MetricsSink, HistogramsAreInSecondsWithThePeriodAsABucket) {
  Fixture f;
  MetricsRecord r = record(1);
  r.latency_us = 120.0;  // 0.00012 s
  r.exec_us = 60'000.0;  // 0.06 s: longer than the 0.05 s period
  f.sink.consume(r);
  r = record(2);
  r.latency_us = 30.0;
  r.exec_us = 2'000.0;
  f.sink.consume(r);
  const auto e = f.scrape();
  EXPECT_EQ(e.types.at("craned_cycle_latency_seconds"), "histogram");
  EXPECT_EQ(e.at("craned_cycle_latency_seconds_bucket{le=\"2.5e-05\"}"), 0.0);
  EXPECT_EQ(e.at("craned_cycle_latency_seconds_bucket{le=\"5e-05\"}"), 1.0);
  EXPECT_EQ(e.at("craned_cycle_latency_seconds_bucket{le=\"0.00025\"}"), 2.0);
  EXPECT_NEAR(e.at("craned_cycle_latency_seconds_sum"), 150e-6, 1e-12);
  EXPECT_EQ(e.at("craned_cycle_execution_seconds_bucket{le=\"0.0025\"}"), 1.0);
  EXPECT_EQ(e.at("craned_cycle_execution_seconds_bucket{le=\"0.05\"}"), 1.0)
      << "the overlong cycle is above the period's bucket";
  EXPECT_EQ(e.at("craned_cycle_execution_seconds_bucket{le=\"0.1\"}"), 2.0);
  EXPECT_EQ(e.at("craned_cycle_execution_seconds_bucket{le=\"+Inf\"}"), 2.0);
}

TEST(MetricsSink, CycleBucketsAreSortedUniqueAndHoldThePeriod) {
  for (const double period : {0.05, 0.02, 0.004, 0.3}) {
    const std::vector<double> b = cycle_buckets_s(period);
    EXPECT_TRUE(std::is_sorted(b.begin(), b.end())) << period;
    EXPECT_EQ(std::adjacent_find(b.begin(), b.end()), b.end()) << period;
    EXPECT_EQ(
        std::count_if(b.begin(), b.end(), [&](double x) { return std::abs(x - period) < 1e-12; }),
        1)
        << period;
    EXPECT_DOUBLE_EQ(b.front(), 1e-5);
  }
}

TEST(MetricsSink, TheModeIsOneGaugePerModeWithExactlyOneSet) {
  Fixture f;
  const auto before = f.scrape();  // no cycle yet: no mode is claimed
  for (const char* name : {"IDLE", "MOVING", "BRAKING", "HOLDING", "FAULT", "ESTOP"}) {
    EXPECT_EQ(before.at(std::string("craned_mode{mode=\"") + name + "\"}"), 0.0) << name;
  }
  for (const safety::Mode m :
       {safety::Mode::kMoving, safety::Mode::kHolding, safety::Mode::kFault}) {
    MetricsRecord r = record(1);
    r.mode = m;
    f.sink.consume(r);
    const auto e = f.scrape();
    double sum = 0.0;
    for (const char* name : {"IDLE", "MOVING", "BRAKING", "HOLDING", "FAULT", "ESTOP"}) {
      sum += e.at(std::string("craned_mode{mode=\"") + name + "\"}");
    }
    EXPECT_EQ(sum, 1.0);
    EXPECT_EQ(e.at(std::string("craned_mode{mode=\"") + safety::to_string(m) + "\"}"), 1.0);
  }
}

TEST(MetricsSink, FaultsByCauseStaleSamplesPerStreamAndBrakeDecisionsByReason) {
  Fixture f;
  MetricsRecord r = record(10);
  r.counters.faults_raised[0] = 1;   // swing_stale
  r.counters.faults_raised[11] = 2;  // outside_envelope
  r.counters.swing_stale = 7;
  r.counters.scanner_stale = 3;
  r.counters.drive_lost = 5;
  r.counters.brake_decisions[static_cast<std::size_t>(safety::BrakeReason::kObstacle)] = 1;
  r.counters.brake_decisions[static_cast<std::size_t>(safety::BrakeReason::kEstop)] = 4;
  r.counters.state_records_dropped = 6;
  r.counters.supervisor_events_dropped = 1;
  r.fault_flags = daemon::kFaultSwingStale | daemon::kFaultDriveState;
  f.sink.consume(r);
  const auto e = f.scrape();
  EXPECT_EQ(e.at("craned_faults_total{cause=\"swing_stale\"}"), 1.0);
  EXPECT_EQ(e.at("craned_faults_total{cause=\"outside_envelope\"}"), 2.0);
  EXPECT_EQ(e.at("craned_faults_total{cause=\"drive_heartbeat\"}"), 0.0);
  EXPECT_EQ(e.at("craned_fault_input{cause=\"swing_stale\"}"), 1.0);
  EXPECT_EQ(e.at("craned_fault_input{cause=\"drive_state\"}"), 1.0);
  EXPECT_EQ(e.at("craned_fault_input{cause=\"overruns\"}"), 0.0);
  EXPECT_EQ(e.at("craned_stale_samples_total{stream=\"swing_sensor\"}"), 7.0);
  EXPECT_EQ(e.at("craned_stale_samples_total{stream=\"range_scanner\"}"), 3.0);
  EXPECT_EQ(e.at("craned_stale_samples_total{stream=\"trolley_drive\"}"), 0.0);
  EXPECT_EQ(e.at("craned_lost_samples_total{stream=\"trolley_drive\"}"), 5.0);
  EXPECT_EQ(e.at("craned_brake_decisions_total{reason=\"obstacle\"}"), 1.0);
  EXPECT_EQ(e.at("craned_brake_decisions_total{reason=\"estop\"}"), 4.0);
  EXPECT_EQ(e.at("craned_brake_decisions_total{reason=\"uncovered\"}"), 0.0);
  EXPECT_FALSE(e.has("craned_brake_decisions_total{reason=\"none\"}"));
  EXPECT_EQ(e.at("craned_queue_dropped_total{queue=\"dds_state\"}"), 6.0);
  EXPECT_EQ(e.at("craned_queue_dropped_total{queue=\"supervisor_events\"}"), 1.0);
  // The fault input clears: the gauge follows, the counter stays.
  r = record(11);
  r.counters.faults_raised[0] = 1;
  f.sink.consume(r);
  const auto later = f.scrape();
  EXPECT_EQ(later.at("craned_fault_input{cause=\"swing_stale\"}"), 0.0);
  EXPECT_EQ(later.at("craned_faults_total{cause=\"swing_stale\"}"), 1.0);
}

TEST(MetricsSink, EventsDdsCountersAndTheHubsDropsAreCounted) {
  Fixture f;
  dds::EventRecord e;
  e.kind = dds::EventKind::kBrakeDecision;
  f.sink.on_event(e, 0);
  e.kind = dds::EventKind::kCommandRejected;
  f.sink.on_event(e, 0);
  f.sink.on_event(e, 0);
  dds::DdsBridgeStats s;
  s.states_published = 40;
  s.events_published = 3;
  s.write_errors = 1;
  s.commands_rejected = 2;
  f.sink.update_dds(s);
  s.states_published = 50;
  f.sink.update_dds(s);
  f.sink.update_event_posts_dropped(9);
  const auto x = f.scrape();
  EXPECT_EQ(x.at("craned_events_total{kind=\"BRAKE_DECISION\"}"), 1.0);
  EXPECT_EQ(x.at("craned_events_total{kind=\"COMMAND_REJECTED\"}"), 2.0);
  EXPECT_EQ(x.at("craned_events_total{kind=\"STOP_SHORT\"}"), 0.0);
  EXPECT_EQ(x.at("craned_dds_published_total{topic=\"craned/state\"}"), 50.0);
  EXPECT_EQ(x.at("craned_dds_published_total{topic=\"craned/event\"}"), 3.0);
  EXPECT_EQ(x.at("craned_dds_write_errors_total"), 1.0);
  EXPECT_EQ(x.at("craned_dds_commands_rejected_total"), 2.0);
  EXPECT_EQ(x.at("craned_queue_dropped_total{queue=\"event_posts\"}"), 9.0);
}

TEST(MetricsSink, BuildInfoCarriesTheVersion) {
  Fixture f;
  const auto e = f.scrape();
  EXPECT_EQ(e.at(std::string("craned_build_info{git_describe=\"") + version::git_describe() +
                 "\",version=\"" + version::project_version() + "\"}"),
            1.0);
  EXPECT_EQ(e.types.at("craned_build_info"), "gauge");
}

// Prometheus' conventions: craned_ prefix, snake case, counters end in
// _total, histograms in a base unit (_seconds), every family typed.
TEST(MetricsSink, NamesFollowPrometheusConventions) {
  Fixture f;
  f.sink.consume(record(1));
  const auto e = f.scrape();
  ASSERT_GE(e.types.size(), 20u);
  const std::regex name("craned_[a-z][a-z0-9_]*");
  for (const auto& [family, type] : e.types) {
    EXPECT_TRUE(std::regex_match(family, name)) << family;
    if (type == "counter") {
      EXPECT_TRUE(family.size() > 6 && family.compare(family.size() - 6, 6, "_total") == 0)
          << family;
    } else if (type == "histogram") {
      EXPECT_TRUE(family.size() > 8 && family.compare(family.size() - 8, 8, "_seconds") == 0)
          << family;
    } else {
      EXPECT_EQ(type, "gauge") << family;
      EXPECT_EQ(family.find("_total"), std::string::npos) << family;
    }
  }
  for (const auto& [series, value] : e.samples) {
    const std::string family = series.substr(0, series.find('{'));
    const bool known = e.types.count(family) > 0 ||
                       e.types.count(family.substr(0, family.rfind('_'))) > 0;  // _bucket, _sum
    EXPECT_TRUE(known) << series << " has no TYPE";
  }
}

}  // namespace
}  // namespace craned::metrics
