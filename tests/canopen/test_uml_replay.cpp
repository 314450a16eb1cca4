// Wire-level replay (issue 14): a candump -l log written by the CiA 406
// encoder driver (its can_log key), played back into vcan0 with can-utils'
// canplayer, makes the driver produce the same samples again. Runs inside the
// user-mode Linux kernel (ctest: uml_can_replay, tools/uml/run-uml-tests).
//
// 1. Recording: crane-drive-sim's encoder (node 2) streams TPDO1 every 10 ms
//    while its simulated pendulum swings; the driver runs with
//    `can_log: FILE` and the test keeps every sample it produced.
// 2. Replay: the simulator is gone. The driver is activated again and, as
//    soon as its first frame (NMT pre-operational) is on the wire, canplayer
//    plays FILE at its recorded pace: the SDO answers of the start-up, then
//    the position stream. The driver must produce the same samples: the same
//    count, the same order, bit-identical angles, the same plausibility
//    verdicts. The frames it received (both runs log them) must be the same.
//
// Timestamps are not compared: a sample's stamp is the kernel's receive time
// of that run (canplayer reproduces the recorded gaps, but on another clock
// and with its own sleep jitter; the transport puts the kernel's stamp on the
// caller's clock, which under UML moves a stamp by some µs either way). The
// test prints the recorded and replayed spans from the third sample to the
// last, for the reader; it asserts nothing on time.
//
// So that every decoded sample is seen, the driver's socket is wrapped in
// OneFramePerCall: each drain hands the driver at most one frame, so each
// read() decodes at most one position value and returns it. The driver's
// code is unchanged; without the wrapper a read() returns only the newest of
// the frames queued since the previous one, and which ones are skipped would
// depend on the timing of each run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <limits>
#include <thread>
#include <vector>

#include "craned/drivers/canopen/bus_factory.hpp"
#include "craned/drivers/canopen/can_log.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"
#include "craned/drivers/canopen/socketcan.hpp"
#include "uml_support.hpp"

namespace craned::drivers::canopen {
namespace {

/// At most one received frame per distinct `now` (see the header comment).
class OneFramePerCall final : public CanBus {
 public:
  explicit OneFramePerCall(std::unique_ptr<CanBus> inner) : inner_(std::move(inner)) {}
  TxStatus send(const CanFrame& f) override { return inner_->send(f); }
  RxStatus receive(TimeNs now, CanFrame& out) override {
    if (now == last_now_) return RxStatus::kEmpty;
    const RxStatus st = inner_->receive(now, out);
    if (st == RxStatus::kFrame) last_now_ = now;
    return st;
  }
  bool wait_readable(TimeNs timeout_ns) override { return inner_->wait_readable(timeout_ns); }
  const BusCounters& counters() const override { return inner_->counters(); }

