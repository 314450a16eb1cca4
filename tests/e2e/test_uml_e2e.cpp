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
//    A failed run in which the guest stalled (kStallUs) while the trolley
//    moved is reported, not judged, and run again (kScenarioAttempts); a
//    failed run without such a stall fails at once.
// 2. One run per injected drive fault (emcy, fault-state, lost-heartbeat,
//    silence, bus-off): craned ends in FAULT, and the drive, asked while
//    craned still runs, is not operation enabled.
// 3. DDS: craned with DDS on (a copy of config/craned-hw.yaml on domain 98,
//    Cyclone on loopback only) is seen by crane-monitor --once --json and
//    stopped by crane-cmd stop: it brakes on the command, well before the
//    person's decision (~3.3 s), ends IDLE, exits 0, the drive disabled.
// 4. A stalled craned (SIGSTOP while the trolley moves towards the person,
//    then SIGCONT): for a stall longer than the drive's timeouts
//    (craned-hw.yaml: RPDO 1000 ms, heartbeat consumer 1000 ms), the drive
//    quick-stops by itself on its ramp and sends its EMCY, without craned;
//    no collision (the plant's true state); craned, resumed, ends in a
//    defined state with the drive not enabled (printed as [ info ]).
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
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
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

/// config/craned-hw.yaml runs with DDS Security from /etc/craned/security:
/// here a copy whose security files are made at test time (tools/craned-pki:
/// craned.crane-1, an operator and a monitor) in log_dir()/uml-pki, next to
/// the files it names. Made once per process.
std::string uml_pki() {
  return log_dir() + "/uml-pki";
}

