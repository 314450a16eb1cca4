// The danger zone in front of the trolley (paper eq. 21, corrected in
// shared/reference/paper-notes.md): its length along +x, measured from the
// trolley position x (the rope's suspension point), is
//
//   L = w (1+K) + x_d + l sin(theta) + max(v_rel, 0) (T + sensor_latency)
//
// and its area L h (1+K). x_d is the predicted braking reach of the payload;
// the last term is the travel during detection and actuation latency (one
// control period plus the sensor latency, as ISO 13855 adds it; an obstacle
// that recedes earns no credit). The crane brakes when the obstacle distance
// d (from x to the obstacle's nearest point) is <= L.
//
// front_reach_m = L - w(1+K)/2 is where the expanded payload's front edge gets
// to when braking starts now (x + l sin(theta) + w(1+K)/2 + x_d + latency
// travel); an obstacle closer than that is "unavoidable".
//
// Threads: pure arithmetic, allocation-free, called in the real-time cycle.
#pragma once

namespace craned::safety {

struct ZoneSettings {
  double payload_width_m = 0.1;   ///< w, along the travel direction
  double payload_height_m = 0.1;  ///< h
  double expansion_k = 0.8;       ///< K
  double period_s = 0.05;         ///< T
  double sensor_latency_s = 0.0;  ///< from the obstacle's stamp to our cycle
  double rope_length_m = 1.6;     ///< l
};

struct Zone {
  double length_m = 0.0;       ///< L
  double area_m2 = 0.0;        ///< L h (1+K), eq. (21)
  double front_reach_m = 0.0;  ///< L - w(1+K)/2
  double latency_travel_m = 0.0;
};

class DangerZone {
 public:
  explicit DangerZone(const ZoneSettings& s) : s_(s) {}
  /// x_d: predicted braking reach (m); theta: swing (rad); v_rel (m/s).
  Zone compute(double x_d_m, double theta_rad, double v_rel_mps) const;
  /// For an obstacle at distance d closer than z.front_reach_m: the speed at
  /// which the expanded payload would meet it, assuming uniform deceleration
  /// from max(v_rel, 0) over x_d (an estimate; 0 when d >= front_reach_m).
  static double impact_speed_mps(double d_m, const Zone& z, double x_d_m, double v_rel_mps);
  const ZoneSettings& settings() const { return s_; }

 private:
  ZoneSettings s_;
};

}  // namespace craned::safety