 private:
  std::unique_ptr<CanBus> inner_;
  TimeNs last_now_ = std::numeric_limits<TimeNs>::min();
};

DriverEnvironment one_frame_environment() {
  BusFactory socketcan = socketcan_factory();
  return {[socketcan](const std::string& i, std::span<const std::uint16_t> ids) {
            return std::unique_ptr<CanBus>(std::make_unique<OneFramePerCall>(socketcan(i, ids)));
          },
          monotonic_now_ns, 0.05};
}

struct Sample {
  std::uint32_t sequence = 0;
  double theta_rad = 0.0;
  bool valid = false;
  TimeNs stamp_ns = 0;
};

std::string log_dir() {
  const char* d = std::getenv("CRANED_UML_LOG_DIR");
  return d ? d : "/tmp";
}

void configure(Cia406Encoder& enc, const std::string& can_log) {
  enc.configure(
      DriverParameters::from_text(encoder_yaml() + "can_log: " + can_log + "\n", "replay.yaml"));
}

/// Reads every 2 ms until `done()`; keeps each new sample.
template <typename Done>
void collect(Cia406Encoder& enc, std::vector<Sample>& out, Done&& done) {
  std::uint32_t last = out.empty() ? 0 : out.back().sequence;
  while (!done()) {
    const SwingSample s = enc.read(monotonic_now_ns());
    if (s.header.sequence != last && s.header.sequence != 0) {
      last = s.header.sequence;
      out.push_back({s.header.sequence, s.theta_rad, s.header.valid, s.header.stamp_ns});
    }
    sleep_ms(2);
  }
}

/// The frames the driver received (the encoder's COB-IDs) in a candump log.
std::vector<CanLogRecord> received_frames(const std::string& path) {
  std::vector<CanLogRecord> out;
  for (const CandumpLine& l : read_candump_log(path)) {
    const std::uint32_t id = l.record.can_id;
    if (id == 0x182 || id == 0x082 || id == 0x582) out.push_back(l.record);
  }
  return out;
}

pid_t start_canplayer(const std::string& log) {
  const char* env = std::getenv("CRANED_CANPLAYER");
  std::string bin = env ? env : "canplayer";
  std::string in = log;
  const pid_t pid = fork();
  if (pid == 0) {
    std::string flag = "-I";
    char* argv[] = {bin.data(), flag.data(), in.data(), nullptr};
    execvp(bin.c_str(), argv);
    _exit(127);
  }
  return pid;
}

TEST(CanReplay, CanplayerMakesTheEncoderDriverProduceTheSameSamples) {
  const std::string log1 = log_dir() + "/encoder-recorded.log";
  const std::string log2 = log_dir() + "/encoder-replayed.log";
  std::vector<Sample> recorded;
  std::uint64_t recorded_decoded = 0;
  std::uint64_t recorded_implausible = 0;

  // 1. Recording, against crane-drive-sim.
  {
    DriveSim sim;
    ASSERT_TRUE(sim.booted()) << "crane-drive-sim did not start";
    Cia406Encoder enc(one_frame_environment());
    configure(enc, log1);
    const Result r = enc.activate(monotonic_now_ns());
    ASSERT_TRUE(r.ok) << r.message;
    const TimeNs end = monotonic_now_ns() + 2000 * kMs;
    collect(enc, recorded, [&] { return monotonic_now_ns() >= end; });
    recorded_decoded = enc.counters().samples;
    recorded_implausible = enc.counters().implausible;
    enc.deactivate(monotonic_now_ns());
  }  // the simulator stops here: in the replay only canplayer talks
  sleep_ms(100);
  ASSERT_GE(recorded.size(), 50U) << "the simulated encoder did not stream (10 ms TPDO1)";
  double lo = recorded.front().theta_rad, hi = lo;
  for (const Sample& s : recorded) {
    lo = std::min(lo, s.theta_rad);
    hi = std::max(hi, s.theta_rad);
  }
  EXPECT_GT(hi - lo, 1e-3) << "the recorded angle should move (the simulated pendulum swings)";

  // 2. Replay with canplayer.
  std::vector<Sample> replayed;
  std::uint64_t replayed_decoded = 0;
  std::uint64_t replayed_implausible = 0;
  {
    SocketCanOptions mo;
    const std::uint16_t nmt[] = {0x000};
    mo.rx_ids = nmt;
    mo.error_frames = false;
    auto monitor = SocketCanBus::open(iface(), mo);
    Cia406Encoder enc(one_frame_environment());
    configure(enc, log2);
    Result activated = Result::failure("activate did not return");
    std::thread starter([&] { activated = enc.activate(monotonic_now_ns()); });
    // canplayer starts when the driver's first frame is on the wire: its
    // NMT pre-operational (the first line of the recorded log, too).
    bool seen = false;
    const TimeNs wait_end = monotonic_now_ns() + 5000 * kMs;
    CanFrame f;
    while (!seen && monotonic_now_ns() < wait_end) {
      if (monitor->receive(monotonic_now_ns(), f) == RxStatus::kFrame) {
        seen = f.len == 2 && f.data[0] == 0x80 && f.data[1] == 2;
      } else {
        monitor->wait_readable(5 * kMs);
      }
    }
    const pid_t player = seen ? start_canplayer(log1) : -1;
    starter.join();
    ASSERT_TRUE(seen) << "the driver's NMT pre-operational never came";
    ASSERT_GT(player, 0);
    ASSERT_TRUE(activated.ok) << activated.message;
    int status = 0;
    bool player_done = false;
    TimeNs last_new = monotonic_now_ns();
    std::size_t last_count = 0;
    const TimeNs hard_end = monotonic_now_ns() + 30'000 * kMs;
    collect(enc, replayed, [&] {
      const TimeNs now = monotonic_now_ns();
      if (!player_done && waitpid(player, &status, WNOHANG) == player) player_done = true;
      if (replayed.size() != last_count) {
        last_count = replayed.size();
        last_new = now;
      }
      // Done when canplayer has finished and nothing new came for 300 ms.
      return (player_done && now - last_new > 300 * kMs) || now > hard_end;
    });
    if (!player_done) {
      kill(player, SIGTERM);
      waitpid(player, &status, 0);
    }
    EXPECT_TRUE(player_done) << "canplayer did not finish within 30 s";
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "canplayer failed (status " << status << "; 127: not found)";
    replayed_decoded = enc.counters().samples;
    replayed_implausible = enc.counters().implausible;
    ASSERT_TRUE(enc.can_log_counters().has_value());
    EXPECT_EQ(enc.can_log_counters()->dropped, 0U);
    enc.deactivate(monotonic_now_ns());
  }

  // The same samples: count, order, angles, verdicts.
  EXPECT_EQ(replayed_decoded, recorded_decoded) << "position values decoded";
  EXPECT_EQ(replayed_implausible, recorded_implausible);
  const auto from_third = [](const std::vector<Sample>& v) {
    // Samples 1 and 2 are decoded inside activate() (it waits for two); the
    // loop sees every later one. They are compared through the logs below.
    std::vector<Sample> out;
    for (const Sample& s : v) {
      if (s.sequence >= 3) out.push_back(s);
    }
    return out;
  };
  const std::vector<Sample> a = from_third(recorded);
  const std::vector<Sample> b = from_third(replayed);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.front().sequence, 3U) << "every sample after activate was seen";
  EXPECT_EQ(a.back().sequence, recorded_decoded) << "every sample after activate was seen";
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].sequence, b[i].sequence) << "sample " << i;
    ASSERT_EQ(a[i].theta_rad, b[i].theta_rad) << "sample " << i << " (bit-identical angle)";
    ASSERT_EQ(a[i].valid, b[i].valid) << "sample " << i;
  }
  // The frames the driver received, in both runs' logs: identical.
  const auto rx1 = received_frames(log1);
  const auto rx2 = received_frames(log2);
  ASSERT_EQ(rx1.size(), rx2.size());
  for (std::size_t i = 0; i < rx1.size(); ++i) {
    ASSERT_EQ(rx1[i].can_id, rx2[i].can_id) << "frame " << i;
    ASSERT_EQ(rx1[i].len, rx2[i].len) << "frame " << i;
    ASSERT_EQ(rx1[i].data, rx2[i].data) << "frame " << i;
  }
  std::printf(
      "[ info ] %llu samples (%zu seen by read), angle %.5f..%.5f rad; span recorded %.3f s, "
      "replayed %.3f s; %zu received frames identical\n",
      static_cast<unsigned long long>(recorded_decoded), a.size(), lo, hi,
      1e-9 * static_cast<double>(a.back().stamp_ns - a.front().stamp_ns),
      1e-9 * static_cast<double>(b.back().stamp_ns - b.front().stamp_ns), rx1.size());
}

}  // namespace
}  // namespace craned::drivers::canopen
