// The sick_cola driver against sick-sim on 127.0.0.1 (an ephemeral port).
// Each test starts its own simulator with the faults it needs. Waits are
// bounded by generous deadlines only so that a broken build fails instead of
// hanging; no test asserts how long anything took.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola_scanner.hpp"
#include "sim_process.hpp"

namespace craned::drivers::sick {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
using test::mono_now;
using test::Simulator;

/// The simulated world of most tests: a person at (3, 0), the scanner at the
/// origin, 181 beams of 1 deg over 180 deg, 20 Hz.
std::vector<std::string> person_world(std::vector<std::string> faults = {}) {
  std::vector<std::string> a = {"--person",         "3,0", "--fov-deg",      "180",
                                "--resolution-deg", "1",   "--frequency-hz", "20"};
  a.insert(a.end(), faults.begin(), faults.end());
  return a;
}

/// `extra`: more YAML keys (not repeating the ones set here).
std::unique_ptr<ColaScanner> make_driver(int port, const std::string& extra = "",
                                         double activate_timeout_s = 10.0) {
  auto d = std::make_unique<ColaScanner>();
  const auto params = DriverParameters::from_text(
      "host: 127.0.0.1\nport: " + std::to_string(port) +
          "\nconnect_timeout_s: 1\nreconnect_min_s: 0.1\nreconnect_max_s: 0.4\n"
          "stale_after_s: 0.3\nactivate_timeout_s: " +
          std::to_string(activate_timeout_s) + "\n" + extra,
      "test.yaml");
  d->configure(params);
  return d;
}

/// Calls read() as the RT loop would (every 10 ms, time from the caller)
/// until `done` holds; false if it never did within the deadline.
bool read_until(ColaScanner& d, RangeScan& scan, const std::function<bool(bool)>& done,
                double deadline_s = 15.0) {
  const TimeNs deadline = mono_now() + from_seconds(deadline_s);
  while (mono_now() < deadline) {
    const bool have = d.read(mono_now(), scan);
    if (done(have)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// The person at (3, 0) with radius 0.25: the nearest echo is 2.75 m straight
/// ahead (angle 0), and beams more than 6 deg off it see nothing.
void expect_person(const RangeScan& s) {
  ASSERT_EQ(s.count, 181);
  EXPECT_NEAR(s.angle_start_rad, -90.0 * kDeg, 1e-5);
  EXPECT_NEAR(s.angle_step_rad, 1.0 * kDeg, 1e-6);
  int nearest = -1;
  int echoes = 0;
  for (int i = 0; i < s.count; ++i) {
    const float r = s.range_m[static_cast<std::size_t>(i)];
    const double angle = s.angle_start_rad + i * s.angle_step_rad;
    if (r > 0.0f) {
      ++echoes;
      EXPECT_LT(std::abs(angle), 6.0 * kDeg) << "echo at " << angle / kDeg << " deg";
      if (nearest < 0 || r < s.range_m[static_cast<std::size_t>(nearest)]) nearest = i;
    }
  }
  ASSERT_GE(nearest, 0);
  EXPECT_GE(echoes, 9);  // +-4 deg at least
  EXPECT_NEAR(s.range_m[static_cast<std::size_t>(nearest)], 2.75f, 0.005f);
  EXPECT_NEAR(s.angle_start_rad + nearest * s.angle_step_rad, 0.0, 0.51 * kDeg);
}

TEST(SickIntegration, ScansArriveAndShowThePerson) {
  Simulator sim(person_world({"--rssi"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  const Result r = d->activate(mono_now());
  ASSERT_TRUE(r.ok) << r.message;

  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have && scan.header.valid; }));
  expect_person(scan);
  EXPECT_FLOAT_EQ(scan.range_min_m, 0.05f);
  EXPECT_FLOAT_EQ(scan.range_max_m, 20.0f);
  EXPECT_GT(scan.header.stamp_ns, 0);

  const std::uint32_t first = scan.header.sequence;
  ASSERT_TRUE(read_until(*d, scan, [&](bool) { return scan.header.sequence >= first + 5; }));
  expect_person(scan);
  const ColaScannerStats st = d->stats();
  EXPECT_EQ(st.parse_errors, 0u) << st.last_error;
  EXPECT_EQ(st.sessions, 1u);
  EXPECT_TRUE(st.streaming);
  EXPECT_FALSE(st.stale);
  d->deactivate(mono_now());
  EXPECT_FALSE(d->stats().streaming);
}

TEST(SickIntegration, SplitTelegramsAndGarbageStillParse) {
  Simulator sim(person_world({"--split", "6", "--garbage", "40"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  const Result r = d->activate(mono_now());
  ASSERT_TRUE(r.ok) << r.message;
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have && scan.header.sequence >= 20; }));
  expect_person(scan);
  const ColaScannerStats st = d->stats();
  EXPECT_EQ(st.parse_errors, 0u) << st.last_error;
  EXPECT_GT(st.partial_reads, 0u);             // telegrams really arrived in pieces
  EXPECT_GE(st.framer.junk_bytes, 40u * 19u);  // the garbage was seen and dropped
  EXPECT_EQ(st.framer.truncated_frames, 0u);
  EXPECT_EQ(st.lost_telegrams, 0u);
}

TEST(SickIntegration, DisconnectIsFollowedByReconnection) {
  Simulator sim(person_world({"--disconnect-every", "8"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool) { return d->stats().sessions >= 3; }));
  const std::uint32_t seq = scan.header.sequence;
  ASSERT_TRUE(
      read_until(*d, scan, [&](bool) { return scan.header.sequence > seq && scan.header.valid; }));
  expect_person(scan);
  const ColaScannerStats st = d->stats();
  EXPECT_GE(st.disconnects, 2u);
  EXPECT_NE(st.last_error.find("closed"), std::string::npos) << st.last_error;
  EXPECT_EQ(st.parse_errors, 0u);
}

TEST(SickIntegration, SilenceMakesTheDriverStaleAndItRecovers) {
  Simulator sim(person_world({"--silence-after", "10", "--silence-s", "1.5"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port(), "silence_reconnect_s: 5\n");
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have && !scan.header.valid; }));
  EXPECT_TRUE(d->stats().stale);
  EXPECT_EQ(d->stats().stale_events, 1u);
  // While stale, read() hands out the old scan: same sequence, same ranges, invalid.
  const std::uint32_t stale_seq = scan.header.sequence;
  RangeScan again;
  ASSERT_TRUE(d->read(mono_now(), again));
  EXPECT_EQ(again.header.sequence, stale_seq);
  EXPECT_FALSE(again.header.valid);
  EXPECT_EQ(again.count, scan.count);

  ASSERT_TRUE(read_until(
      *d, scan, [&](bool) { return scan.header.sequence > stale_seq && scan.header.valid; }));
  expect_person(scan);
  const ColaScannerStats st = d->stats();
  EXPECT_FALSE(st.stale);
  EXPECT_EQ(st.sessions, 1u);  // recovered on the same connection
}

TEST(SickIntegration, LongSilenceReconnects) {
  Simulator sim(person_world({"--silence-after", "5", "--silence-s", "2.5"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port(), "silence_reconnect_s: 0.8\n");
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(
      read_until(*d, scan, [&](bool) { return d->stats().sessions >= 2 && scan.header.valid; }));
  expect_person(scan);
  EXPECT_NE(d->stats().last_error.find("no scan"), std::string::npos) << d->stats().last_error;
}

TEST(SickIntegration, BadDeviceStatusMakesScansInvalid) {
  Simulator sim(person_world({"--bad-status-every", "1"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have && scan.header.sequence >= 5; }));
  EXPECT_FALSE(scan.header.valid);
  EXPECT_GE(d->stats().bad_status_scans, 5u);
}

TEST(SickIntegration, WrongCountIsDiscardedWithAReason) {
  Simulator sim(person_world({"--wrong-count-every", "3"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool) { return d->stats().parse_errors >= 3; }));
  const ColaScannerStats st = d->stats();
  EXPECT_EQ(st.parse_errors_by[static_cast<int>(ScanError::kCountMismatch)], st.parse_errors);
  EXPECT_NE(st.last_error.find("count"), std::string::npos) << st.last_error;
  EXPECT_GE(st.lost_telegrams, 2u);  // the discarded ones show as counter gaps
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have && scan.header.valid; }));
  expect_person(scan);
}

TEST(SickIntegration, WaitsUntilTheDeviceIsReady) {
  Simulator sim(person_world({"--ready-after", "2"}));
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port());
  const Result r = d->activate(mono_now());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(d->stats().startup_failures, 0u);
}

TEST(SickIntegration, UnexpectedGeometryMakesScansInvalid) {
  Simulator sim(person_world());
  ASSERT_GT(sim.port(), 0);
  auto d = make_driver(sim.port(), "expected_angle_step_deg: 0.5\n");
  ASSERT_TRUE(d->activate(mono_now()).ok);
  RangeScan scan;
  ASSERT_TRUE(read_until(*d, scan, [&](bool have) { return have; }));
  EXPECT_FALSE(scan.header.valid);
  EXPECT_GE(d->stats().geometry_mismatches, 1u);
}

TEST(SickIntegration, NoServerMeansActivateFailsAndRetries) {
  // A port that was free a moment ago: nothing listens there.
  int port = 0;
  {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    ::close(fd);
  }
  auto d = make_driver(port, "", 1.0);
  const Result r = d->activate(mono_now());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("connect"), std::string::npos) << r.message;
  EXPECT_GE(d->stats().connect_failures, 1u);  // the back-off schedule is unit-tested
  RangeScan scan;
  EXPECT_FALSE(d->read(mono_now(), scan));
}

}  // namespace
}  // namespace craned::drivers::sick
