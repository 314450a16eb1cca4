// Google Benchmark of what recording costs the control cycle: handing one
// record to the recorder (RecordChannel::push, craned/record/recorder.hpp).
//
// BM_RecorderCycle: the recorder runs as in the daemon (its own thread,
// polling every 10 ms, JSON, zstd chunks written to a file in /tmp), and each
// iteration is one control cycle that pushes a cycle record (256 B), an
// encoder sample, a drive feedback, a drive command and, every second cycle,
// a lidar scan (drivers::RangeScan's size, 5.8 KB); then the "cycle" sleeps
// 1 ms (not timed). Every push is timed on its own (steady_clock, whose own
// cost, ~20-40 ns, is included); the counters give the distribution over all
// pushes: p50_ns, p99_ns, p999_ns, max_ns, p99 of the small records and of
// the scans, and the records dropped (must be 0).
//
// BM_RecorderPush/<bytes>: the cost of push() alone for a record of that
// size, queue drained between batches (not timed).
//
//   crane-bench --benchmark_filter=Recorder
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>
#include <vector>

#include "craned/record/recorder.hpp"
#include "craned/record/schema.hpp"

namespace craned::bench {
namespace {

using record::JsonWriter;

template <std::size_t Bytes>
struct Blob {
  std::int64_t stamp_ns;
  std::array<double, (Bytes - 8) / 8> values;
};

struct ScanSized {  // drivers::RangeScan: header, count, angles, 1441 floats
  std::int64_t stamp_ns;
  int count;
  float angle_start_rad, angle_step_rad, range_min_m, range_max_m;
  std::array<float, 1441> range_m;
};

template <std::size_t Bytes>
void write_blob(const Blob<Bytes>& b, JsonWriter& w) {
  w.begin_object().field("stamp_ns", b.stamp_ns).key("values").begin_array();
  for (const double v : b.values) w.value(v);
  w.end_array().end_object();
}

void write_scan(const ScanSized& s, JsonWriter& w) {
  record::LaserScanView v;
  v.timestamp_ns = s.stamp_ns;
  v.frame_id = "lidar";
  v.start_angle_rad = s.angle_start_rad;
  v.end_angle_rad = s.angle_start_rad + s.angle_step_rad * static_cast<float>(s.count - 1);
  v.ranges_m = std::span<const float>(s.range_m.data(), static_cast<std::size_t>(s.count));
  record::write_laser_scan(w, v);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::max<std::size_t>(rank, 1) - 1];
}

std::filesystem::path bench_file(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("crane-bench-") + name + "-" + std::to_string(::getpid()) + ".mcap");
}

