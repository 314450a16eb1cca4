// One real braking as the stop-performance monitor sees it (issue 13): the
// state and the predicted reach at the braking decision, and the payload
// reach the loop then observed (max of x + l sin(theta) from its own
// estimate over the braking, minus its value at the decision), and the
// predicted and observed time from the decision to rest.
//
// A plain value of fixed size: the control loop fills it in its cycle and
// hands it to the monitor's thread through an SpscQueue (nothing else of the
// monitor runs in the cycle). Header only; RT-safe.
#pragma once

namespace craned::safety {

struct StopRecord {
  double decision_t_s = 0.0;  ///< time of the braking decision
  double v_mps = 0.0;         ///< state at the decision (the predictor's input)
  double theta_rad = 0.0;
  double theta_dot_radps = 0.0;
  double predicted_reach_m =
      0.0;  ///< StatePrediction::reach_m at the decision (region margin included)
  double observed_reach_m = 0.0;  ///< what the loop observed until rest
  double stop_time_s = 0.0;       ///< decision to rest, observed (the loop's cycles)
  double predicted_stop_time_s =
      0.0;          ///< StatePrediction::stop_time_s at the decision (region margin included)
  int region = -1;  ///< StatePrediction::region at the decision
};

}  // namespace craned::safety
