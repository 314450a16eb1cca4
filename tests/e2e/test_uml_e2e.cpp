// End-to-end: craned on the hardware drivers (config/craned-hw.yaml) against
// the simulated devices, on real SocketCAN and real TCP. Needs vcan0, so it
// runs only inside the user-mode Linux kernel started by tools/uml/run-uml-tests
// (ctest: uml_e2e); the executable is not registered with ctest by itself.
//
// Each test starts
//   sick-sim        --port 2111 --craned-world config/craned.yaml --follow-udp P
//                   (the lidar on the trolley, in the sim drivers' world)
//   crane-drive-sim --iface vcan0 --state-udp P [--fault-at T --fault KIND]
//                   (the CiA 402 drive and CiA 406 encoder on the plant)
//   craned          --config config/craned-hw.yaml --clock real --duration D
// and reads craned's summary and CSV log and crane-drive-sim's JSON lines
// (its "status" events carry the plant's TRUE state, every 20 ms).
//
// 1. Scenario: the paper's (GOTO 1.8 m, a person's face at 1.2 m) ends as
//    with the simulated drivers: a braking decision, no collision (true
//    state), stop before the person, max swing <= 0.0205 rad, final mode
//    HOLDING; against `craned --config config/craned.yaml --clock sim` (run
//    first, inside the guest) the decision is no later than kBrakeTolS and
//    the stop no farther than kStopTolM (earlier is allowed: see below).
// 2. One run per injected drive fault (emcy, fault-state, lost-heartbeat,
//    silence, bus-off): craned ends in FAULT, and the drive, asked while
//    craned still runs, is not operation enabled.
//
// Real time under UML: a timeout only bounds waiting; nothing asserts how
// long something took. Every file a run leaves is in CRANED_UML_LOG_DIR.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::string kSrc = CRANED_SOURCE_DIR;
const std::string kBin = std::string(CRANED_BINARY_DIR) + "/bin";
const std::string kHwConfig = kSrc + "/config/craned-hw.yaml";
const std::string kSimConfig = kSrc + "/config/craned.yaml";
constexpr int kUdpPort = 17017;

// The paper's scenario (config/craned.yaml): the person's face, the crane.
constexpr double kPersonFaceM = 1.2;
constexpr double kRopeM = 1.6;
constexpr double kPayloadWidthM = 0.1;
// The swing: the bound for the simulated drivers, 0.0205 rad
// (theta_max + 2.5 %), holds on this path too, both for the swing craned
// measures at its cycles and for the plant's TRUE swing between the cycles
// (crane-drive-sim's status every 20 ms). Under UML a cycle's driver I/O takes
// 2-17 ms and the samples are 5-14 ms old, so without
// loop.delay_compensation the force lands that much after the state the MPC
// planned from, and runs peaked at 0.0201-0.0208 rad (docs/drivers.md).
constexpr double kSwingBoundRad = 0.0205;
constexpr double kTrueSwingBoundRad = 0.0205;
// Tolerances against the simulated-drivers run. Under UML the loop, the bus
// and the lidar run in real time on a shared host: the decision can fall a
// cycle or two (50 ms each) either way, and the lidar (25 Hz, sick-sim's own
// noise) and the CAN feedback (10 ms) are sampled at other instants than the
// sim drivers'. At 0.2-0.3 m/s two cycles are 2-3 cm of travel.
constexpr double kStopTolM = 0.05;
constexpr double kBrakeTolS = 0.25;  // 5 cycles

std::string log_dir() {
  const char* d = std::getenv("CRANED_UML_LOG_DIR");
  return d ? d : "/tmp";
}

