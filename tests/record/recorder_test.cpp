// The recorder: push order kept across channels, records read back exactly,
// drops counted, chunks written by size and by time (what a crash loses),
// rotation and retention, write errors, option checks, the thread.
#include "craned/record/recorder.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <array>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "craned/record/schema.hpp"

namespace craned::record {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Sample3 {
  std::int64_t stamp_ns;
  double x_m, v_mps, theta_rad;
  std::uint32_t flags;
};

struct Scan {  // the shape of drivers::RangeScan: large and fixed-size
  std::int64_t stamp_ns;
  int count;
  float angle_start_rad, angle_step_rad;
  std::array<float, 1441> range_m;
};

const std::string kSample3Schema = [] {
  const JsonField f[] = {{"x_m", JsonType::kNumber, "position, m"},
                         {"v_mps", JsonType::kNumber, "velocity, m/s"},
                         {"theta_rad", JsonType::kNumber, "swing angle, rad"},
                         {"flags", JsonType::kInteger, ""}};
  return json_object_schema("test.Sample3", f);
}();

void write_sample3(const Sample3& s, JsonWriter& w) {
  w.begin_object()
      .field("x_m", s.x_m)
      .field("v_mps", s.v_mps)
      .field("theta_rad", s.theta_rad)
      .field("flags", s.flags)
      .end_object();
}

void write_scan(const Scan& s, JsonWriter& w) {
  LaserScanView v;
  v.timestamp_ns = s.stamp_ns;
  v.frame_id = "lidar";
  v.start_angle_rad = s.angle_start_rad;
  v.end_angle_rad = s.angle_start_rad + s.angle_step_rad * static_cast<float>(s.count - 1);
  v.ranges_m = std::span<const float>(s.range_m.data(), static_cast<std::size_t>(s.count));
  write_laser_scan(w, v);
}

double num(const json& v) {
  return v.is_string() ? parse_json_number(v.get<std::string>()).value() : v.get<double>();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("recorder_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A manual clock for chunk_interval and file names.
struct FakeClock {
  std::int64_t steady_ns = 0;
  std::int64_t wall_ns = 1'735'689'600'000'000'000;  // 2025-01-01T00:00:00Z
};

RecorderOptions options_for(FakeClock& clock) {
  RecorderOptions o;
  o.wall_clock_ns = [&clock] { return clock.wall_ns; };
  o.steady_clock_ns = [&clock] { return clock.steady_ns; };
  o.sync_each_chunk = false;
  return o;
}

std::vector<std::pair<std::string, json>> read_messages(const fs::path& file) {
  const mcap::McapReader r = mcap::McapReader::open(file);
  r.validate();
  std::vector<std::pair<std::string, json>> out;
  r.for_each_message([&](const mcap::MessageView& m) {
    json j = json::parse(std::string(m.data.begin(), m.data.end()));
    j["_seq"] = m.sequence;
    j["_t"] = m.log_time;
    out.emplace_back(m.channel->topic, std::move(j));
  });
  return out;
}

TEST(Recorder, RecordsEveryChannelInPushOrderAndReadsBackExactly) {
  FakeClock clock;
  RecorderOptions o = options_for(clock);
  o.file = fs::path(::testing::TempDir()) / "recorder_basic.mcap";
  o.compression = mcap::Compression::kZstd;
  o.chunk_size_bytes = 16 * 1024;
  o.metadata = {{"crane_id", "bay-3"}};
  o.attachments = {{"craned.yaml", "application/yaml", "loop:\n  period_s: 0.05\n"}};
  Recorder rec(o);
  auto& a = rec.add_channel<Sample3, 64>(
      {"/test/a", "test.Sample3", kSample3Schema, write_sample3, {{"unit", "SI"}}});
  auto& b =
      rec.add_channel<Sample3, 64>({"/test/b", "test.Sample3", kSample3Schema, write_sample3});
  auto& scans = rec.add_channel<Scan, 8>(
      {"/test/scan", std::string(kLaserScanSchemaName), laser_scan_json_schema(), write_scan});
  EXPECT_THROW((rec.add_channel<Sample3, 4>({"/test/a", "x", "{}", write_sample3})),
               std::invalid_argument);
  rec.open();
  EXPECT_THROW((rec.add_channel<Sample3, 4>({"/test/late", "x", "{}", write_sample3})),
               std::invalid_argument);

  std::mt19937_64 rng(3);
  std::vector<std::pair<std::string, Sample3>> pushed;
  std::vector<Scan> pushed_scans;
  const double inf = std::numeric_limits<double>::infinity();
  std::int64_t t = 5'000'000;
  for (int cycle = 0; cycle < 400; ++cycle) {
    t += 50'000'000;
    Sample3 s{t, std::bit_cast<double>(rng() >> 2),
              std::ldexp(static_cast<double>(rng() >> 11), -60),
              cycle % 50 == 0 ? std::nan("") : (cycle % 77 == 0 ? -inf : 0.01 * cycle),
              static_cast<std::uint32_t>(cycle)};
    if (cycle % 3 != 0) {
      ASSERT_TRUE(a.push(t, s));
      pushed.emplace_back("/test/a", s);
    }
    if (cycle % 2 == 0) {
      Scan sc{};
      sc.stamp_ns = t - 3'000'000;
      sc.count = 100 + cycle % 5;
      sc.angle_start_rad = -0.5f;
      sc.angle_step_rad = 0.01f;
      for (int k = 0; k < sc.count; ++k) {
        sc.range_m[k] = k % 17 == 0 ? std::nanf("") : 0.5f + 0.013f * static_cast<float>(k + cycle);
      }
      ASSERT_TRUE(scans.push(sc.stamp_ns, sc));
      pushed.emplace_back("/test/scan", Sample3{});
      pushed_scans.push_back(sc);
    }
    s.flags += 100000;
    ASSERT_TRUE(b.push(t + 1, s));
    pushed.emplace_back("/test/b", s);
    if (cycle % 5 == 4) rec.service();  // the recorder thread's pass
  }
  rec.close();
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.pushed, pushed.size());
  EXPECT_EQ(st.written, pushed.size());
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.error, "");
  EXPECT_GE(st.chunks, 2u);

  const auto messages = read_messages(o.file);
  ASSERT_EQ(messages.size(), pushed.size());
  std::size_t k_scan = 0;
  std::map<std::string, std::uint32_t> seq;
  for (std::size_t i = 0; i < messages.size(); ++i) {
    const auto& [topic, j] = messages[i];
    ASSERT_EQ(topic, pushed[i].first) << i;
    EXPECT_EQ(j["_seq"].get<std::uint32_t>(), seq[topic]++);
    if (topic == "/test/scan") {
      const Scan& sc = pushed_scans[k_scan++];
      EXPECT_EQ(j["_t"].get<std::int64_t>(), sc.stamp_ns);
      ASSERT_EQ(j["ranges"].size(), static_cast<std::size_t>(sc.count));
      for (int k = 0; k < sc.count; ++k) {
        const float back = static_cast<float>(num(j["ranges"][k]));
        EXPECT_EQ(std::bit_cast<std::uint32_t>(back), std::bit_cast<std::uint32_t>(sc.range_m[k]))
            << "scan " << k_scan << " beam " << k;
      }
      continue;
    }
    const Sample3& s = pushed[i].second;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(num(j["x_m"])), std::bit_cast<std::uint64_t>(s.x_m));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(num(j["v_mps"])), std::bit_cast<std::uint64_t>(s.v_mps));
    const double theta = num(j["theta_rad"]);
    if (std::isnan(s.theta_rad)) {
      EXPECT_TRUE(std::isnan(theta));
    } else {
      EXPECT_EQ(theta, s.theta_rad);
    }
    EXPECT_EQ(j["flags"].get<std::uint32_t>(), s.flags);
  }

  const mcap::McapReader r = mcap::McapReader::open(o.file);
  ASSERT_EQ(r.channels().size(), 3u);
  EXPECT_EQ(r.channels().at(1).metadata.at("unit"), "SI");
  EXPECT_EQ(r.schemas().size(), 2u);  // /test/a and /test/b share theirs
  EXPECT_EQ(r.schemas().at(r.channels().at(3).schema_id).name, "foxglove.LaserScan");
  std::map<std::string, mcap::KeyValueMap> meta;
  for (const auto& mi : r.metadata_indexes()) meta[mi.name] = r.read_metadata(mi).metadata;
  EXPECT_EQ(meta["craned.recording"]["crane_id"], "bay-3");
  EXPECT_EQ(meta["craned.recording"]["start_time_unix_ns"], std::to_string(clock.wall_ns));
  EXPECT_EQ(meta["craned.recording"]["start_time_utc"], "2025-01-01T00:00:00.000000000Z");
  EXPECT_EQ(meta["craned.recording"]["file_index"], "0");
  EXPECT_EQ(meta["craned.recorder"]["messages_written"], std::to_string(pushed.size()));
  EXPECT_EQ(meta["craned.recorder"]["messages_dropped"], "0");
  ASSERT_EQ(r.attachment_indexes().size(), 1u);
  const mcap::Attachment att = r.read_attachment(r.attachment_indexes()[0]);
  EXPECT_EQ(std::string(att.data.begin(), att.data.end()), o.attachments[0].data);
  fs::remove(o.file);
}

