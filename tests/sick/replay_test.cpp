// sick-sim --replay: a recording's foxglove.LaserScan messages served as
// CoLa A telegrams to the real sick_cola driver on 127.0.0.1. The test
// writes an MCAP file with known scans (McapWriter, the recorder's schema
// and JSON), serves it, and checks that the driver delivers the same ranges
// within the telegram's resolution: the DIST1 channel carries whole mm, so
// |delivered - recorded| <= 0.5 mm (plus float32 rounding); no echo (NaN,
// 0) arrives as 0. Angles: within 0.00005 deg (the telegram's 1/10000 deg).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola_scanner.hpp"
#include "craned/record/json_writer.hpp"
#include "craned/record/mcap.hpp"
#include "craned/record/schema.hpp"
#include "sim_process.hpp"

namespace craned::drivers::sick {
namespace {

using test::mono_now;
using test::Simulator;
constexpr double kDeg = std::numbers::pi / 180.0;

/// A known scan: 181 beams of 1 deg from -90 deg; ranges depend on the scan
/// index k so that each delivered scan tells which recorded one it is, with
/// sub-mm fractions (rounding is exercised) and a few beams without echo.
std::vector<float> known_ranges(int k) {
  std::vector<float> r(181);
  for (int i = 0; i < 181; ++i) {
    r[static_cast<std::size_t>(i)] =
        (i % 17 == 5) ? std::nanf("") : 1.0f + 0.1f * static_cast<float>(k) + 0.0123f * i;
  }
  r[0] = 0.0f;  // a 0 is no echo as well
  return r;
}

struct Channel {
  std::string topic;
  int scans;
  int k0;  ///< known_ranges(k0 + j) for message j
};

/// Writes `path` with one foxglove.LaserScan channel per entry, 10 Hz.
void write_recording(const std::string& path, const std::vector<Channel>& channels) {
  record::mcap::McapWriter w;
  w.open(path);
  const std::uint16_t schema =
      w.add_schema(record::kLaserScanSchemaName, "jsonschema", record::laser_scan_json_schema());
  std::vector<std::uint16_t> ids;
  for (const Channel& c : channels) ids.push_back(w.add_channel(schema, c.topic, "json"));
  const std::uint64_t t0 = 1'765'000'000'000'000'000ULL;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    for (int j = 0; j < channels[c].scans; ++j) {
      const std::vector<float> ranges = known_ranges(channels[c].k0 + j);
      record::LaserScanView v;
      v.timestamp_ns = static_cast<std::int64_t>(t0) + j * 100'000'000LL;
      v.frame_id = "lidar";
      v.start_angle_rad = -90.0 * kDeg;
      v.end_angle_rad = 90.0 * kDeg;
      v.ranges_m = ranges;
      std::string json;
      record::JsonWriter jw(json);
      record::write_laser_scan(jw, v);
      const std::uint64_t t = t0 + static_cast<std::uint64_t>(j) * 100'000'000ULL;
      w.write_message(ids[c], static_cast<std::uint32_t>(j), t, t, json);
    }
  }
  w.close();
}

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("craned-sick-replay-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

std::unique_ptr<ColaScanner> make_driver(int port) {
  auto d = std::make_unique<ColaScanner>();
  d->configure(DriverParameters::from_text(
      "host: 127.0.0.1\nport: " + std::to_string(port) +
          "\nconnect_timeout_s: 1\nreconnect_min_s: 0.1\nreconnect_max_s: 0.4\n"
          "stale_after_s: 1.0\nactivate_timeout_s: 10\n",
      "replay.yaml"));
  return d;
}

/// Which known scan `s` is (by its first echo), or -1.
int which_scan(const RangeScan& s) {
  const double r1 = s.range_m[1];  // 1.0 + 0.1 k + 0.0123
  const long k = std::lround((r1 - 1.0123) / 0.1);
  return k >= 0 && k < 1000 ? static_cast<int>(k) : -1;
}

void expect_same_ranges(const RangeScan& s, int k) {
  const std::vector<float> want = known_ranges(k);
  ASSERT_EQ(s.count, 181);
  EXPECT_NEAR(s.angle_start_rad, -90.0 * kDeg, 0.5e-4 * kDeg + 1e-6);
  EXPECT_NEAR(s.angle_step_rad, 1.0 * kDeg, 0.5e-4 * kDeg + 1e-7);
  for (int i = 0; i < 181; ++i) {
    const float w = want[static_cast<std::size_t>(i)];
    const float got = s.range_m[static_cast<std::size_t>(i)];
    if (!(w > 0.0f)) {
      EXPECT_EQ(got, 0.0f) << "scan " << k << " beam " << i << ": no echo";
    } else {
      EXPECT_NEAR(got, w, 0.0005 + 2e-6) << "scan " << k << " beam " << i;
    }
  }
}

/// Serves `file` (extra sick-sim arguments) to the driver and returns the
/// distinct scans it delivered, by index, in the order they came.
std::vector<int> serve_and_read(const std::vector<std::string>& args, int expected_scans, int k0) {
  Simulator sim(args);
  EXPECT_GT(sim.port(), 0) << "sick-sim did not start";
  if (sim.port() <= 0) return {};
  auto d = make_driver(sim.port());
  const Result r = d->activate(mono_now());
  EXPECT_TRUE(r.ok) << r.message;
  if (!r.ok) return {};
  std::vector<int> seen;
  RangeScan scan;
  std::uint32_t last_seq = 0;
  const TimeNs deadline = mono_now() + from_seconds(20.0);
  while (mono_now() < deadline && d->stats().scans < static_cast<std::uint64_t>(expected_scans)) {
    if (d->read(mono_now(), scan) && scan.header.sequence != last_seq) {
      last_seq = scan.header.sequence;
      const int k = which_scan(scan);
      EXPECT_GE(k, k0) << "a scan that is not in the recording";
      if (k >= 0) expect_same_ranges(scan, k);
      seen.push_back(k);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // The last one, once all have arrived.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (d->read(mono_now(), scan) && scan.header.sequence != last_seq) {
    seen.push_back(which_scan(scan));
    expect_same_ranges(scan, seen.back());
  }
  const ColaScannerStats st = d->stats();
  EXPECT_EQ(st.scans, static_cast<std::uint64_t>(expected_scans)) << "every recorded scan parsed";
  EXPECT_EQ(st.parse_errors, 0u) << st.last_error;
  d->deactivate(mono_now());
  return seen;
}

TEST(SickReplay, TheDriverDeliversTheRecordedRanges) {
  const std::string file = temp_file("one.mcap");
  write_recording(file, {{"/scan", 8, 0}});
  const std::vector<int> seen = serve_and_read({"--replay", file}, 8, 0);
  ASSERT_FALSE(seen.empty());
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GT(seen[i], seen[i - 1]) << "in the recorded order";
  }
  EXPECT_EQ(seen.back(), 7) << "the last scan delivered is the recording's last";
  std::filesystem::remove(file);
}

TEST(SickReplay, ATopicIsPickedAmongSeveralAndTheRateIsHonoured) {
  const std::string file = temp_file("two.mcap");
  write_recording(file, {{"/scan_front", 5, 0}, {"/scan_rear", 6, 20}});
  const std::vector<int> seen = serve_and_read(
      {"--replay", file, "--replay-topic", "/scan_rear", "--replay-rate", "4"}, 6, 20);
  ASSERT_FALSE(seen.empty());
  for (int k : seen) EXPECT_GE(k, 20) << "only /scan_rear's scans";
  EXPECT_EQ(seen.back(), 25);
  std::filesystem::remove(file);
}

/// sick-sim's exit status and stderr for `args` (it must fail at start-up).
std::pair<int, std::string> run_failing(const std::string& args) {
  const std::string err = temp_file("stderr.txt");
  const std::string cmd =
      std::string(CRANED_BINARY_DIR) + "/bin/sick-sim --port 0 " + args + " >/dev/null 2>" + err;
  const int status = std::system(cmd.c_str());
  std::string text;
  if (FILE* f = std::fopen(err.c_str(), "r")) {
    char buf[512];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
  }
  std::filesystem::remove(err);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

TEST(SickReplay, BadRecordingsAreClearErrors) {
  const std::string two = temp_file("two-bad.mcap");
  write_recording(two, {{"/a", 1, 0}, {"/b", 1, 0}});
  auto [rc, text] = run_failing("--replay " + two);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("several foxglove.LaserScan channels (/a, /b): pick one with --replay-topic"),
            std::string::npos)
      << text;
  std::tie(rc, text) = run_failing("--replay " + two + " --replay-topic /c");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("no foxglove.LaserScan channel on topic '/c' (there are: /a, /b)"),
            std::string::npos)
      << text;
  std::tie(rc, text) = run_failing("--replay " + two + ".missing");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find(two + ".missing"), std::string::npos) << text;

  // A range the 16-bit mm channel cannot carry names the message and the beam.
  const std::string far = temp_file("far.mcap");
  {
    record::mcap::McapWriter w;
    w.open(far);
    const auto schema =
        w.add_schema(record::kLaserScanSchemaName, "jsonschema", record::laser_scan_json_schema());
    const auto ch = w.add_channel(schema, "/scan", "json");
    w.write_message(ch, 0, 1, 1,
                    std::string_view(R"({"start_angle":-1,"end_angle":1,"ranges":[1.0,70.0]})"));
    w.close();
  }
  std::tie(rc, text) = run_failing("--replay " + far);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("topic '/scan', message 1 (log time 1 ns): ranges[1]: range 70"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("65.535 m"), std::string::npos) << text;
  std::filesystem::remove(two);
  std::filesystem::remove(far);
}

}  // namespace
}  // namespace craned::drivers::sick