void sleep_ms(int ms) {
  timespec ts{ms / 1000, (ms % 1000) * 1'000'000L};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A child process: stdout and stderr to files, stdin from a pipe.
class Proc {
 public:
  Proc(std::vector<std::string> args, const std::string& name) : name_(name) {
    out_ = log_dir() + "/" + name + ".out";
    err_ = log_dir() + "/" + name + ".err";
    ::unlink(out_.c_str());  // an older run's file must not pass for this one's
    ::unlink(err_.c_str());
    int in[2];
    if (pipe(in) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(in[0], STDIN_FILENO);
      close(in[1]);
      const int o = open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, STDOUT_FILENO);
      dup2(e, STDERR_FILENO);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(in[0]);
    stdin_ = in[1];
  }
  ~Proc() {
    stop();
    if (stdin_ >= 0) close(stdin_);
  }
  Proc(const Proc&) = delete;
  Proc& operator=(const Proc&) = delete;

  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      rc_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return true;
  }
  /// Waits up to `timeout_s` for the exit; the exit code, or nullopt.
  std::optional<int> wait(double timeout_s) {
    for (int i = 0; i < static_cast<int>(timeout_s * 100); ++i) {
      if (!running()) return rc_;
      sleep_ms(10);
    }
    return running() ? std::nullopt : std::optional<int>(rc_);
  }
  void stop() {
    if (running()) {
      kill(pid_, SIGTERM);
      if (!wait(5.0)) {
        kill(pid_, SIGKILL);
        wait(5.0);
      }
    }
  }
  void command(const std::string& line) {
    const std::string l = line + "\n";
    ASSERT_EQ(write(stdin_, l.data(), l.size()), static_cast<ssize_t>(l.size())) << name_;
  }
  std::string out() const { return read_file(out_); }
  std::string err() const { return read_file(err_); }
  bool wait_output(const std::string& needle, double timeout_s) const {
    for (int i = 0; i < static_cast<int>(timeout_s * 100); ++i) {
      if (out().find(needle) != std::string::npos) return true;
      sleep_ms(10);
    }
    return false;
  }
  const std::string& name() const { return name_; }

 private:
  std::string name_, out_, err_;
  pid_t pid_ = -1;
  int stdin_ = -1;
  int rc_ = -1;
};

/// A number (or true/false) of a flat JSON object; nullopt when missing or null.
std::optional<double> json_number(const std::string& json, const std::string& key,
                                  std::size_t from = 0) {
  const auto k = json.find("\"" + key + "\":", from);
  if (k == std::string::npos) return std::nullopt;
  std::size_t p = k + key.size() + 3;
  while (p < json.size() && json[p] == ' ') ++p;
  if (json.compare(p, 4, "true") == 0) return 1.0;
  if (json.compare(p, 5, "false") == 0) return 0.0;
  if (json.compare(p, 4, "null") == 0) return std::nullopt;
  try {
    return std::stod(json.substr(p, 32));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

/// One column of craned's CSV log, by header name.
std::vector<std::string> csv_column(const std::string& csv, const std::string& name) {
  std::vector<std::string> out;
  const auto rows = lines(csv);
  if (rows.empty()) return out;
  auto split = [](const std::string& row) {
    std::vector<std::string> cells;
    std::stringstream ss(row);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  };
  const auto header = split(rows[0]);
  std::size_t col = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) col = i;
  if (col == header.size()) return out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto cells = split(rows[r]);
    if (col < cells.size()) out.push_back(cells[col]);
  }
  return out;
}

/// The mode at the end of the run: of the last cycle before --duration ran
/// out (craned counts duration / 0.05 s cycles, then stops; the stop's own
/// cycles are IDLE). The fault_flags of the same cycle in `flags`.
std::string final_mode(const std::string& csv, double duration_s, std::string* flags = nullptr) {
  const auto modes = csv_column(csv, "mode");
  const auto cycles = csv_column(csv, "cycle");
  const auto f = csv_column(csv, "fault_flags");
  const auto last = static_cast<long>(std::lround(duration_s / 0.05));
  std::string mode = "no cycles";
  for (std::size_t i = 0; i < modes.size() && i < cycles.size(); ++i) {
    if (std::stol(cycles[i]) >= last) break;
    mode = modes[i];
    if (flags && i < f.size()) *flags = f[i];
  }
  return mode;
}

/// The "drive" field of the newest status event after asking for one.
std::string drive_state(Proc& sim) {
  const std::size_t before = sim.out().rfind("\"event\":\"status\"");
  sim.command("status");
  for (int i = 0; i < 200; ++i) {
    sleep_ms(10);
    const std::string text = sim.out();
    const auto pos = text.rfind("\"event\":\"status\"");
    if (pos == std::string::npos || (before != std::string::npos && pos <= before)) continue;
    const auto d = text.find("\"drive\":\"", pos);
    if (d == std::string::npos) continue;
    const auto start = d + 9;
    return text.substr(start, text.find('"', start) - start);
  }
  return "no status";
}