TEST(Recorder, FullQueueDropsAreCountedAndShowAsSequenceGaps) {
  FakeClock clock;
  RecorderOptions o = options_for(clock);
  o.file = fs::path(::testing::TempDir()) / "recorder_drops.mcap";
  Recorder rec(o);
  auto& ch =
      rec.add_channel<Sample3, 4>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  rec.open();
  int accepted = 0;
  for (int i = 0; i < 10; ++i) accepted += ch.push(i, Sample3{i, 1.0 * i, 0, 0, 0}) ? 1 : 0;
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(ch.dropped(), 6u);
  EXPECT_EQ(ch.pushed(), 10u);
  EXPECT_FALSE(ch.push(-5, Sample3{}));  // a negative stamp is refused, not clamped
  EXPECT_EQ(ch.invalid_time(), 1u);
  rec.service();
  EXPECT_TRUE(ch.push(100, Sample3{100, 100.0, 0, 0, 0}));
  rec.close();
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.dropped, 6u);
  EXPECT_EQ(st.invalid_time, 1u);
  EXPECT_EQ(st.written, 5u);
  ASSERT_EQ(st.channels.size(), 1u);
  EXPECT_EQ(st.channels[0].dropped, 6u);

  const auto messages = read_messages(o.file);
  ASSERT_EQ(messages.size(), 5u);
  std::vector<std::uint32_t> seqs;
  for (const auto& [topic, j] : messages) seqs.push_back(j["_seq"]);
  EXPECT_EQ(seqs, (std::vector<std::uint32_t>{0, 1, 2, 3, 11}));  // 4..9 dropped, 10 invalid
  const mcap::McapReader r = mcap::McapReader::open(o.file);
  for (const auto& mi : r.metadata_indexes()) {
    if (mi.name != "craned.recorder") continue;
    const auto md = r.read_metadata(mi).metadata;
    EXPECT_EQ(md.at("messages_dropped"), "6");
    EXPECT_EQ(md.at("messages_dropped:/test/a"), "6");
  }
  fs::remove(o.file);
}

