// The drive-side stall rule shared by the trolley drives: a drive that hears
// nothing from the controller for its command timeout stops by itself on its
// quick-stop ramp, whatever the daemon does (IEC 60204-1 stop category 1 by the
// drive; style.md "Fail-safe by construction"). The simulated drive has
// `command_timeout_s`; the CiA 402 drive has the RPDO receive timeout (0x1400
// sub 5) and the heartbeat consumer (0x1016).
//
// The timeout is tied to the loop period T, because the loop is what sends
// the commands (one per cycle):
//   * default 3 T (0.15 s at 20 Hz): two cycles may be lost or late;
//   * at least 2 T: one period plus one period of jitter. Shorter trips on
//     a single late cycle, which the loop itself tolerates (an overrun is
//     counted; loop.overrun_fault_count of them in a row are a fault);
//   * at most 20 T (1 s at 20 Hz): longer, the trolley travels on blind at
//     its last command for that long before the ramp even begins (0.3 m at
//     0.3 m/s and 1 s). 20 T is what user-mode Linux needs (docs/drivers.md).
// It cannot be switched off: 0 is refused like any other value out of range.
//
// Header only; start-up code (configure), not RT.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace craned::drivers {

inline constexpr double kStallTimeoutDefaultPeriods = 3.0;
inline constexpr double kStallTimeoutMinPeriods = 2.0;
inline constexpr double kStallTimeoutMaxPeriods = 20.0;

/// The default stall timeout for a loop of `period_s`, s.
inline double default_stall_timeout_s(double period_s) {
  return kStallTimeoutDefaultPeriods * period_s;
}

/// Empty when `timeout_s` is an acceptable stall timeout for a loop of
/// `period_s`; otherwise why not (for a ConfigError naming the key).
inline std::string check_stall_timeout(double timeout_s, double period_s) {
  char buf[256];
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    std::snprintf(buf, sizeof buf, "the loop period is unknown (%g s): cannot check the timeout",
                  period_s);
    return buf;
  }
  const double lo = kStallTimeoutMinPeriods * period_s;
  const double hi = kStallTimeoutMaxPeriods * period_s;
  // A relative tolerance so that 20 * 0.05 = 1.0 s (in ms or s) is inside.
  const double eps = 1e-9 * hi;
  if (!std::isfinite(timeout_s) || timeout_s < lo - eps) {
    std::snprintf(buf, sizeof buf,
                  "= %g s: must be at least %g s (%g loop periods of %g s: one period plus one of "
                  "jitter; shorter trips on a single late cycle; it cannot be switched off)",
                  timeout_s, lo, kStallTimeoutMinPeriods, period_s);
    return buf;
  }
  if (timeout_s > hi + eps) {
    std::snprintf(buf, sizeof buf,
                  "= %g s: must be at most %g s (%g loop periods of %g s): a stalled controller "
                  "would leave the trolley moving blind for that long",
                  timeout_s, hi, kStallTimeoutMaxPeriods, period_s);
    return buf;
  }
  return {};
}

}  // namespace craned::drivers