std::string hw_config() {
  static const std::string path = [] {
    namespace fs = std::filesystem;
    const std::string dir = log_dir() + "/hw-config", pki = uml_pki();
    fs::create_directories(dir);
    fs::remove_all(pki);
    const std::string tool = kSrc + "/tools/craned-pki ";
    for (const std::string& step :
         {"init " + pki, "daemon " + pki + " crane-1", "operator " + pki + " operator crane-1",
          "monitor " + pki + " monitor"}) {
      if (std::system((tool + step + " >/dev/null 2>&1").c_str()) != 0) {
        ADD_FAILURE() << "craned-pki " << step << " failed";
      }
    }
    std::ifstream in(kHwConfig);
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    const std::string from = "/etc/craned/security/", to = pki + "/craned.crane-1/";
    for (auto at = yaml.find(from); at != std::string::npos; at = yaml.find(from, at + to.size())) {
      yaml.replace(at, from.size(), to);
    }
    // The shipped file starts latched (no startup section); this bench run
    // arms itself and drives the paper's scenario, as config/craned.yaml does.
    yaml += "\nstartup:\n  armed: true\n  goto_m: 1.8\n";
    std::ofstream(dir + "/craned-hw.yaml") << yaml;
    for (const char* f : {"crane.yaml", "safe-distance.yaml", "cyclonedds.xml"}) {
      fs::copy_file(kSrc + "/config/" + f, dir + "/" + f, fs::copy_options::overwrite_existing);
    }
    return dir + "/craned-hw.yaml";
  }();
  return path;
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
  pid_t pid() const { return pid_; }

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
        std::vector<std::string>{kBin + "/sick-sim", "--port", "2111", "--craned-world", kSimConfig,
                                 "--follow-udp", std::to_string(kUdpPort),
                                 // the sim range_scanner of config/craned.yaml
                                 "--fov-deg", "180", "--resolution-deg", "0.5", "--frequency-hz",
                                 "25", "--range-max-m", "20", "--noise-m", "0.003", "--seed", "2"},
        tag + "-sick-sim");
    EXPECT_TRUE(lidar->wait_output("\"event\":\"listening\"", 10.0))
        << "sick-sim did not listen: " << lidar->err();
    std::vector<std::string> args = {
        kBin + "/crane-drive-sim", "--iface", "vcan0", "--drive-node", "1", "--encoder-node", "2",
        "--crane",
        kSrc + "/config/crane.yaml",  // craned-hw.yaml's crane_config
        // the drive and encoder of config/craned-hw.yaml
        "--drum-radius-m", "0.05", "--gear-ratio", "10", "--rated-torque-nm", "0.5",
        "--counts-per-motor-rev", "4096", "--encoder-steps", "65536", "--encoder-zero", "1000",
        "--state-udp", std::to_string(kUdpPort), "--status-period", "0.02"};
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
                                   const std::string& config = hw_config(),
                                   const char* clock = "real", bool dds = false) {
  const std::string dir = log_dir();
  ::unlink((dir + "/" + tag + ".json").c_str());
  ::unlink((dir + "/" + tag + ".csv").c_str());
  std::vector<std::string> args{kBin + "/craned",
                                "--config",
                                config,
                                "--clock",
                                clock,
                                "--duration",
                                std::to_string(duration_s),
                                "--summary",
                                dir + "/" + tag + ".json",
                                "--log",
                                dir + "/" + tag + ".csv"};
  if (!dds) args.push_back("--no-dds");
  return std::make_unique<Proc>(args, tag + "-craned");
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

// A guest stall: the host did not run the UML kernel (every process in it,
// craned, crane-drive-sim and its plant) for this long while the trolley
// moved. No 20 Hz loop keeps a swing limit through 100-400 ms without a
// cycle (the drive holds the last force meanwhile), and craned reacts as
// designed (stale streams: FAULT, quick stop), but the run no longer says
// anything about the control. Measured on a loaded host (load 3.7-4.1):
// wake-up 60-420 ms late, samples 120-380 ms old; quiet: below 20 ms.
constexpr double kStallUs = 40'000.0;
constexpr double kStallAgeMs = 60.0;
constexpr int kScenarioAttempts = 3;

/// The longest stall while the trolley moved (MOVING or BRAKING), us: the
/// cycle's wake-up latency or its samples' age, whichever shows it; and
/// infinity when the loop faulted on overruns in a row (fault flag 64).
double disturbance_us(const std::string& csv) {
  for (const std::string& f : csv_column(csv, "fault_flags")) {
    if ((std::stoul(f) & 64u) != 0) return std::numeric_limits<double>::infinity();
  }
  const auto modes = csv_column(csv, "mode");
  const auto latency = csv_column(csv, "latency_us");
  const auto drive_age = csv_column(csv, "drive_age_ms");
  const auto swing_age = csv_column(csv, "swing_age_ms");
  double worst = 0.0;
  for (std::size_t i = 0;
       i < modes.size() && i < latency.size() && i < drive_age.size() && i < swing_age.size();
       ++i) {
    // Cycle 0's wake-up is late by craned's start-up, before anything moves.
    if (i == 0 || (modes[i] != "MOVING" && modes[i] != "BRAKING")) continue;
    const double age_ms = std::max(std::stod(drive_age[i]), std::stod(swing_age[i]));
    const double age_us = age_ms > kStallAgeMs ? age_ms * 1e3 : 0.0;
    worst = std::max({worst, std::stod(latency[i]), age_us});
  }
  return worst;
}

/// check(ok, what): records `what` in `problems` unless ok; returns ok.
auto checker(std::vector<std::string>& problems) {
  return [&problems](bool ok, const std::string& what) {
    if (!ok) problems.push_back(what);
    return ok;
  };
}

/// Runs `attempt(tag, &disturbance_us)` until it passes; a failed run is
/// judged (ADD_FAILURE per problem) unless the guest was disturbed
/// (disturbance_us > kStallUs): then it is reported and run again, up to
/// kScenarioAttempts times.
template <class Attempt>
void judge_with_retries(const std::string& name, Attempt&& attempt) {
  for (int i = 1; i <= kScenarioAttempts; ++i) {
    const std::string tag = i == 1 ? name : name + "-" + std::to_string(i);
    double stall_us = 0.0;
    const std::vector<std::string> problems = attempt(tag, &stall_us);
    if (problems.empty()) return;
    if (stall_us <= kStallUs) {
      for (const std::string& p : problems) ADD_FAILURE() << tag << ": " << p;
      return;
    }
    std::printf(
        "[ warn ] %s: the guest stalled %.0f ms while the trolley moved (or overran "
        "its cycles in a row); not judged:\n",
        tag.c_str(), stall_us * 1e-3);
    for (const std::string& p : problems) std::printf("[ warn ]   %s\n", p.c_str());
  }
  FAIL() << "all " << kScenarioAttempts << " " << name << " runs were disturbed by guest stalls"
         << " above " << kStallUs * 1e-3
         << " ms while the trolley moved: the host is too loaded to judge the control";
}

struct Reference {
  double decision_s = 0.0;  // from the first cycle
  double stop_m = 0.0;
  std::string json;
};

/// One run of the paper's scenario on the hardware drivers, judged against
/// the simulated drivers' `ref`. Returns what is wrong (empty: passed) and,
/// in `stall_us`, the longest guest stall while the trolley moved.
std::vector<std::string> hardware_scenario(const std::string& tag, const Reference& ref,
                                           double* stall_us) {
  std::vector<std::string> problems;
  const auto check = checker(problems);
  *stall_us = 0.0;
  Devices dev(tag);
  auto craned = start_craned(tag, 10.0);
  const auto rc = craned->wait(40.0);
  if (!check(rc.has_value(), "craned did not stop after --duration 10")) return problems;
  check(*rc == 0, "craned exited " + std::to_string(*rc) + ": " + craned->err());
  const std::string json = read_file(log_dir() + "/" + tag + ".json");
  if (!check(!json.empty(), "no summary: " + craned->err())) return problems;
  const std::string csv = read_file(log_dir() + "/" + tag + ".csv");
  *stall_us = disturbance_us(csv);
  const auto modes = csv_column(csv, "mode");
  if (!check(modes.size() > 150U, "fewer than 7.5 s of cycles logged")) return problems;

  // craned's own figures (estimated state, tracked obstacle).
  const auto brake = json_number(json, "brake_time_s");
  const auto stop = json_number(json, "stop_position_m");
  const auto collision = json_number(json, "collision");
  const auto swing = json_number(json, "max_swing_rad");
  if (!check(brake && stop && collision && swing, "no braking decision or no figures: " + json))
    return problems;
  check(*collision == 0.0, "collision: " + json);
  check(*stop < kPersonFaceM, "stopped at the person: " + json);
  check(*swing <= kSwingBoundRad,
        "max_swing_rad above " + std::to_string(kSwingBoundRad) + ": " + json);
  const std::string final = final_mode(csv, 10.0);
  check(final == "HOLDING",
        "final mode (before the stop at --duration) " + final + ", not HOLDING");
  check(std::count(modes.begin(), modes.end(), "FAULT") == 0, "FAULT cycles");
  check(std::count(modes.begin(), modes.end(), "BRAKING") > 0, "never braked");
  // Against the sim drivers: never later, never farther (early is safe).
  // The decision's time from the first cycle: with real time the first
  // release is late by craned's start-up jitter (t_s counts from the loop's start).
  const auto t0 = csv_column(csv, "t_s");
  if (!check(!t0.empty(), "no t_s column")) return problems;
  const double decision = *brake - std::stod(t0.front());
  check(decision <= ref.decision_s + kBrakeTolS,
        "braked later than with the sim drivers: " + ref.json + "\nhw: " + json);
  check(*stop <= ref.stop_m + kStopTolM,
        "stopped farther than with the sim drivers: " + ref.json + "\nhw: " + json);

  // The plant's truth (crane-drive-sim): no collision, swing within bounds.
  check(drive_state(*dev.drive) != "operation enabled", "craned did not disable the drive at exit");
  const Truth t = truth(dev.drive->out());
  if (!check(t.samples > 200, "too few status events from crane-drive-sim")) return problems;
  check(t.max_front_m < kPersonFaceM, "the payload reached the person (true state)");
  check(t.max_abs_theta <= kTrueSwingBoundRad, "true swing between the cycles " +
                                                   std::to_string(t.max_abs_theta) + " rad above " +
                                                   std::to_string(kTrueSwingBoundRad));
  check(std::abs(t.last_x - *stop) <= 0.03,
        "craned's stop position vs the plant's: " + std::to_string(*stop) + " vs " +
            std::to_string(t.last_x));
  std::printf(
      "[ info ] %s: sim drivers: decision %.3f s after the first cycle, stop %.4f m | hw drivers: "
      "decision %.3f s, stop %.4f m, max swing %.5f rad (true %.5f), true front max %.4f m, "
      "cycles %zu, longest stall in motion %.1f ms\n",
      tag.c_str(), ref.decision_s, ref.stop_m, decision, *stop, *swing, t.max_abs_theta,
      t.max_front_m, modes.size(), *stall_us * 1e-3);
  std::printf("[ info ] summary: %s\n", json.c_str());
  return problems;
}

TEST(UmlE2e, PaperScenarioOnTheHardwareDrivers) {
  // The reference: the same scenario on the simulated drivers.
  auto ref_proc = start_craned("ref-sim", 10.0, kSimConfig, "sim");
  const auto ref_rc = ref_proc->wait(60.0);
  ASSERT_TRUE(ref_rc.has_value()) << "craned --clock sim did not finish";
  ASSERT_EQ(*ref_rc, 0) << ref_proc->err();
  Reference ref;
  ref.json = read_file(log_dir() + "/ref-sim.json");
  const auto ref_stop = json_number(ref.json, "stop_position_m");
  const auto ref_brake = json_number(ref.json, "brake_time_s");
  ASSERT_TRUE(ref_stop && ref_brake) << ref.json;
  const auto ref_t0 = csv_column(read_file(log_dir() + "/ref-sim.csv"), "t_s");
  ASSERT_FALSE(ref_t0.empty());
  ref.decision_s = *ref_brake - std::stod(ref_t0.front());
  ref.stop_m = *ref_stop;

  judge_with_retries("scenario", [&ref](const std::string& tag, double* stall_us) {
    return hardware_scenario(tag, ref, stall_us);
  });
}

// craned WITH DDS on the hardware drivers: crane-monitor sees it, crane-cmd
// stops it. A copy of config/craned-hw.yaml on DDS domain 98, next to the
// files it names (the learned model, the loopback-only Cyclone config).
std::vector<std::string> dds_run(const std::string& tag, double* stall_us) {
  namespace fs = std::filesystem;
  std::vector<std::string> problems;
  const auto check = checker(problems);
  *stall_us = 0.0;
  const std::string dir = log_dir() + "/dds-config";
  fs::create_directories(dir);
  std::string yaml = read_file(hw_config());
  const std::string from = "domain_id: 0";
  if (!check(yaml.find(from) != std::string::npos, "craned-hw.yaml has no 'domain_id: 0'"))
    return problems;
  yaml.replace(yaml.find(from), from.size(), "domain_id: 98");
  std::ofstream(dir + "/craned-hw.yaml") << yaml;
  for (const char* f : {"crane.yaml", "safe-distance.yaml", "cyclonedds.xml"}) {
    fs::copy_file(kSrc + "/config/" + f, dir + "/" + f, fs::copy_options::overwrite_existing);
  }
  // DDS Security: the monitor and the operator of uml_pki().
  auto tool = [&](const char* name, std::vector<std::string> args) {
    const std::string identity = std::string(name) == "crane-cmd" ? "operator" : "monitor";
    std::vector<std::string> argv{kBin + "/" + name,
                                  "--domain",
                                  "98",
                                  "--dds-config",
                                  dir + "/cyclonedds.xml",
                                  "--security",
                                  uml_pki() + "/" + identity};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<Proc>(argv, tag + "-" + name);
  };

  Devices dev(tag);
  auto craned = start_craned(tag, 7.0, dir + "/craned-hw.yaml", "real", true);
  // A state sample while it moves towards the person (the timeout covers
  // craned's start-up: activating the drive takes a few seconds in UML, and
  // with DDS Security the handshake and dds.duplicate_check_s come first).
  auto monitor = tool("crane-monitor", {"--once", "--json", "--timeout", "40"});
  const auto mon_rc = monitor->wait(50.0);
  if (!check(mon_rc.has_value(), "crane-monitor did not exit")) return problems;
  if (!check(*mon_rc == 0,
             "no craned/state sample over DDS: " + monitor->err() + "\ncraned: " + craned->err()))
    return problems;
  const std::string sample = monitor->out();
  check(sample.find("\"crane_id\":\"crane-1\"") != std::string::npos, "sample: " + sample);
  check(sample.find("\"mode\":\"MOVING\"") != std::string::npos, "sample not MOVING: " + sample);
  const auto sample_cycle = json_number(sample, "cycle");
  const auto sample_stamp = json_number(sample, "stamp_ns");
  if (!check(sample_cycle && sample_stamp, "sample: " + sample)) return problems;

  // STOP, while the trolley still moves towards the person, from the
  // operator's certificate (its sender is the certificate's CN).
  auto cmd = tool("crane-cmd", {"--timeout", "15", "stop"});  // with the handshake
  const auto cmd_rc = cmd->wait(25.0);
  if (!check(cmd_rc.has_value(), "crane-cmd did not exit")) return problems;
  const std::string answer = cmd->out();
  if (!check(*cmd_rc == 0,
             "stop not applied: " + answer + cmd->err() + "\ncraned: " + craned->err())) {
    // The loop's verdict is honest: a STOP refused because a guest stall
    // latched a FAULT is a disturbed run (retried), not a failed one.
    if (craned->wait(40.0)) *stall_us = disturbance_us(read_file(log_dir() + "/" + tag + ".csv"));
    return problems;
  }
  check(answer.find("\"kind\":\"COMMAND_APPLIED\"") != std::string::npos, "answer: " + answer);
  check(answer.find("\"command_sender\":\"operator\"") != std::string::npos, "answer: " + answer);
  const auto accept_stamp = json_number(answer, "stamp_ns");
  if (!check(accept_stamp.has_value(), "answer: " + answer)) return problems;

  const auto rc = craned->wait(40.0);
  if (!check(rc.has_value(), "craned did not stop after --duration")) return problems;
  check(*rc == 0, "craned exited " + std::to_string(*rc) + ": " + craned->err());
  check(drive_state(*dev.drive) != "operation enabled", "craned did not disable the drive at exit");

  const std::string json = read_file(log_dir() + "/" + tag + ".json");
  if (!check(!json.empty(), "no summary: " + craned->err())) return problems;
  const std::string csv = read_file(log_dir() + "/" + tag + ".csv");
  *stall_us = disturbance_us(csv);
  const auto t = csv_column(csv, "t_s");
  const auto cycles = csv_column(csv, "cycle");
  const auto modes = csv_column(csv, "mode");
  if (!check(!t.empty() && cycles.size() == t.size() && modes.size() == t.size(), "bad CSV"))
    return problems;
  // The accept on the loop's time axis (the CSV's t_s): the state sample's
  // stamp is its cycle's time, both on the guest's CLOCK_MONOTONIC.
  std::optional<double> sample_t, braking_t;
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    if (std::stod(cycles[i]) == *sample_cycle) sample_t = std::stod(t[i]);
    if (!braking_t && modes[i] == "BRAKING") braking_t = std::stod(t[i]);
  }
  if (!check(sample_t.has_value(), "the sample's cycle is not in the CSV: " + sample) ||
      !check(braking_t.has_value(), "never braked"))
    return problems;
  const double accept_t = *sample_t + (*accept_stamp - *sample_stamp) * 1e-9;
  check(*braking_t >= accept_t - 0.05, "braked before the STOP: not on the command");
  check(*braking_t <= accept_t + 1.0, "braked more than 1 s after the accepted STOP");
  const auto brake = json_number(json, "brake_time_s");
  const auto stop = json_number(json, "stop_position_m");
  const auto collision = json_number(json, "collision");
  if (!check(brake && stop && collision, "summary: " + json)) return problems;
  const double decision = *brake - std::stod(t.front());
  check(decision < 3.0, "decision not before the person's (~3.3 s): " + json);
  check(*stop < 0.8, "stopped beyond 0.8 m: " + json);
  check(*collision == 0.0, "collision: " + json);
  check(std::count(modes.begin(), modes.end(), "FAULT") == 0, "FAULT cycles");
  const std::string final = final_mode(csv, 7.0);
  check(final == "IDLE",
        "final mode " + final + ": a STOP ends IDLE (a brake for the person: HOLDING)");
  std::printf(
      "[ info ] %s: STOP accepted at t=%.3f s, first BRAKING cycle at t=%.3f s, decision "
      "%.3f s after the first cycle, stop %.4f m\n[ info ] dds sample: %s[ info ] dds "
      "answer: %s",
      tag.c_str(), accept_t, *braking_t, decision, *stop, sample.c_str(), answer.c_str());
  return problems;
}