TEST(Recorder, AnOpenChunkIsWrittenAfterChunkIntervalSoACrashLosesAtMostThat) {
  FakeClock clock;
  RecorderOptions o = options_for(clock);
  o.file = fs::path(::testing::TempDir()) / "recorder_interval.mcap";
  o.chunk_interval = std::chrono::milliseconds(500);
  Recorder rec(o);
  auto& ch =
      rec.add_channel<Sample3, 64>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  rec.open();
  auto recovered = [&] { return mcap::recover(o.file).message_count; };
  ch.push(1, Sample3{1, 1, 0, 0, 0});
  rec.service();  // t = 0: the chunk opens
  EXPECT_EQ(recovered(), 0u);
  clock.steady_ns = 499'000'000;
  ch.push(2, Sample3{2, 2, 0, 0, 0});
  rec.service();
  EXPECT_EQ(recovered(), 0u);  // still open
  clock.steady_ns = 500'000'000;
  rec.service();  // 500 ms after its first message: written
  EXPECT_EQ(recovered(), 2u);
  EXPECT_EQ(rec.stats().chunks, 1u);
  ch.push(3, Sample3{3, 3, 0, 0, 0});
  clock.steady_ns = 10'000'000'000;
  rec.service();  // a new chunk opens at 10 s
  EXPECT_EQ(recovered(), 2u);
  // "Crash" here: the file has no summary, recover() returns the first chunk.
  const mcap::RecoveryReport rep = mcap::recover(o.file);
  EXPECT_FALSE(rep.reached_data_end);
  EXPECT_EQ(rep.chunks.size(), 1u);
  rec.close();
  EXPECT_EQ(recovered(), 3u);
  fs::remove(o.file);
}