/// sick-sim and crane-drive-sim, up and coupled.
struct Devices {
  std::unique_ptr<Proc> lidar, drive;

  explicit Devices(const std::string& tag, const std::vector<std::string>& fault = {}) {
    lidar = std::make_unique<Proc>(
        std::vector<std::string>{kBin + "/sick-sim", "--port", "2111", "--craned-world",
                                 kSimConfig, "--follow-udp", std::to_string(kUdpPort),
                                 // the sim range_scanner of config/craned.yaml
                                 "--fov-deg", "180", "--resolution-deg", "0.5", "--frequency-hz",
                                 "25", "--range-max-m", "20", "--noise-m", "0.003", "--seed", "2"},
        tag + "-sick-sim");
    EXPECT_TRUE(lidar->wait_output("\"event\":\"listening\"", 10.0))
        << "sick-sim did not listen: " << lidar->err();
    std::vector<std::string> args = {kBin + "/crane-drive-sim",
                                     "--iface",
                                     "vcan0",
                                     "--drive-node",
                                     "1",
                                     "--encoder-node",
                                     "2",
                                     "--crane",
                                     kHwConfig,
                                     // the drive and encoder of config/craned-hw.yaml
                                     "--drum-radius-m",
                                     "0.05",
                                     "--gear-ratio",
                                     "10",
                                     "--rated-torque-nm",
                                     "0.5",
                                     "--counts-per-motor-rev",
                                     "4096",
                                     "--encoder-steps",
                                     "65536",
                                     "--encoder-zero",
                                     "1000",
                                     "--state-udp",
                                     std::to_string(kUdpPort),
                                     "--status-period",
                                     "0.02"};
    args.insert(args.end(), fault.begin(), fault.end());
    drive = std::make_unique<Proc>(args, tag + "-drive-sim");
    EXPECT_TRUE(drive->wait_output("\"node\":2,\"event\":\"boot-up\"", 10.0))
        << "crane-drive-sim did not boot: " << drive->err();
    EXPECT_TRUE(lidar->wait_output("\"event\":\"following\"", 10.0))
        << "sick-sim receives no trolley state from crane-drive-sim";
  }
  ~Devices() {
    drive->stop();  // drive first: it ends disabled anyway
    lidar->stop();
  }
};

std::unique_ptr<Proc> start_craned(const std::string& tag, double duration_s,
                                   const std::string& config = kHwConfig,
                                   const char* clock = "real") {
  const std::string dir = log_dir();
  ::unlink((dir + "/" + tag + ".json").c_str());
  ::unlink((dir + "/" + tag + ".csv").c_str());
  return std::make_unique<Proc>(
      std::vector<std::string>{kBin + "/craned", "--config", config, "--clock", clock,
                               "--duration", std::to_string(duration_s), "--summary",
                               dir + "/" + tag + ".json", "--log", dir + "/" + tag + ".csv",
                               "--no-dds"},
      tag + "-craned");
}

/// The plant's true state from crane-drive-sim's status events.
struct Truth {
  int samples = 0;
  double max_abs_theta = 0.0;
  double max_front_m = -1e9;  ///< x + l sin(theta) + w/2, the payload's front edge
  double last_x = 0.0;
};
Truth truth(const std::string& jsonl) {
  Truth t;
  for (const auto& l : lines(jsonl)) {
    if (l.find("\"event\":\"status\"") == std::string::npos) continue;
    const auto x = json_number(l, "x_m"), th = json_number(l, "theta_rad");
    if (!x || !th) continue;
    ++t.samples;
    t.max_abs_theta = std::max(t.max_abs_theta, std::abs(*th));
    t.max_front_m = std::max(t.max_front_m, *x + kRopeM * std::sin(*th) + kPayloadWidthM / 2);
    t.last_x = *x;
  }
  return t;
}

