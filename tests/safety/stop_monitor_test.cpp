// The stop-performance monitor (issue 13) with a plant that brakes worse than
// the model it was learned on (heavier payload, lower force limit than
// configured): the first short stop widens its region's margin, the next
// stop from the same state is then predicted long enough; the margins
// persist, are never narrowed by a stop, are ignored for another model and
// are reset (logged) only by the operator command.
#include "craned/safety/offline/stop_monitor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "craned/safety/offline/braking_run.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

std::string fresh_file(const std::string& name) {
  const std::string dir = std::string(CRANED_BINARY_DIR) + "/stop_monitor_test";
  std::filesystem::create_directories(dir);
  const std::string file = dir + "/" + name;
  std::filesystem::remove(file);
  return file;
}

// A drive that delivers only `share` of the force it is commanded (a force
// limit lower than configured, as a worn or misparameterised drive would).
class WeakDrive final : public Controller {
 public:
  WeakDrive(std::unique_ptr<Controller> inner, double share, double force_max_n)
      : inner_(std::move(inner)), share_(share), force_max_n_(force_max_n) {}
  const char* name() const override { return inner_->name(); }
  void start(const State& s, double t_s) override { inner_->start(s, t_s); }
  double step(const State& s, double t_s) override {
    return std::clamp(inner_->step(s, t_s), -share_ * force_max_n_, share_ * force_max_n_);
  }
  CommandKind command_kind() const override { return inner_->command_kind(); }
  StepInfo last_step() const override { return inner_->last_step(); }

 private:
  std::unique_ptr<Controller> inner_;
  double share_;
  double force_max_n_;
};

struct Rig {
  test::CraneSetup nominal = test::paper_crane();
  LearnedModel model;
  Rig() {
    const ModelFingerprints expected =
        SafetyCycle::expected_fingerprints(nominal.crane, *nominal.controllers, "mpc", "optimal");
    model = load_learned_model(test::source_path("config/safe-distance.yaml"), &expected);
  }
  // The braking controller is configured for the nominal crane; the plant is
  // the crane it really is, and the drive gives `force_share` of the force.
  double observed_reach(const CraneParams& plant_crane, const State& s0,
                        double force_share = 1.0) const {
    WeakDrive braking(make_braking_controller("optimal", nominal.crane, *nominal.controllers),
                      force_share, nominal.crane.force_max_n);
    const NonlinearPlant plant(plant_crane);
    const BrakingRun r = run_braking(braking, plant, s0, 0.0, BrakingRunSettings{});
    EXPECT_TRUE(r.reach_settled);
    return r.sample.payload_reach_m;
  }
};

StopRecord stop_at(const State& s, const StatePrediction& p, double observed) {
  StopRecord r;
  r.v_mps = s[kV];
  r.theta_rad = s[kTheta];
  r.theta_dot_radps = s[kThetaDot];
  r.predicted_reach_m = p.reach_m;
  r.observed_reach_m = observed;
  r.stop_time_s = p.stop_time_s;
  r.region = p.region;
  return r;
}

}  // namespace

