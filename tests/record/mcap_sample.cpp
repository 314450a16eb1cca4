// mcap_sample: writes a recording through craned's recorder (the same path
// the daemon will use) and what craned's own reader counts in it, for the
// check by the reference TypeScript reader (tools/mcap-check/check.mjs).
//
//   mcap_sample --out FILE.mcap --expect FILE.json [--compression none|zstd]
//   mcap_sample --read FILE.mcap --expect FILE.json   (only the counts of a file
//                                                      written elsewhere: craned --record)
//
// FILE.json: {"compression", "library", "message_count", "messages_per_topic":
// {topic: n}, "schemas": [{"id", "name", "encoding", "data"}], "channels":
// [{"id", "topic", "schema_id", "message_encoding", "metadata"}],
// "data_section_crc"}. Exit 0, or 2 with a message on bad arguments or
// any error.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "craned/record/recorder.hpp"
#include "craned/record/schema.hpp"

using namespace craned::record;

namespace {

struct CycleLike {
  std::int64_t stamp_ns;
  std::uint64_t cycle;
  double x_m, v_mps, theta_rad, force_n, solve_us;
  int mode;
};

struct ScanLike {
  std::int64_t stamp_ns;
  int count;
  float start_rad, step_rad;
  float range_m[361];
};

struct EventLike {
  std::int64_t stamp_ns;
  char text[64];
};

const char* kModes[] = {"IDLE", "MOVING", "BRAKING", "STOPPED"};

int write_expect(const std::string& file, const std::string& expect,
                 const std::string& compression);

int run(const std::string& out, const std::string& expect, mcap::Compression compression) {
  RecorderOptions o;
  o.file = out;
  o.compression = compression;
  o.chunk_size_bytes = 32 * 1024;  // several chunks
  o.metadata = {{"purpose", "mcap-check"}};
  o.attachments = {{"craned.yaml", "application/yaml", "loop:\n  period_s: 0.05\n"}};
  Recorder rec(o);

  const JsonField cycle_fields[] = {{"stamp", JsonType::kTime, "cycle time"},
                                    {"cycle", JsonType::kInteger, "cycle count"},
                                    {"mode", JsonType::kString, "loop mode"},
                                    {"x_m", JsonType::kNumber, "trolley position, m"},
                                    {"v_mps", JsonType::kNumber, "trolley velocity, m/s"},
                                    {"theta_rad", JsonType::kNumber, "swing angle, rad"},
                                    {"force_n", JsonType::kNumber, "force command, N"},
                                    {"solve_us", JsonType::kNumber, "solve time, us"}};
  auto& cycles =
      rec.add_channel<CycleLike, 256>({"/craned/cycle",
                                       "craned.CycleSample",
                                       json_object_schema("craned.CycleSample", cycle_fields),
                                       [](const CycleLike& c, JsonWriter& w) {
                                         w.begin_object().key("stamp");
                                         write_time(w, c.stamp_ns);
                                         w.field("cycle", c.cycle)
                                             .field("mode", kModes[c.mode])
                                             .field("x_m", c.x_m)
                                             .field("v_mps", c.v_mps)
                                             .field("theta_rad", c.theta_rad)
                                             .field("force_n", c.force_n)
                                             .field("solve_us", c.solve_us)
                                             .end_object();
                                       },
                                       {{"rate_hz", "20"}}});
  auto& scans = rec.add_channel<ScanLike, 16>(
      {"/craned/scan/front", std::string(kLaserScanSchemaName), laser_scan_json_schema(),
       [](const ScanLike& s, JsonWriter& w) {
         LaserScanView v;
         v.timestamp_ns = s.stamp_ns;
         v.frame_id = "scanner_front";
         v.pose = planar_pose(0.0, 0.0, 0.0);
         v.start_angle_rad = s.start_rad;
         v.end_angle_rad = s.start_rad + s.step_rad * static_cast<float>(s.count - 1);
         v.ranges_m = std::span<const float>(s.range_m, static_cast<std::size_t>(s.count));
         write_laser_scan(w, v);
       }});
  const JsonField event_fields[] = {{"stamp", JsonType::kTime, "event time"},
                                    {"text", JsonType::kString, "what happened"}};
  auto& events =
      rec.add_channel<EventLike, 32>({"/craned/event", "craned.EventSample",
                                      json_object_schema("craned.EventSample", event_fields),
                                      [](const EventLike& e, JsonWriter& w) {
                                        w.begin_object().key("stamp");
                                        write_time(w, e.stamp_ns);
                                        w.field("text", std::string_view(e.text)).end_object();
                                      }});
  rec.open();
  for (int k = 0; k < 1200; ++k) {  // one minute at 20 Hz
    const std::int64_t t = 1'000'000'000 + 50'000'000LL * k;
    const double s = 0.05 * k;
    const CycleLike c{t,
                      static_cast<std::uint64_t>(k),
                      0.3 * s,
                      0.3,
                      0.02 * std::sin(2.0 * s),
                      k == 700 ? std::nan("") : -40.0 * std::cos(s),
                      12.5 + k % 7,
                      k / 300};
    cycles.push(t, c);
    if (k % 2 == 0) {
      ScanLike sc{};
      sc.stamp_ns = t - 4'000'000;
      sc.count = 361;
      sc.start_rad = -1.5708f;
      sc.step_rad = 0.00872665f;
      for (int b = 0; b < sc.count; ++b) {
        sc.range_m[b] =
            b % 29 == 0 ? std::nanf("") : 2.0f + 0.5f * std::sin(0.05f * static_cast<float>(b + k));
      }
      scans.push(sc.stamp_ns, sc);
    }
    if (k % 300 == 0) {
      EventLike e{t, {}};
      std::snprintf(e.text, sizeof e.text, "mode %s \"quoted\"", kModes[k / 300]);
      events.push(t, e);
    }
    if (k % 20 == 19) rec.service();
  }
  rec.close();
  const RecorderStats st = rec.stats();
  if (!st.error.empty() || st.dropped != 0) {
    std::fprintf(stderr, "mcap_sample: recording failed: %s (dropped %llu)\n", st.error.c_str(),
                 static_cast<unsigned long long>(st.dropped));
    return 2;
  }

  return write_expect(out, expect, to_string(compression));
}

/// What craned's reader counts in `file`, into `expect`.
int write_expect(const std::string& file, const std::string& expect,
                 const std::string& compression) {
  const mcap::McapReader r = mcap::McapReader::open(file);
  r.validate();
  std::map<std::string, std::uint64_t> per_topic;
  std::uint64_t total = 0;
  r.for_each_message([&](const mcap::MessageView& m) {
    ++per_topic[m.channel->topic];
    ++total;
  });
  std::string j;
  JsonWriter w(j);
  w.begin_object()
      .field("compression", compression)
      .field("library", r.header().library)
      .field("message_count", total)
      .field("data_section_crc", static_cast<std::uint64_t>(r.data_section_crc()));
  w.key("messages_per_topic").begin_object();
  for (const auto& [topic, n] : per_topic) w.field(topic, n);
  w.end_object();
  w.key("schemas").begin_array();
  for (const auto& [id, s] : r.schemas()) {
    w.begin_object()
        .field("id", static_cast<int>(id))
        .field("name", s.name)
        .field("encoding", s.encoding)
        .field("data", s.data)
        .end_object();
  }
  w.end_array();
  w.key("channels").begin_array();
  for (const auto& [id, c] : r.channels()) {
    w.begin_object()
        .field("id", static_cast<int>(id))
        .field("topic", c.topic)
        .field("schema_id", static_cast<int>(c.schema_id))
        .field("message_encoding", c.message_encoding);
    w.key("metadata").begin_object();
    for (const auto& [k, v] : c.metadata) w.field(k, v);
    w.end_object().end_object();
  }
  w.end_array().end_object();
  std::ofstream(expect) << j << "\n";
  std::printf("%s\n", j.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out, expect, read;
  mcap::Compression compression = mcap::Compression::kZstd;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--read" && i + 1 < argc) {
      read = argv[++i];
    } else if (a == "--expect" && i + 1 < argc) {
      expect = argv[++i];
    } else if (a == "--compression" && i + 1 < argc) {
      const std::string c = argv[++i];
      if (c == "none") {
        compression = mcap::Compression::kNone;
      } else if (c == "zstd") {
        compression = mcap::Compression::kZstd;
      } else {
        std::fprintf(stderr, "mcap_sample: --compression %s: use none or zstd\n", c.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: mcap_sample --out FILE.mcap --expect FILE.json "
                   "[--compression none|zstd]\n");
      return 2;
    }
  }
  if (!read.empty() && !expect.empty()) {
    try {
      const auto r = mcap::McapReader::open(read);
      const std::string c = r.chunk_indexes().empty() ? "" : r.chunk_indexes().front().compression;
      return write_expect(read, expect, c);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "mcap_sample: %s\n", e.what());
      return 2;
    }
  }
  if (out.empty() || expect.empty()) {
    std::fprintf(stderr, "mcap_sample: --out and --expect are required\n");
    return 2;
  }
  try {
    return run(out, expect, compression);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcap_sample: %s\n", e.what());
    return 2;
  }
}
