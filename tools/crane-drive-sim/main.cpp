// crane-drive-sim: a simulated CiA 402 trolley drive and CiA 406 swing
// encoder on a CAN interface (vcan0 in the tests), coupled to the nonlinear
// plant stepped in real time: the drive's torque (CST) or velocity loop (CSV)
// becomes the force on the trolley, the encoder reports theta.
//
//   crane-drive-sim --iface vcan0 --drive-node 1 --encoder-node 2
//       [--fault-at 3.0 --fault emcy|fault-state|lost-heartbeat|silence|bus-off
//        [--fault-after-enable]]
//
// --fault-at counts from the start, or with --fault-after-enable from the
// drive's first "operation enabled" (the master's start-up time varies).
//
// The drive watches its master as craned configures it (drivers/canopen/
// sim/sim_drive.hpp): the heartbeat consumer 0x1016 and the RPDO1 receive
// timeout 0x1400 sub 5. When craned stalls or dies, the drive performs the
// abort connection option 0x6007 (craned writes 3: quick stop on the 0x6085
// ramp), prints {"event":"rpdo-timeout"} / {"event":"consumer-heartbeat-
// timeout"} and {"event":"emcy","code":"0x8250"} (or 0x8130), and stays
// latched until the master sends a fault reset.
//
// Commands on stdin, one a line: "fault <kind>", "clear" (ends silence and
// lost heartbeat), "jump <rad>" (encoder offset), "status", "quit".
// Every event is printed as one JSON line on stdout:
//   {"t_s":1.234,"node":1,"event":"state","state":"operation enabled"}
//
// --state-udp PORT sends the plant's true state after every tick (1 ms) as
// one datagram to 127.0.0.1:PORT, text "x_m v_mps theta_rad theta_dot_radps":
// sick-sim --follow-udp PORT moves its scanner with the trolley.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>

#include "craned/drivers/canopen/sdo.hpp"
#include "craned/drivers/canopen/sim/sim_drive.hpp"
#include "craned/drivers/canopen/sim/sim_encoder.hpp"
#include "craned/drivers/canopen/socketcan.hpp"
#include "craned/json/json.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/plant.hpp"
#include "craned/tools/cli.hpp"

namespace co = craned::drivers::canopen;
namespace sim = craned::drivers::canopen::sim;
using craned::drivers::TimeNs;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

TimeNs g_t0 = 0;

/// One event line: {"t_s":...,"node":...,<fields>} (craned_json: every
/// string escaped, numbers that read back).
void print_event(TimeNs now, int node, const craned::json::Json& fields) {
  craned::json::Json line;
  line["t_s"] = craned::json::number(craned::drivers::to_seconds(now - g_t0));
  line["node"] = node;
  for (const auto& [key, value] : fields.items()) line[key] = value;
  std::printf("%s\n", craned::json::dump_compact(line).c_str());
  std::fflush(stdout);
}

/// The simulated nodes' events come as JSON members ("\"event\":\"boot-up\"").
void print_event(TimeNs now, int node, const std::string& members) {
  craned::json::Json fields;
  try {
    fields = craned::json::Json::parse("{" + members + "}");
  } catch (const craned::json::Json::exception&) {
    fields = {{"event", "error"}, {"message", "unreadable node event"}, {"text", members}};
  }
  print_event(now, node, fields);
}