void BM_RecorderCycle(benchmark::State& state) {
  record::RecorderOptions o;
  o.file = bench_file("recorder-cycle");
  o.sync_each_chunk = false;  // the benchmark is about the cycle, not the disk
  record::Recorder rec(o);
  const std::string schema = "{\"type\":\"object\",\"properties\":{}}";
  auto& cycle = rec.add_channel<Blob<256>, 64>({"/cycle", "bench.Cycle", schema, write_blob<256>});
  auto& encoder =
      rec.add_channel<Blob<40>, 64>({"/encoder", "bench.Encoder", schema, write_blob<40>});
  auto& drive = rec.add_channel<Blob<64>, 64>({"/drive", "bench.Drive", schema, write_blob<64>});
  auto& command =
      rec.add_channel<Blob<40>, 64>({"/command", "bench.Command", schema, write_blob<40>});
  auto& scans = rec.add_channel<ScanSized, 16>({"/scan", std::string(record::kLaserScanSchemaName),
                                                record::laser_scan_json_schema(), write_scan});
  rec.start();

  Blob<256> c{};
  Blob<40> e{};
  Blob<64> d{};
  Blob<40> k{};
  ScanSized s{};
  s.count = 721;
  s.angle_start_rad = -1.5708f;
  s.angle_step_rad = 0.00436f;
  for (int b = 0; b < s.count; ++b) s.range_m[b] = 1.0f + 0.001f * static_cast<float>(b);
  std::vector<double> all_ns, small_ns, scan_ns;
  const std::size_t cycles = static_cast<std::size_t>(state.max_iterations);
  all_ns.reserve(cycles * 5);
  small_ns.reserve(cycles * 4);
  scan_ns.reserve(cycles);
  std::int64_t t = 0;
  std::uint64_t n = 0;
  auto timed = [&](auto&& push, std::vector<double>& into) {
    const auto t0 = std::chrono::steady_clock::now();
    push();
    const auto t1 = std::chrono::steady_clock::now();
    const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
    into.push_back(ns);
    all_ns.push_back(ns);
    return ns;
  };
  for (auto _ : state) {
    t += 50'000'000;
    c.stamp_ns = e.stamp_ns = d.stamp_ns = k.stamp_ns = s.stamp_ns = t;
    c.values[0] = e.values[0] = d.values[0] = k.values[0] = 1e-3 * static_cast<double>(n);
    double cycle_ns = 0.0;
    cycle_ns += timed([&] { encoder.push(t, e); }, small_ns);
    cycle_ns += timed([&] { drive.push(t, d); }, small_ns);
    if (n % 2 == 0) cycle_ns += timed([&] { scans.push(t, s); }, scan_ns);
    cycle_ns += timed([&] { command.push(t, k); }, small_ns);
    cycle_ns += timed([&] { cycle.push(t, c); }, small_ns);
    ++n;
    state.SetIterationTime(cycle_ns * 1e-9);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  rec.stop();
  const record::RecorderStats st = rec.stats();
  state.counters["p50_ns"] = percentile(all_ns, 50.0);
  state.counters["p99_ns"] = percentile(all_ns, 99.0);
  state.counters["p999_ns"] = percentile(all_ns, 99.9);
  state.counters["max_ns"] = percentile(all_ns, 100.0);
  state.counters["small_p99_ns"] = percentile(small_ns, 99.0);
  state.counters["scan_p99_ns"] = percentile(scan_ns, 99.0);
  state.counters["pushes"] = static_cast<double>(all_ns.size());
  state.counters["dropped"] = static_cast<double>(st.dropped);
  state.counters["written"] = static_cast<double>(st.written);
  if (!st.error.empty()) state.SkipWithError(st.error.c_str());
  std::filesystem::remove(o.file);
}
BENCHMARK(BM_RecorderCycle)->Iterations(3000)->UseManualTime()->Unit(benchmark::kMicrosecond);

template <typename T>
void push_batches(benchmark::State& state, const T& value) {
  record::RecorderOptions o;
  o.file = bench_file("recorder-push");
  record::Recorder rec(o);
  auto& ch = rec.add_channel<T, 64>(
      {"/x", "bench.X", "{}", [](const T&, JsonWriter& w) { w.begin_object().end_object(); }});
  std::int64_t t = 0;
  for (auto _ : state) {
    for (int i = 0; i < 32; ++i) benchmark::DoNotOptimize(ch.push(++t, value));
    state.PauseTiming();
    while (ch.fill_head()) ch.drop_head();  // drained, not recorded
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * 32);
  state.counters["dropped"] = static_cast<double>(ch.dropped());
  rec.open();
  rec.close();
  std::filesystem::remove(o.file);
}

void BM_RecorderPush(benchmark::State& state) {
  switch (state.range(0)) {
    case 40:
      push_batches(state, Blob<40>{});
      break;
    case 256:
      push_batches(state, Blob<256>{});
      break;
    default:
      push_batches(state, ScanSized{});
      break;
  }
}
BENCHMARK(BM_RecorderPush)->Arg(40)->Arg(256)->Arg(static_cast<int>(sizeof(ScanSized)));

}  // namespace
}  // namespace craned::bench