TEST(UmlE2e, PaperScenarioOnTheHardwareDrivers) {
  // The reference: the same scenario on the simulated drivers.
  auto ref = start_craned("ref-sim", 10.0, kSimConfig, "sim");
  const auto ref_rc = ref->wait(60.0);
  ASSERT_TRUE(ref_rc.has_value()) << "craned --clock sim did not finish";
  ASSERT_EQ(*ref_rc, 0) << ref->err();
  const std::string ref_json = read_file(log_dir() + "/ref-sim.json");
  const auto ref_stop = json_number(ref_json, "stop_position_m");
  const auto ref_brake = json_number(ref_json, "brake_time_s");
  ASSERT_TRUE(ref_stop && ref_brake) << ref_json;

  Devices dev("scenario");
  auto craned = start_craned("scenario", 10.0);
  const auto rc = craned->wait(40.0);
  ASSERT_TRUE(rc.has_value()) << "craned did not stop after --duration 10";
  EXPECT_EQ(*rc, 0) << craned->err();
  const std::string json = read_file(log_dir() + "/scenario.json");
  ASSERT_FALSE(json.empty()) << "no summary: " << craned->err();
  const std::string csv = read_file(log_dir() + "/scenario.csv");
  const auto modes = csv_column(csv, "mode");
  ASSERT_GT(modes.size(), 150U) << "fewer than 7.5 s of cycles logged";

  // craned's own figures (estimated state, tracked obstacle).
  const auto brake = json_number(json, "brake_time_s");
  const auto stop = json_number(json, "stop_position_m");
  const auto collision = json_number(json, "collision");
  const auto swing = json_number(json, "max_swing_rad");
  ASSERT_TRUE(brake.has_value()) << "no braking decision: " << json;
  ASSERT_TRUE(stop && collision && swing) << json;
  EXPECT_EQ(*collision, 0.0) << json;
  EXPECT_LT(*stop, kPersonFaceM) << json;
  EXPECT_LE(*swing, kSwingBoundRad) << json;
  EXPECT_EQ(final_mode(csv, 10.0), "HOLDING") << "final mode (before the stop at --duration)";
  EXPECT_EQ(std::count(modes.begin(), modes.end(), "FAULT"), 0) << "no FAULT cycle";
  EXPECT_GT(std::count(modes.begin(), modes.end(), "BRAKING"), 0) << "braked";
  // Against the sim drivers: never later, never farther. A guest stall (up
  // to ~0.5 s measured) can make craned brake EARLY: the drive's feedback is
  // then a cycle old while the lidar's newest scan is not, so the obstacle
  // seems to approach and the danger zone grows (measured: a decision at
  // 2.20 s instead of 3.30 s, stop at 0.59 m). Early is safe and allowed;
  // late or farther is a failure.
  // The decision's time from the first cycle: with real time the first
  // release is late by craned's start-up jitter (t_s counts from the loop's start).
  const auto t0 = csv_column(csv, "t_s");
  const auto ref_t0 = csv_column(read_file(log_dir() + "/ref-sim.csv"), "t_s");
  ASSERT_FALSE(t0.empty() || ref_t0.empty());
  const double decision = *brake - std::stod(t0.front());
  const double ref_decision = *ref_brake - std::stod(ref_t0.front());
  EXPECT_LE(decision, ref_decision + kBrakeTolS)
      << "braked later than with the sim drivers: " << ref_json << "\nhw: " << json;
  EXPECT_LE(*stop, *ref_stop + kStopTolM)
      << "stopped farther than with the sim drivers: " << ref_json << "\nhw: " << json;

  // The plant's truth (crane-drive-sim): no collision, swing within bounds.
  EXPECT_NE(drive_state(*dev.drive), "operation enabled") << "craned disables the drive at exit";
  const Truth t = truth(dev.drive->out());
  ASSERT_GT(t.samples, 200) << "too few status events from crane-drive-sim";
  EXPECT_LT(t.max_front_m, kPersonFaceM) << "the payload reached the person (true state)";
  EXPECT_LE(t.max_abs_theta, kTrueSwingBoundRad) << "true swing, between the cycles";
  EXPECT_NEAR(t.last_x, *stop, 0.03) << "craned's stop position vs the plant's";
  std::printf(
      "[ info ] sim drivers: decision %.3f s after the first cycle, stop %.4f m | hw drivers: "
      "decision %.3f s, stop %.4f m, max swing %.5f rad (true %.5f), true front max %.4f m, "
      "cycles %zu\n",
      ref_decision, *ref_stop, decision, *stop, *swing, t.max_abs_theta, t.max_front_m,
      modes.size());
  std::printf("[ info ] summary: %s\n", json.c_str());
}