craned::json::Json event(const char* name) {
  return craned::json::Json{{"event", name}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Simulated CiA 402 drive and CiA 406 encoder on SocketCAN, coupled to the crane plant"};
  std::string iface = "vcan0";
  int drive_node = 1;
  int encoder_node = 2;
  std::string crane_file;
  sim::SimDriveConfig drive_cfg;
  sim::SimEncoderConfig enc_cfg;
  double fault_at_s = -1.0;
  std::string fault_name;
  double duration_s = 0.0;
  double initial_theta = 0.0;
  double status_period_s = 0.0;
  bool invert_drive = false;
  int state_udp_port = 0;
  bool fault_after_enable = false;
  app.add_option("--iface", iface, "CAN interface")->capture_default_str();
  app.add_option("--drive-node", drive_node, "CiA 402 drive node id (0: none)")
      ->check(CLI::Range(0, 127))
      ->capture_default_str();
  app.add_option("--encoder-node", encoder_node, "CiA 406 encoder node id (0: none)")
      ->check(CLI::Range(0, 127))
      ->capture_default_str();
  app.add_option("--crane", crane_file,
                 "YAML file with a crane: section (default: built-in parameters)");
  app.add_option("--drum-radius-m", drive_cfg.scaling.drum_radius_m)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--gear-ratio", drive_cfg.scaling.gear_ratio)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rated-torque-nm", drive_cfg.scaling.rated_torque_nm)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--counts-per-motor-rev", drive_cfg.scaling.counts_per_motor_rev)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_flag("--invert-direction", invert_drive, "positive torque drives the trolley to -x");
  app.add_option("--max-force-n", drive_cfg.max_force_n, "CSV loop / quick-stop force limit")
      ->capture_default_str();
  app.add_option("--quick-stop-decel-mps2", drive_cfg.quick_stop_decel_mps2,
                 "0x6085 until the master writes it, m/s^2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--encoder-steps", enc_cfg.scaling.steps_per_rev, "steps per revolution")
      ->capture_default_str();
  app.add_option("--encoder-zero", enc_cfg.scaling.zero_offset_counts,
                 "position value at theta = 0")
      ->capture_default_str();
  app.add_option("--initial-theta", initial_theta, "initial swing angle, rad")
      ->capture_default_str();
  app.add_option("--fault-at", fault_at_s, "inject --fault after this many seconds");
  app.add_option("--fault", fault_name, "emcy | fault-state | lost-heartbeat | silence | bus-off");
  app.add_option("--duration", duration_s,
                 "exit after this many seconds (0: run until quit/SIGTERM)");
  app.add_option("--status-period", status_period_s,
                 "print a status event every this many seconds (0: never)");
  app.add_flag("--fault-after-enable", fault_after_enable,
               "--fault-at counts from the drive's first 'operation enabled'");
  app.add_option("--state-udp", state_udp_port,
                 "send the plant state to 127.0.0.1:PORT after every tick (0: off)")
      ->check(CLI::Range(0, 65535));
  craned::tools::add_standard_flags(app, "crane-drive-sim",
                                    {{0, "stopped by SIGINT/SIGTERM"},
                                     {1, "the CAN interface cannot be opened or used"},
                                     {2, "bad arguments or crane file"}});
  CRANED_TOOL_PARSE(app, argc, argv);

  std::optional<sim::DriveFault> scheduled;
  if (!fault_name.empty()) {
    scheduled = sim::parse_drive_fault(fault_name);
    if (!scheduled) {
      std::fprintf(stderr,
                   "crane-drive-sim: --fault %s: must be one of emcy, fault-state, lost-heartbeat, "
                   "silence, bus-off\n",
                   fault_name.c_str());
      return 2;
    }
    if (fault_at_s < 0) fault_at_s = 0;
  }
  drive_cfg.node = static_cast<std::uint8_t>(drive_node);
  drive_cfg.scaling.direction = invert_drive ? -1.0 : 1.0;
  enc_cfg.node = static_cast<std::uint8_t>(encoder_node);
  enc_cfg.scaling.total_range = enc_cfg.scaling.steps_per_rev;

  craned::CraneParams params;
  try {
    if (!crane_file.empty()) params = craned::load_crane_params(crane_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-drive-sim: %s\n", e.what());
    return 2;
  }
  // The quick-stop ramp's feed-forward: the whole crane decelerates with it.
  drive_cfg.ramp_feedforward_kg = params.trolley_mass_kg + params.payload_mass_kg;

  std::unique_ptr<co::SocketCanBus> bus;
  try {
    co::SocketCanOptions opt;
    opt.error_frames = false;
    bus = co::SocketCanBus::open(iface, opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-drive-sim: %s\n", e.what());
    return 1;
  }

  int udp_fd = -1;
  sockaddr_in udp_to{};
  if (state_udp_port > 0) {
    udp_fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (udp_fd < 0) {
      std::perror("crane-drive-sim: socket");
      return 1;
    }
    udp_to.sin_family = AF_INET;
    udp_to.sin_port = htons(static_cast<std::uint16_t>(state_udp_port));
    udp_to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  g_t0 = co::monotonic_now_ns();
  std::unique_ptr<sim::SimCia402Drive> drive;
  std::unique_ptr<sim::SimCia406Encoder> encoder;
  if (drive_node > 0) {
    drive = std::make_unique<sim::SimCia402Drive>(*bus, drive_cfg);
    drive->on_event = [drive_node](TimeNs t, const std::string& f) {
      print_event(t, drive_node, f);
    };
  }
  if (encoder_node > 0) {
    encoder = std::make_unique<sim::SimCia406Encoder>(*bus, enc_cfg);
    encoder->on_event = [encoder_node](TimeNs t, const std::string& f) {
      print_event(t, encoder_node, f);
    };
  }

  craned::NonlinearPlant plant(params);
  craned::State state = craned::make_state(0.0, 0.0, initial_theta, 0.0);
  const auto export_state = [&] {
    if (udp_fd < 0) return;
    char buf[128];
    const int n = std::snprintf(buf, sizeof buf, "%.6f %.6f %.7f %.7f", state[craned::kX],
                                state[craned::kV], state[craned::kTheta], state[craned::kThetaDot]);
    // Nobody listening (ECONNREFUSED) or a full buffer: the next tick sends again.
    (void)::sendto(udp_fd, buf, static_cast<std::size_t>(n), 0,
                   reinterpret_cast<const sockaddr*>(&udp_to), sizeof udp_to);
  };
  {
    craned::json::Json e = event("start");
    e["iface"] = iface;
    print_event(g_t0, 0, e);
  }
  // The object dictionaries hold the initial state before anything is sent.
  if (drive) {
    drive->set_feedback(state[craned::kX], state[craned::kV], g_t0);
    drive->boot(g_t0);
  }
  if (encoder) {
    encoder->set_angle(state[craned::kTheta], g_t0);
    encoder->boot(g_t0);
  }

  constexpr TimeNs kTick = 1'000'000;  // 1 ms
  TimeNs last = g_t0;
  TimeNs next_status = g_t0;
  bool fault_done = !scheduled;
  // The instant --fault-at counts from: the start, or the first enable.
  std::optional<TimeNs> fault_epoch;
  if (!fault_after_enable) fault_epoch = g_t0;
  bool stdin_open = true;
  std::string line_buf;
  const auto status = [&](TimeNs now) {
    using craned::json::number;
    craned::json::Json e = event("status");
    e["x_m"] = number(state[craned::kX]);
    e["v_mps"] = number(state[craned::kV]);
    e["theta_rad"] = number(state[craned::kTheta]);
    e["force_n"] = number(drive ? drive->trolley_force_n() : 0.0);
    e["drive"] = drive ? co::to_string(drive->state()) : "none";
    char comm_error[8];
    std::snprintf(comm_error, sizeof comm_error, "0x%04X", drive ? drive->comm_error() : 0U);
    e["comm_error"] = comm_error;
    print_event(now, 0, e);
  };
  const auto command = [&](const std::string& line, TimeNs now) {
    std::istringstream in(line);
    std::string word;
    in >> word;
    if (word == "fault") {
      std::string kind;
      in >> kind;
      const auto f = sim::parse_drive_fault(kind);
      if (f && drive) {
        drive->inject(*f, now);
      } else {
        craned::json::Json e = event("error");
        e["message"] = "unknown fault '" + kind + "'";  // user text: escaped
        print_event(now, 0, e);
      }
    } else if (word == "clear") {
      if (drive) drive->clear_comm_faults(now);
    } else if (word == "jump") {
      double rad = 0.0;
      in >> rad;
      if (encoder) encoder->set_jump(rad);
      craned::json::Json e = event("jump");
      e["rad"] = craned::json::number(rad);
      print_event(now, 0, e);
    } else if (word == "status") {
      status(now);
    } else if (word == "quit") {
      g_stop = true;
    } else if (!word.empty()) {
      craned::json::Json e = event("error");
      e["message"] = "unknown command '" + word + "'";  // user text: escaped
      print_event(now, 0, e);
    }
  };

  while (!g_stop) {
    TimeNs now = co::monotonic_now_ns();
    // Wait for a frame, a command, or the next tick.
    pollfd fds[2] = {{bus->fd(), POLLIN, 0}, {stdin_open ? STDIN_FILENO : -1, POLLIN, 0}};
    const TimeNs wait = std::max<TimeNs>(0, last + kTick - now);
    timespec ts{0, static_cast<long>(wait)};
    (void)::ppoll(fds, 2, &ts, nullptr);
    now = co::monotonic_now_ns();

    co::CanFrame f;
    for (int i = 0; i < 1024; ++i) {
      const co::RxStatus st = bus->receive(now, f);
      if (st == co::RxStatus::kEmpty) break;
      if (st == co::RxStatus::kError) {
        craned::json::Json e = event("error");
        e["message"] = "CAN read failed";
        print_event(now, 0, e);
        g_stop = true;
        break;
      }
      if (st != co::RxStatus::kFrame) continue;
      if (drive) drive->on_frame(f, now);
      if (encoder) encoder->on_frame(f, now);
    }
    if (stdin_open && (fds[1].revents & (POLLIN | POLLHUP))) {
      char buf[256];
      const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      if (n <= 0) {
        stdin_open = false;
      } else {
        line_buf.append(buf, static_cast<std::size_t>(n));
        for (std::size_t pos; (pos = line_buf.find('\n')) != std::string::npos;) {
          command(line_buf.substr(0, pos), now);
          line_buf.erase(0, pos + 1);
        }
      }
    }

    if (now - last >= kTick) {
      const double dt = std::min(0.05, craned::drivers::to_seconds(now - last));
      last = now;
      const double force = drive ? drive->trolley_force_n() : 0.0;
      state = plant.step(state, force, dt);
      if (drive) {
        drive->set_feedback(state[craned::kX], state[craned::kV], now);
        drive->step(now);
      }
      if (encoder) {
        encoder->set_angle(state[craned::kTheta], now);
        encoder->step(now);
      }
      export_state();
    }
    if (!fault_epoch && drive && drive->state() == co::Cia402State::kOperationEnabled) {
      fault_epoch = now;
    }
    if (!fault_done && fault_epoch &&
        craned::drivers::to_seconds(now - *fault_epoch) >= fault_at_s) {
      fault_done = true;
      if (drive) drive->inject(*scheduled, now);
    }
    if (status_period_s > 0 && now >= next_status) {
      next_status = now + craned::drivers::from_seconds(status_period_s);
      status(now);
    }
    if (duration_s > 0 && craned::drivers::to_seconds(now - g_t0) >= duration_s) break;
  }
  status(co::monotonic_now_ns());
  print_event(co::monotonic_now_ns(), 0, event("exit"));
  if (udp_fd >= 0) ::close(udp_fd);
  return 0;
}