std::vector<fs::path> recordings(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(Recorder, RotatesBySizeAndKeepsTheNewestFiles) {
  FakeClock clock;
  const fs::path dir = fresh_dir("rotation");
  fs::path foreign = dir / "notes.txt";  // not a recording: never deleted
  std::ofstream(foreign) << "keep me";
  RecorderOptions o = options_for(clock);
  o.folder = dir;
  o.prefix = "crane";
  o.compression = mcap::Compression::kNone;
  o.chunk_size_bytes = 4096;
  o.max_file_bytes = 20'000;
  o.max_files = 3;
  Recorder rec(o);
  auto& ch =
      rec.add_channel<Sample3, 256>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  rec.open();
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(ch.push(i, Sample3{i, 0.5 * i, 0.0, 0.0, static_cast<std::uint32_t>(i)}));
    if (i % 100 == 99) {
      clock.wall_ns += 1'000'000'000;
      rec.service();
    }
  }
  rec.close();
  const RecorderStats st = rec.stats();
  EXPECT_EQ(st.error, "");
  EXPECT_GT(st.files_opened, 5u);
  EXPECT_EQ(st.files_deleted, st.files_opened - 3);

  std::vector<fs::path> files = recordings(dir);
  ASSERT_EQ(files.size(), 4u);  // 3 recordings + notes.txt
  EXPECT_EQ(files.back(), foreign);
  files.pop_back();
  // Kept: the newest three, each complete, in order, with contiguous content.
  std::int64_t expect_next = -1;
  std::string previous;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const std::string name = files[f].filename().string();
    EXPECT_EQ(name.rfind("crane_2025", 0), 0u) << name;
    EXPECT_LE(fs::file_size(files[f]), o.max_file_bytes + o.chunk_size_bytes + 2000) << name;
    const mcap::McapReader r = mcap::McapReader::open(files[f]);
    EXPECT_NO_THROW(r.validate());
    std::map<std::string, mcap::KeyValueMap> meta;
    for (const auto& mi : r.metadata_indexes()) meta[mi.name] = r.read_metadata(mi).metadata;
    EXPECT_EQ(std::stoull(meta["craned.recording"]["file_index"]), st.files_opened - 3 + f);
    if (!previous.empty()) {
      EXPECT_EQ(meta["craned.recording"]["previous_file"], previous);
    }
    previous = name;
    for (const auto& [topic, j] : read_messages(files[f])) {
      const auto flags = j["flags"].get<std::int64_t>();
      if (expect_next >= 0) {
        EXPECT_EQ(flags, expect_next);
      }
      expect_next = flags + 1;
    }
  }
  EXPECT_EQ(expect_next, n);  // the newest file ends with the last record
  fs::remove_all(dir);
}

TEST(Recorder, RetentionByTotalBytesAndNamesNeverReused) {
  FakeClock clock;
  const fs::path dir = fresh_dir("retention");
  RecorderOptions o = options_for(clock);
  o.folder = dir;
  o.compression = mcap::Compression::kNone;
  o.chunk_size_bytes = 4096;
  o.max_file_bytes = 16'000;
  o.max_total_bytes = 50'000;
  // The first name the recorder would choose exists already: it takes the next.
  const fs::path taken = dir / "craned_20250101T000000Z_0000.mcap";
  std::ofstream(taken) << "an older recording";
  Recorder rec(o);
  auto& ch =
      rec.add_channel<Sample3, 256>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  rec.open();
  EXPECT_EQ(rec.stats().current_file.filename(), "craned_20250101T000000Z_0001.mcap");
  for (int i = 0; i < 4000; ++i) {
    ch.push(i, Sample3{i, 1.0, 2.0, 3.0, 4});
    if (i % 50 == 49) rec.service();
  }
  rec.close();
  std::uint64_t total = 0;
  for (const fs::path& f : recordings(dir)) total += fs::file_size(f);
  // Retention runs when a file opens; the last file grew after that by at
  // most one file.
  EXPECT_LE(total, o.max_total_bytes + o.max_file_bytes + o.chunk_size_bytes + 2000);
  EXPECT_FALSE(fs::exists(taken));  // the oldest went first
  EXPECT_GT(rec.stats().files_deleted, 0u);
  fs::remove_all(dir);
}