class UmlE2eFault : public ::testing::TestWithParam<const char*> {};

TEST_P(UmlE2eFault, EndsInFaultWithTheDriveNotEnabled) {
  const std::string kind = GetParam();
  const std::string tag = "fault-" + kind;
  // The fault 1.5 s after craned enabled the drive (craned's start-up under
  // UML takes seconds: loading the learned model, locking memory).
  Devices dev(tag, {"--fault-at", "1.5", "--fault-after-enable", "--fault", kind});
  auto craned = start_craned(tag, 6.0);
  // craned must have enabled the drive before the fault.
  bool enabled = false;
  for (int i = 0; i < 1500 && !enabled; ++i) {
    enabled = dev.drive->out().find("\"state\":\"operation enabled\"") != std::string::npos;
    if (!enabled) sleep_ms(10);
  }
  ASSERT_TRUE(enabled) << "craned never enabled the drive: " << craned->err();
  ASSERT_TRUE(dev.drive->wait_output("\"event\":\"inject\",\"fault\":\"" + kind + "\"", 10.0))
      << "crane-drive-sim did not inject the fault: " << dev.drive->out();
  // While craned still runs: the drive must leave operation enabled (quick
  // stop, disable, or its own consumer of our heartbeat).
  std::string state;
  for (int i = 0; i < 60; ++i) {
    state = drive_state(*dev.drive);
    if (state != "operation enabled" && state != "quick stop active") break;
    sleep_ms(50);
  }
  const bool craned_alive = craned->running();
  EXPECT_NE(state, "operation enabled") << kind << ": the drive stayed enabled";
  EXPECT_TRUE(craned_alive) << "observed after craned's exit: proves nothing about its FAULT handling";

  const auto rc = craned->wait(30.0);
  ASSERT_TRUE(rc.has_value()) << "craned did not stop";
  EXPECT_EQ(*rc, 0) << craned->err();
  const std::string csv = read_file(log_dir() + "/" + tag + ".csv");
  const auto modes = csv_column(csv, "mode");
  ASSERT_FALSE(modes.empty()) << "no CSV log: " << craned->err();
  std::string last_flags = "?";
  const std::string last_mode = final_mode(csv, 6.0, &last_flags);
  EXPECT_EQ(last_mode, "FAULT") << kind << ": final mode";
  const auto flags = csv_column(csv, "fault_flags");
  ASSERT_FALSE(flags.empty());
  EXPECT_TRUE(std::any_of(flags.begin(), flags.end(), [](const auto& f) { return f != "0"; }))
      << kind << ": no cycle with fault flags";
  const std::string json = read_file(log_dir() + "/" + tag + ".json");
  ASSERT_FALSE(json.empty()) << "no summary";
  EXPECT_EQ(json_number(json, "collision").value_or(1.0), 0.0) << json;
  const std::string final_state = drive_state(*dev.drive);
  EXPECT_NE(final_state, "operation enabled") << kind << ": after craned's exit";
  std::printf("[ info ] %s: craned final mode %s, fault_flags %s, drive %s (while craned ran), %s (after)\n",
              kind.c_str(), last_mode.c_str(), last_flags.c_str(), state.c_str(),
              final_state.c_str());
}

INSTANTIATE_TEST_SUITE_P(Faults, UmlE2eFault,
                         ::testing::Values("emcy", "fault-state", "lost-heartbeat", "silence",
                                           "bus-off"),
                         [](const auto& p) {
                           std::string n = p.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // The guest's loopback (sick-sim's TCP, the UDP state) is down after boot.
  if (std::system("ip link set lo up") != 0) {
    std::fprintf(stderr, "e2e: cannot bring up lo\n");
    return 1;
  }
  return RUN_ALL_TESTS();
}