TEST(StopMonitor, AWeakerPlantsFirstShortStopWidensItsRegionAndTheNextStopIsPredictedLongEnough) {
  Rig rig;
  ASSERT_TRUE(rig.model.state.has_value());
  StatePredictor predictor = *rig.model.state;
  CraneParams weak = rig.nominal.crane;
  weak.payload_mass_kg *= 1.4;  // 7 kg instead of the configured 5
  const double share = 0.7;     // the drive gives 7 N of the configured 10
  const std::string file = fresh_file("weak.json");
  StopMonitor monitor(file, rig.model.content_sha256, predictor.region_count());

  // Brakings from several states of the envelope; the weaker plant is short
  // in some of them (asserted: otherwise the test proves nothing).
  const State states[] = {State{0.0, 0.29, 0.0, 0.0}, State{0.0, 0.2, -0.01, 0.02},
                          State{0.0, -0.25, 0.005, -0.01}, State{0.0, 0.12, 0.0, 0.0}};
  int shorts = 0;
  for (const State& s : states) {
    const StatePrediction before = predictor.predict(s[kV], s[kTheta], s[kThetaDot]);
    ASSERT_TRUE(before.in_envelope);
    // The nominal plant is never short (the learned model's promise).
    EXPECT_GE(before.reach_m, rig.observed_reach(rig.nominal.crane, s));
    const double observed = rig.observed_reach(weak, s, share);
    const StopVerdict v = monitor.record(stop_at(s, before, observed));
    if (!v.short_stop) continue;
    ++shorts;
    EXPECT_GT(v.shortfall_m, 0.0);
    EXPECT_GE(v.region_margin_m, before.region_margin_m + v.shortfall_m);
    ASSERT_TRUE(predictor.widen_region(v.region, v.region_margin_m));
    // The next stop from the same state on the same weak plant.
    const StatePrediction after = predictor.predict(s[kV], s[kTheta], s[kThetaDot]);
    const double again = rig.observed_reach(weak, s, share);
    EXPECT_GE(after.reach_m, again) << "state " << s.transpose();
    const StopVerdict v2 = monitor.record(stop_at(s, after, again));
    EXPECT_FALSE(v2.short_stop);
    EXPECT_EQ(v2.region_margin_m, v.region_margin_m);  // a long stop never narrows it
  }
  EXPECT_GT(shorts, 0) << "the weaker plant was never short: the test would prove nothing";

  // Persisted: a monitor started again (a craned restart) has the same margins and history.
  StopMonitor restarted(file, rig.model.content_sha256, predictor.region_count());
  EXPECT_EQ(restarted.region_margins_m(), monitor.region_margins_m());
  EXPECT_EQ(restarted.history().size(), monitor.history().size());
  EXPECT_FALSE(restarted.margins_from_other_model());

  // A relearned model (another digest) starts from its own learned margins.
  StopMonitor other(file, std::string(64, '0'), predictor.region_count());
  EXPECT_TRUE(other.margins_from_other_model());
  for (double m : other.region_margins_m()) EXPECT_EQ(m, 0.0);

  // The operator's reset: back to the learned model, logged with who and what.
  const std::vector<double> widened = restarted.region_margins_m();
  restarted.reset("operator test");
  for (double m : restarted.region_margins_m()) EXPECT_EQ(m, 0.0);
  StopMonitor after_reset(file, rig.model.content_sha256, predictor.region_count());
  ASSERT_EQ(after_reset.resets().size(), 1u);
  EXPECT_EQ(after_reset.resets()[0].by, "operator test");
  EXPECT_EQ(after_reset.resets()[0].region_margin_m, widened);
  for (double m : after_reset.region_margins_m()) EXPECT_EQ(m, 0.0);
}

TEST(StopMonitor, BadRecordsAndCorruptHistoriesAreRefusedNamingTheField) {
  const std::string file = fresh_file("bad.json");
  StopMonitor monitor(file, "abc", 4);
  StopRecord r;
  r.region = 4;
  EXPECT_THROW(monitor.record(r), std::invalid_argument);
  r.region = 0;
  r.observed_reach_m = std::nan("");
  EXPECT_THROW(monitor.record(r), std::invalid_argument);
  EXPECT_TRUE(monitor.history().empty());
  std::ofstream(file) << R"({"format": 1, "model_sha256": "abc", "region_margin_m": [0, 0, -1, 0],
                          "stops": [], "resets": []})";
  try {
    StopMonitor corrupt(file, "abc", 4);
    FAIL() << "a negative margin was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("region_margin_m"), std::string::npos) << e.what();
  }
  std::ofstream(file) << "{not json";
  EXPECT_THROW(StopMonitor(file, "abc", 4), std::runtime_error);
}