TEST(UmlE2e, MonitoredAndCommandedOverDdsOnTheHardwareDrivers) {
  judge_with_retries("dds", dds_run);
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
  EXPECT_TRUE(craned_alive)
      << "observed after craned's exit: proves nothing about its FAULT handling";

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
  std::printf(
      "[ info ] %s: craned final mode %s, fault_flags %s, drive %s (while craned ran), %s "
      "(after)\n",
      kind.c_str(), last_mode.c_str(), last_flags.c_str(), state.c_str(), final_state.c_str());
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

// ---------------------------------------------------------------- a stalled craned

/// The last status event's number `key` (crane-drive-sim), or nullopt.
std::optional<double> last_status(const std::string& jsonl, const std::string& key) {
  const auto pos = jsonl.rfind("\"event\":\"status\"");
  if (pos == std::string::npos) return std::nullopt;
  return json_number(jsonl, key, pos);
}

/// The t_s of the first line holding `needle` after `from`, or nullopt.
std::optional<double> event_time(const std::string& jsonl, const std::string& needle,
                                 std::size_t from = 0) {
  const auto pos = jsonl.find(needle, from);
  if (pos == std::string::npos) return std::nullopt;
  const auto line = jsonl.rfind('\n', pos);
  return json_number(jsonl, "t_s", line == std::string::npos ? 0 : line);
}

class UmlE2eStall : public ::testing::TestWithParam<double> {};

TEST_P(UmlE2eStall, TheDriveStopsByItselfWhileCranedIsStopped) {
  const double stall_s = GetParam();
  const std::string tag = "stall-" + std::to_string(static_cast<int>(stall_s * 1000)) + "ms";
  // craned-hw.yaml: rpdo_timeout_ms and drive_consumer_timeout_ms.
  constexpr double kDriveTimeoutS = 1.0;
  Devices dev(tag);
  auto craned = start_craned(tag, 14.0);
  // Moving towards the person, at speed (the plant's true state).
  bool moving = false;
  for (int i = 0; i < 3000 && !moving && craned->running(); ++i) {
    const std::string out = dev.drive->out();
    moving = last_status(out, "v_mps").value_or(0.0) >= 0.2 &&
             out.find("\"state\":\"operation enabled\"") != std::string::npos;
    if (!moving) sleep_ms(10);
  }
  ASSERT_TRUE(moving) << "the trolley never reached 0.2 m/s: " << craned->err();
  const std::size_t mark = dev.drive->out().size();
  const double x_stall = last_status(dev.drive->out(), "x_m").value_or(-1.0);
  ASSERT_EQ(kill(craned->pid(), SIGSTOP), 0);
  sleep_ms(static_cast<int>(stall_s * 1000));
  // Still stopped: what did the drive do meanwhile, on its own?
  const std::string during = dev.drive->out().substr(mark);
  const std::string state_during = drive_state(*dev.drive);
  ASSERT_EQ(kill(craned->pid(), SIGCONT), 0);

  const bool rpdo_timeout = during.find("\"event\":\"rpdo-timeout\"") != std::string::npos;
  const bool hb_timeout =
      during.find("\"event\":\"consumer-heartbeat-timeout\"") != std::string::npos;
  const bool emcy = during.find("\"code\":\"0x8250\"") != std::string::npos ||
                    during.find("\"code\":\"0x8130\"") != std::string::npos;
  const bool quick_stop = during.find("\"state\":\"quick stop active\"") != std::string::npos;
  const auto t_first = event_time(during, "\"event\":\"status\"");
  const auto t_trip = event_time(during, "timeout\"");
  if (stall_s > kDriveTimeoutS + 0.3) {
    EXPECT_TRUE(rpdo_timeout || hb_timeout) << tag << ": the drive did not notice: " << during;
    EXPECT_TRUE(emcy) << tag << ": no EMCY 0x8250 / 0x8130";
    EXPECT_TRUE(quick_stop) << tag << ": no quick stop (0x6007 = 3)";
    EXPECT_NE(state_during, "operation enabled") << tag;
  } else {
    // Shorter than the drive's timeouts: the drive does nothing by itself.
    EXPECT_FALSE(rpdo_timeout || hb_timeout) << tag << ": tripped on a short stall";
  }

  const auto rc = craned->wait(60.0);
  ASSERT_TRUE(rc.has_value()) << "craned did not stop after SIGCONT";
  const std::string csv = read_file(log_dir() + "/" + tag + ".csv");
  const std::string json = read_file(log_dir() + "/" + tag + ".json");
  std::string flags = "?";
  const std::string last_mode = final_mode(csv, 14.0, &flags);
  const auto modes = csv_column(csv, "mode");
  const std::string state_after = drive_state(*dev.drive);
  const Truth t = truth(dev.drive->out());
  EXPECT_LT(t.max_front_m, kPersonFaceM) << tag << ": the payload reached the person (true state)";
  EXPECT_NE(state_after, "operation enabled") << tag << ": after craned's exit";
  EXPECT_FALSE(json.empty()) << tag << ": no summary: " << craned->err();
  std::printf(
      "[ info ] %s: stall at x = %.3f m; drive during the stall: %s%s%s -> %s (trip %.2f s "
      "after the stall began); craned: exit %d, final mode %s (fault_flags %s), FAULT "
      "cycles %ld of %zu; drive after exit: %s; true front max %.3f m, last x %.3f m\n",
      tag.c_str(), x_stall, rpdo_timeout ? "rpdo-timeout " : "",
      hb_timeout ? "heartbeat-timeout " : "", emcy ? "EMCY" : "no EMCY", state_during.c_str(),
      t_trip && t_first ? *t_trip - *t_first : -1.0, *rc, last_mode.c_str(), flags.c_str(),
      static_cast<long>(std::count(modes.begin(), modes.end(), "FAULT")), modes.size(),
      state_after.c_str(), t.max_front_m, t.last_x);
  std::printf("[ info ] %s summary: %s\n", tag.c_str(), json.c_str());
}

INSTANTIATE_TEST_SUITE_P(Stalls, UmlE2eStall, ::testing::Values(0.3, 1.5, 5.0),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return "stall_" + std::to_string(static_cast<int>(i.param * 1000)) +
                                  "ms";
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