TEST(Recorder, AWriteErrorStopsTheRecordingButNotTheProducer) {
  // A file size limit makes write() fail with EFBIG part way through.
  signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  FakeClock clock;
  RecorderOptions o = options_for(clock);
  o.file = fs::path(::testing::TempDir()) / "recorder_efbig.mcap";
  o.compression = mcap::Compression::kNone;
  o.chunk_size_bytes = 4096;
  Recorder rec(o);
  auto& ch =
      rec.add_channel<Sample3, 256>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  rec.open();
  rlimit small = old;
  small.rlim_cur = 30'000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  for (int i = 0; i < 3000; ++i) {
    ASSERT_TRUE(ch.push(i, Sample3{i, 1.0, 2.0, 3.0, 4}));
    if (i % 100 == 99) rec.service();
  }
  rec.close();
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old), 0);
  const RecorderStats st = rec.stats();
  EXPECT_NE(st.error.find("File too large"), std::string::npos) << st.error;
  EXPECT_GT(st.discarded, 0u);
  // Every record was either handed to the writer or discarded after the error.
  EXPECT_EQ(st.written + st.discarded, st.pushed);
  EXPECT_EQ(st.dropped, 0u);
  // What was written before the error is recoverable.
  const mcap::RecoveryReport rep = mcap::recover(o.file);
  EXPECT_GT(rep.chunks.size(), 3u);
  EXPECT_LE(rep.message_count, st.written);
  fs::remove(o.file);
}

TEST(Recorder, OpeningAnUnwritableFileFailsClearly) {
  FakeClock clock;
  RecorderOptions o = options_for(clock);
  o.file = "/dev/full";
  Recorder rec(o);
  try {
    rec.open();
    FAIL();
  } catch (const mcap::McapError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
}

TEST(Recorder, OptionsAreCheckedFieldByField) {
  const fs::path dir = fresh_dir("options");
  struct Case {
    std::function<void(RecorderOptions&)> set;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](RecorderOptions&) {}, "file / folder"},
      {[&](RecorderOptions& o) {
         o.file = "x.mcap";
         o.folder = dir;
       },
       "file / folder"},
      {[](RecorderOptions& o) {
         o.file = "x.mcap";
         o.max_files = 3;
       },
       "rotation and retention"},
      {[](RecorderOptions& o) { o.folder = "/nonexistent/dir"; }, "record.folder"},
      {[&](RecorderOptions& o) {
         o.folder = dir;
         o.prefix = "a/b";
       },
       "record.prefix"},
      {[&](RecorderOptions& o) {
         o.folder = dir;
         o.chunk_size_bytes = 10;
       },
       "chunk_size_bytes = 10"},
      {[&](RecorderOptions& o) {
         o.folder = dir;
         o.max_file_bytes = 1000;
       },
       "max_file_bytes = 1000"},
      {[&](RecorderOptions& o) {
         o.folder = dir;
         o.max_file_bytes = 1 << 20;
         o.max_total_bytes = 1 << 19;
       },
       "max_total_bytes"},
      {[&](RecorderOptions& o) {
         o.file = "x.mcap";
         o.zstd_level = 30;
       },
       "zstd_level = 30"},
      {[&](RecorderOptions& o) {
         o.file = "x.mcap";
         o.chunk_interval = {};
       },
       "chunk_interval"},
      {[&](RecorderOptions& o) {
         o.file = "x.mcap";
         o.metadata["file_index"] = "7";
       },
       "metadata.file_index"},
      {[&](RecorderOptions& o) {
         o.file = "x.mcap";
         o.attachments.push_back({});
       },
       "attachments"},
  };
  for (const Case& c : cases) {
    RecorderOptions o;
    c.set(o);
    try {
      Recorder rec(o);
      ADD_FAILURE() << "accepted, expected an error about " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

TEST(Recorder, TheThreadWritesEverythingPushedBeforeStop) {
  RecorderOptions o;
  o.file = fs::path(::testing::TempDir()) / "recorder_thread.mcap";
  o.poll_interval = std::chrono::milliseconds(1);
  o.sync_each_chunk = false;
  Recorder rec(o);
  auto& a =
      rec.add_channel<Sample3, 4096>({"/test/a", "test.Sample3", kSample3Schema, write_sample3});
  auto& b =
      rec.add_channel<Sample3, 4096>({"/test/b", "test.Sample3", kSample3Schema, write_sample3});
  rec.start();
  const int n = 4000;  // fits the queues: nothing can drop, whatever the timing
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE((i % 2 == 0 ? a : b).push(i, Sample3{i, 0, 0, 0, static_cast<std::uint32_t>(i)}));
  }
  rec.stop();
  rec.stop();  // idempotent
  EXPECT_EQ(rec.stats().written, static_cast<std::uint64_t>(n));
  const auto messages = read_messages(o.file);
  ASSERT_EQ(messages.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) EXPECT_EQ(messages[i].second["flags"].get<int>(), i);  // push order
  fs::remove(o.file);
}

}  // namespace
}  // namespace craned::record
