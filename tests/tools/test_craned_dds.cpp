// craned running in real time as its own process, watched and commanded over
// DDS by crane-monitor and crane-cmd from other processes (issue "The daemon",
// done-when). Its own DDS domain (97) keeps it apart from the other tests.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kBin = std::string(CRANED_BINARY_DIR) + "/bin/";
const std::string kDir = std::string(CRANED_BINARY_DIR) + "/test_craned_dds";
const std::string kDds = " --domain 97 --dds-config " + kDir + "/cyclonedds.xml";

struct Output {
  int exit_code = -1;
  std::string text;
};

Output run(const std::string& cmd) {
  Output r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.text += buf.data();
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

double json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  const std::regex re("\"" + key + "\": *([-0-9.eE+]+)");
  return std::regex_search(json, m, re) ? std::stod(m[1]) : std::nan("");
}

/// craned.yaml with its DDS domain moved to 97, next to the files it names.
void write_config() {
  fs::create_directories(kDir);
  std::string yaml = read_file(std::string(CRANED_SOURCE_DIR) + "/config/craned.yaml");
  const std::string from = "domain_id: 0";
  ASSERT_NE(yaml.find(from), std::string::npos) << "config/craned.yaml has no 'domain_id: 0'";
  yaml.replace(yaml.find(from), from.size(), "domain_id: 97");
  std::ofstream(kDir + "/craned.yaml") << yaml;
  for (const char* f : {"crane.yaml", "safe-distance.yaml", "cyclonedds.xml"}) {
    fs::copy_file(std::string(CRANED_SOURCE_DIR) + "/config/" + f, kDir + "/" + f,
                  fs::copy_options::overwrite_existing);
  }
}

/// Polls `pred` every 50 ms for up to `limit`.
template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(50ms);
  }
  return pred();
}

TEST(CranedOverDds, MonitorSeesTheDaemonAndAStopCommandBrakesItEarly) {
  write_config();
  const std::string log = kDir + "/craned.log", summary = kDir + "/summary.json";
  fs::remove(log);
  fs::remove(summary);
  // The paper's scenario: left alone, craned brakes for the person at 3.25-3.5 s.
  ASSERT_EQ(std::system((kBin + "craned --config " + kDir + "/craned.yaml --clock real " +
                         "--duration 10 --summary " + summary + " >" + log + " 2>&1 &")
                            .c_str()),
            0);
  ASSERT_TRUE(eventually(
      [&] { return read_file(log).find("control loop running") != std::string::npos; }, 20s))
      << read_file(log);

  // From another process, a state sample within 2 s.
  const Output state = run(kBin + "crane-monitor" + kDds + " --once --json --timeout 2");
  ASSERT_EQ(state.exit_code, 0) << state.text;
  EXPECT_THAT(state.text, ::testing::HasSubstr("\"crane_id\":\"crane-1\""));
  EXPECT_THAT(state.text, ::testing::HasSubstr("\"mode\":\"MOVING\""));

  // A stop command is accepted and changes what the crane does.
  const Output stop = run(kBin + "crane-cmd" + kDds + " --timeout 5 stop");
  ASSERT_EQ(stop.exit_code, 0) << stop.text;
  EXPECT_THAT(stop.text, ::testing::HasSubstr("COMMAND_APPLIED"));

  ASSERT_TRUE(eventually([&] { return fs::exists(summary) && fs::file_size(summary) > 0; }, 30s))
      << read_file(log);
  const std::string json = read_file(summary);
  EXPECT_LT(json_number(json, "brake_time_s"), 3.0) << json;     // braked on the command
  EXPECT_LT(json_number(json, "stop_position_m"), 0.8) << json;  // long before the person
  EXPECT_THAT(json, ::testing::HasSubstr("\"collision\": false"));
}

}  // namespace
