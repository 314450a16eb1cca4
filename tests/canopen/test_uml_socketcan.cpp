// Integration tests on real SocketCAN (vcan0). They need a kernel with CAN,
// so they run inside the user-mode Linux kernel started by
// tools/uml/run-uml-tests (ctest: uml_can); the executable is not
// registered with ctest by itself.
//
// 1. The transport: send/receive, exact-id filters, error frames, the
//    SO_RXQ_OVFL drop counter, per-frame timestamps, draining to EAGAIN, and
//    a full transmit queue (ENOBUFS from a dropping tbf qdisc on vcan1).
// 2. The CiA 402 drive and CiA 406 encoder drivers against crane-drive-sim:
//    start-up, force moving the simulated trolley, and each injected fault
//    ending in DriveState::kFault with the drive not enabled.
//
// These run in real time (the drivers and the simulator are real processes
// talking over the kernel), so they poll for a condition with a generous
// limit; they never assert how long something took.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/factory.hpp"
#include "craned/drivers/canopen/socketcan.hpp"
#include "uml_support.hpp"

namespace craned::drivers::canopen {
namespace {

std::unique_ptr<SocketCanBus> open_bus(std::span<const std::uint16_t> ids, bool errors = true) {
  SocketCanOptions o;
  o.rx_ids = ids;
  o.error_frames = errors;
  return SocketCanBus::open(iface(), o);
}

/// Receives until a frame arrives or `timeout_ms` passed.
std::optional<CanFrame> receive_one(SocketCanBus& bus, int timeout_ms = 500) {
  const TimeNs end = monotonic_now_ns() + timeout_ms * kMs;
  CanFrame f;
  while (monotonic_now_ns() < end) {
    const RxStatus st = bus.receive(monotonic_now_ns(), f);
    if (st == RxStatus::kFrame) return f;
    if (st == RxStatus::kError) return std::nullopt;
    bus.wait_readable(10 * kMs);
  }
  return std::nullopt;
}

// ------------------------------------------------------------------ transport

TEST(SocketCanVcan, SendReceiveWithExactIdFilter) {
  auto tx = open_bus({});
  const std::uint16_t ids[] = {0x181};
  auto rx = open_bus(ids);
  CanFrame wanted = make_frame(0x181, {1, 2, 3, 4, 5, 6, 7, 8});
  CanFrame rtr = make_frame(0x181, {});
  rtr.can_id |= kCanRtrFlag;
  CanFrame ext = make_frame(0x181, {9});
  ext.can_id |= kCanEffFlag;
  ASSERT_EQ(tx->send(make_frame(0x182, {0})), TxStatus::kOk);
  ASSERT_EQ(tx->send(rtr), TxStatus::kOk);
  ASSERT_EQ(tx->send(ext), TxStatus::kOk);
  ASSERT_EQ(tx->send(wanted), TxStatus::kOk);
  const TimeNs before = monotonic_now_ns();
  const auto got = receive_one(*rx);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->can_id, 0x181U) << "only the exact standard data frame passes the filter";
  EXPECT_EQ(got->len, 8);
  EXPECT_EQ(got->data[7], 8);
  // The stamp is the kernel's receive time put on our clock: not in the future.
  EXPECT_LE(got->stamp_ns, monotonic_now_ns());
  EXPECT_GT(got->stamp_ns, before - 1'000 * kMs);
  CanFrame f;
  EXPECT_EQ(rx->receive(monotonic_now_ns(), f), RxStatus::kEmpty) << "drained to EAGAIN";
  EXPECT_EQ(rx->counters().rx_frames, 1U);
  EXPECT_EQ(tx->counters().tx_frames, 4U);
}

TEST(SocketCanVcan, StampIsTheKernelReceiveTime) {
  auto tx = open_bus({});
  const std::uint16_t ids[] = {0x222};
  auto rx = open_bus(ids);
  ASSERT_EQ(tx->send(make_frame(0x222, {1})), TxStatus::kOk);
  sleep_ms(100);  // the frame waits in the socket queue
  CanFrame f;
  const TimeNs now = monotonic_now_ns();
  ASSERT_EQ(rx->receive(now, f), RxStatus::kFrame);
  // At least the 100 ms it waited: the stamp is when it arrived, not when we read it.
  EXPECT_GE(now - f.stamp_ns, 90 * kMs) << "age " << to_seconds(now - f.stamp_ns) << " s";
}

TEST(SocketCanVcan, WaitReadable) {
  const std::uint16_t ids[] = {0x333};
  auto rx = open_bus(ids);
  auto tx = open_bus({});
  EXPECT_FALSE(rx->wait_readable(20 * kMs));
  tx->send(make_frame(0x333, {1}));
  EXPECT_TRUE(rx->wait_readable(500 * kMs));
}

TEST(SocketCanVcan, ErrorFramesReachSubscribersOnly) {
  auto writer = open_bus({});
  const std::uint16_t ids[] = {0x181};
  auto with_errors = open_bus(ids, true);
  auto without = open_bus(ids, false);
  ASSERT_EQ(writer->send(make_error_frame(kErrBusOff)), TxStatus::kOk);
  ASSERT_EQ(writer->send(make_error_frame(kErrCrtl, kCrtlRxPassive)), TxStatus::kOk);
  ASSERT_EQ(writer->send(make_error_frame(kErrRestarted)), TxStatus::kOk);
  ASSERT_EQ(writer->send(make_error_frame(kErrCrtl, kCrtlRxOverflow)), TxStatus::kOk);
  ASSERT_EQ(writer->send(make_error_frame(kErrBusError)), TxStatus::kOk);  // not in our mask
  BusHealth h;
  for (int i = 0; i < 4; ++i) {
    const auto f = receive_one(*with_errors);
    ASSERT_TRUE(f) << "error frame " << i;
    ASSERT_TRUE(f->is_error());
    if (i == 0) {
      EXPECT_TRUE(decode_error_frame(*f)->bus_off);
      h.on_error_frame(*f);
      EXPECT_TRUE(h.bus_off());
      continue;
    }
    h.on_error_frame(*f);
  }
  EXPECT_FALSE(h.bus_off()) << "restarted";
  EXPECT_EQ(h.restart_count(), 1U);
  EXPECT_EQ(h.overflow_count(), 1U);
  EXPECT_FALSE(receive_one(*with_errors, 100)) << "bus errors are outside the useful mask";
  EXPECT_FALSE(receive_one(*without, 100)) << "error frames are off unless asked for";
}

TEST(SocketCanVcan, RxQueueOverflowIsCounted) {
  const std::uint16_t ids[] = {0x181};
  auto rx = open_bus(ids);
  const int small = 1;  // the kernel rounds up to its minimum
  ASSERT_EQ(setsockopt(rx->fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small), 0);
  auto tx = open_bus({});
  int sent = 0;
  for (int i = 0; i < 400; ++i) {
    if (tx->send(make_frame(0x181, {static_cast<std::uint8_t>(i)})) == TxStatus::kOk) ++sent;
  }
  ASSERT_GT(sent, 100);
  CanFrame f;
  int received = 0;
  while (rx->receive(monotonic_now_ns(), f) == RxStatus::kFrame) ++received;
  EXPECT_LT(received, sent);
  // The kernel stamps its drop count on each frame it queues: the frames
  // queued before the drops say 0, the next one after them tells.
  ASSERT_EQ(tx->send(make_frame(0x181, {0xFF})), TxStatus::kOk);
  ASSERT_TRUE(receive_one(*rx));
  EXPECT_GT(rx->counters().rx_dropped, 0U) << "received " << received << " of " << sent;
  EXPECT_EQ(rx->counters().rx_dropped, static_cast<std::uint64_t>(sent - received));
}

// ------------------------------------------------------------------ transmit queue full (ENOBUFS)
//
// vcan has no queue (qdisc noqueue: frames go straight to vcan_tx), so the kernel
// never refuses a frame there. A tbf qdisc on a second interface does: CAN
// raw's can_send() passes dev_queue_xmit()'s NET_XMIT_DROP on as -ENOBUFS
// (net_xmit_errno), so write() fails with ENOBUFS once tbf's tokens (burst)
// and its backlog (limit, bytes) are used up. tbf has no TCQ_F_CAN_BYPASS,
// so every frame goes through its enqueue. A CAN frame is 16 bytes
// (CAN_MTU): burst 64 = 4 frames pass at once, limit 32 = 2 more wait, the
// rest are dropped; 8 kbit/s = 1000 B/s refills a frame every 16 ms. vcan0
// stays as it is (the other tests and crane-drive-sim use it).

constexpr const char* kQueueIface = "vcan1";
constexpr const char* kTbf = "tbf rate 8kbit burst 64 limit 32";

/// Runs `cmd` with sh; its exit status and its output (stdout and stderr).
std::pair<int, std::string> run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

/// "dropped N" of `tc -s qdisc show dev IFACE`, -1 if not found.
long qdisc_dropped(const std::string& stats) {
  const auto pos = stats.find("dropped ");
  return pos == std::string::npos ? -1 : std::strtol(stats.c_str() + pos + 8, nullptr, 10);
}

struct SocketCanQueueFull : ::testing::Test {
  void SetUp() override {
    // It changes the kernel (a module, an interface): only the UML guest's.
    std::ifstream cpuinfo("/proc/cpuinfo");
    std::stringstream ci;
    ci << cpuinfo.rdbuf();
    ASSERT_NE(ci.str().find("User Mode Linux"), std::string::npos)
        << "not inside user-mode Linux: run it with tools/uml/run-uml-tests (ctest uml_can)";
    // sch_tbf from the UML kernel's own module tree (modprobe would look in
    // the host's /lib/modules, which has no such release).
    struct stat st {};
    if (::stat("/sys/module/sch_tbf", &st) != 0) {
      utsname u{};
      ASSERT_EQ(::uname(&u), 0);
      const std::string ko =
          std::string("/usr/lib/uml/modules/") + u.release + "/kernel/net/sched/sch_tbf.ko";
      const auto [rc, out] = run("insmod " + ko);
      ASSERT_EQ(rc, 0) << "cannot load the tbf qdisc (" << ko << "): " << out
                       << "the queue-full test needs sch_tbf.ko (package user-mode-linux)";
    }
    run(std::string("ip link del dev ") + kQueueIface);  // a leftover of an earlier test
    const std::string setup = std::string("ip link add dev ") + kQueueIface +
                              " type vcan && ip link set up " + kQueueIface +
                              " && tc qdisc add dev " + kQueueIface + " root " + kTbf;
    created_ = true;  // TearDown deletes it, even half set up
    const auto [rc, out] = run(setup);
    ASSERT_EQ(rc, 0) << "cannot set up the dropping qdisc: '" << setup << "': " << out;
  }
  void TearDown() override {
    if (created_) run(std::string("ip link del dev ") + kQueueIface);
  }
  static std::string stats() {
    return run(std::string("tc -s qdisc show dev ") + kQueueIface).second;
  }
  static std::unique_ptr<SocketCanBus> open(std::span<const std::uint16_t> ids) {
    SocketCanOptions o;
    o.rx_ids = ids;
    o.error_frames = false;
    return SocketCanBus::open(kQueueIface, o);
  }
  bool created_ = false;
};

TEST_F(SocketCanQueueFull, QdiscDropIsQueueFullAfterBoundedRetriesThenSendingRecovers) {
  auto tx = open({});
  const std::uint16_t burst_ids[] = {0x123};
  auto rx = open(burst_ids);
  const std::uint16_t probe_ids[] = {0x124};
  auto rx_probe = open(probe_ids);
  // The socket is non-blocking: a full queue cannot make send() wait.
  ASSERT_NE(::fcntl(tx->fd(), F_GETFL) & O_NONBLOCK, 0);
  const std::string before = stats();
  ASSERT_EQ(qdisc_dropped(before), 0) << before;

  constexpr int kBurst = 40;
  std::vector<TxStatus> status(kBurst);
  const TimeNs t0 = monotonic_now_ns();
  for (int i = 0; i < kBurst; ++i) {
    status[i] = tx->send(make_frame(0x123, {static_cast<std::uint8_t>(i)}));
  }
  const TimeNs burst_ns = monotonic_now_ns() - t0;
  int ok = 0, full = 0, error = 0;
  for (TxStatus s : status) {
    ok += s == TxStatus::kOk;
    full += s == TxStatus::kQueueFull;
    error += s == TxStatus::kError;
  }
  const std::string after = stats();
  const long dropped = qdisc_dropped(after);
  std::printf(
      "[ info ] %s root %s: %d sends -> %d kOk, %d kQueueFull, %d kError in %.1f ms; "
      "counters tx_frames %llu tx_queue_full %llu tx_errors %llu; qdisc dropped %ld\n",
      kQueueIface, kTbf, kBurst, ok, full, error, burst_ns / 1e6,
      static_cast<unsigned long long>(tx->counters().tx_frames),
      static_cast<unsigned long long>(tx->counters().tx_queue_full),
      static_cast<unsigned long long>(tx->counters().tx_errors), dropped);
  std::printf("[ info ] tc -s qdisc show dev %s:\n%s", kQueueIface, after.c_str());

  EXPECT_EQ(error, 0) << "ENOBUFS is a full queue (kQueueFull), not a broken interface";
  ASSERT_GE(full, 1) << "no send returned kQueueFull (" << ok << " kOk, " << error
                     << " kError; the qdisc dropped " << dropped << " writes)";
  EXPECT_GE(ok, 1) << "tbf's burst lets the first frames through";
  EXPECT_EQ(status[0], TxStatus::kOk);
  EXPECT_EQ(status[kBurst - 1], TxStatus::kQueueFull) << "within ms, tbf frees no room";
  EXPECT_EQ(tx->counters().tx_frames, static_cast<std::uint64_t>(ok));
  EXPECT_EQ(tx->counters().tx_queue_full, static_cast<std::uint64_t>(full));
  EXPECT_EQ(tx->counters().tx_errors, 0U);
  // Every write the qdisc dropped was one ENOBUFS. A kQueueFull send made
  // exactly 1 + kSendRetries writes, all dropped; a send that got through
  // may have had up to kSendRetries dropped writes before it (only if UML
  // stalled long enough to refill a token between two of them).
  constexpr int kWrites = 1 + SocketCanBus::kSendRetries;
  EXPECT_GE(dropped, static_cast<long>(kWrites) * full)
      << "each kQueueFull must follow " << kWrites << " refused writes";
  EXPECT_LE(dropped, static_cast<long>(kWrites) * full + SocketCanBus::kSendRetries * ok)
      << "the retries are bounded";
  // Not a timing claim: a hang guard (a blocking send would never return).
  EXPECT_LT(burst_ns, from_seconds(3.0));

  // Exactly the frames reported kOk went out (to the other socket), none of
  // the refused ones.
  std::vector<int> sent_ok, received;
  for (int i = 0; i < kBurst; ++i) {
    if (status[i] == TxStatus::kOk) sent_ok.push_back(i);
  }
  while (const auto f = receive_one(*rx, 200)) received.push_back(f->data[0]);
  EXPECT_EQ(received, sent_ok);

  // Once tbf drained its backlog and refilled its tokens (2 frames and 64
  // bytes at 1000 B/s: under 100 ms), a send goes through again.
  sleep_ms(300);
  ASSERT_EQ(tx->send(make_frame(0x124, {0xAA, 0x55})), TxStatus::kOk)
      << "sending does not recover after the queue drained:\n"
      << stats();
  const auto probe = receive_one(*rx_probe);
  ASSERT_TRUE(probe) << "the frame sent after the drain did not arrive";
  EXPECT_EQ(probe->can_id, 0x124U);
  EXPECT_EQ(probe->len, 2);
  EXPECT_EQ(probe->data[0], 0xAA);
  EXPECT_EQ(probe->data[1], 0x55);
  EXPECT_EQ(tx->counters().tx_frames, static_cast<std::uint64_t>(ok) + 1);
  EXPECT_EQ(tx->counters().tx_queue_full, static_cast<std::uint64_t>(full)) << "unchanged";
  EXPECT_EQ(qdisc_dropped(stats()), dropped) << "the send after the drain was not refused";
  std::printf(
      "[ info ] after %d ms: send kOk, frame 0x%03X arrived; tx_frames %llu "
      "tx_queue_full %llu\n",
      300, probe->can_id, static_cast<unsigned long long>(tx->counters().tx_frames),
      static_cast<unsigned long long>(tx->counters().tx_queue_full));
}

// ------------------------------------------------------------------ drivers vs. crane-drive-sim

std::string drive_yaml() {
  return "interface: " + iface() +
         "\nnode_id: 1\nmode: cst\ndrum_radius_m: 0.05\ngear_ratio: 10\nrated_torque_nm: 0.5\n"
         "counts_per_motor_rev: 4096\nmax_torque_permille: 2000\n"
         // UML runs as one process on a shared host; stalls of a good part of a
         // second were seen under load (the drive then trips on our heartbeat,
         // as it should). Relaxed timing so that only the injected faults trip;
         // the drive's stall timeouts at their ceiling of 20 loop periods.
         "heartbeat_period_ms: 50\ndrive_consumer_timeout_ms: 1000\nrpdo_timeout_ms: 1000\n"
         "drive_heartbeat_period_ms: 50\n"
         "drive_heartbeat_timeout_ms: 1000\nfeedback_period_ms: 10\nfeedback_stale_ms: 1000\n"
         "sdo_timeout_ms: 1000\nenable_timeout_ms: 3000\n";
}

struct DriveOnSim : ::testing::Test {
  std::unique_ptr<TrolleyDrive> drive = make_cia402_drive(0.05);

  void activate(const DriveSim& sim) {
    ASSERT_TRUE(sim.booted()) << "crane-drive-sim did not start";
    const auto params = DriverParameters::from_text(drive_yaml(), "uml-drive.yaml");
    drive->configure(params);
    const Result r = drive->activate(monotonic_now_ns());
    ASSERT_TRUE(r.ok) << r.message;
  }
  /// Runs 50 ms cycles (read, then `per_cycle`) until `done` or `limit_s`
  /// seconds. Without `per_cycle`, as the loop does: 0 N while the drive is
  /// enabled (its RPDO timeout expects a command every cycle then).
  DriveFeedback run_until(double limit_s, const std::function<bool(const DriveFeedback&)>& done,
                          const std::function<void(TimeNs)>& per_cycle = nullptr) {
    const TimeNs end = monotonic_now_ns() + from_seconds(limit_s);
    DriveFeedback fb;
    while (monotonic_now_ns() < end) {
      fb = drive->read(monotonic_now_ns());
      if (done(fb)) return fb;
      if (per_cycle) {
        per_cycle(monotonic_now_ns());
      } else if (fb.state == DriveState::kEnabled || fb.state == DriveState::kEnabling) {
        drive->command_force(monotonic_now_ns(), 0.0);
      }
      sleep_ms(50);
    }
    return fb;
  }
  void expect_fault_and_not_enabled(DriveSim& sim, const char* what) {
    const DriveFeedback fb =
        run_until(5.0, [](const DriveFeedback& f) { return f.state == DriveState::kFault; });
    EXPECT_EQ(fb.state, DriveState::kFault) << what;
    EXPECT_NE(fb.fault_code, 0U) << what;
    // Keep cycling: the quick stop / disable goes out while the bus works, and
    // a drive we cannot reach trips on its own consumer of our heartbeat.
    std::string s;
    for (int i = 0; i < 60; ++i) {
      drive->read(monotonic_now_ns());
      sleep_ms(50);
      s = sim.drive_state();
      if (s != "operation enabled" && s != "quick stop active") break;
    }
    EXPECT_NE(s, "operation enabled") << what << ": the drive must not stay enabled";
    EXPECT_EQ(drive->read(monotonic_now_ns()).state, DriveState::kFault) << what << ": latched";
    std::printf("[ info ] %s -> fault 0x%08X (%s), sim drive: %s\n", what, fb.fault_code,
                fault_text(fb.fault_code), s.c_str());
  }
};

TEST_F(DriveOnSim, ActivateReachesOperationEnabledAndForceMovesTheTrolley) {
  DriveSim sim;
  activate(sim);
  DriveFeedback fb = drive->read(monotonic_now_ns());
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  EXPECT_EQ(sim.drive_state(), "operation enabled");
  const double x0 = fb.position_m;
  fb = run_until(
      1.5, [](const DriveFeedback&) { return false; },
      [&](TimeNs t) { drive->command_force(t, 10.0); });
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  EXPECT_TRUE(fb.header.valid);
  EXPECT_GT(fb.velocity_mps, 0.1) << "10 N moves the simulated trolley";
  EXPECT_GT(fb.position_m - x0, 0.05);
  EXPECT_NEAR(fb.force_n, 10.0, 0.5);
  drive->deactivate(monotonic_now_ns());
  EXPECT_NE(sim.drive_state(), "operation enabled");
}

// Homing over real SocketCAN: 0x6098.. written at activate(), then, stepped
// by the RT calls, 0x6060 = 6 by SDO, controlword bit 4, statusword bits
// 12 + 10, the cyclic mode back: method 37 (on the current position).
TEST_F(DriveOnSim, HomingOnTheCurrentPositionOverCan) {
  DriveSim sim;
  HomingParameters h;
  h.method = 37;
  h.home_offset_m = 0.75;
  h.timeout_s = 10.0;
  ASSERT_TRUE(sim.booted()) << "crane-drive-sim did not start";
  drive->configure(DriverParameters::from_text(drive_yaml(), "uml-drive.yaml"));
  ASSERT_TRUE(drive->configure_homing(h).ok);
  const Result r = drive->activate(monotonic_now_ns());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(drive->read(monotonic_now_ns()).homing, DriveHoming::kIdle);
  ASSERT_TRUE(drive->start_homing(monotonic_now_ns()));
  DriveFeedback fb =
      run_until(10.0, [](const DriveFeedback& f) { return f.homing != DriveHoming::kRunning; });
  ASSERT_EQ(fb.homing, DriveHoming::kAttained) << fault_text(fb.fault_code);
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  fb = run_until(0.3, [](const DriveFeedback&) { return false; });
  EXPECT_NEAR(fb.position_m, 0.75, 0.01) << "the home offset is the position at the home point";
  std::printf("[ info ] homed over CAN: position %.4f m, sim drive: %s\n", fb.position_m,
              sim.drive_state().c_str());
  drive->deactivate(monotonic_now_ns());
}

TEST_F(DriveOnSim, EncoderReportsTheSwingAngle) {
  DriveSim sim;
  ASSERT_TRUE(sim.booted()) << "crane-drive-sim did not start";
  auto enc = make_cia406_encoder(0.05);
  const auto params = DriverParameters::from_text(encoder_yaml(), "uml-encoder.yaml");
  enc->configure(params);
  const Result r = enc->activate(monotonic_now_ns());
  ASSERT_TRUE(r.ok) << r.message;
  sleep_ms(50);
  const SwingSample s = enc->read(monotonic_now_ns());
  EXPECT_TRUE(s.header.valid);
  EXPECT_NEAR(s.theta_rad, 0.01, 0.005) << "the sim starts the payload at 0.01 rad";
  auto& cia406 = dynamic_cast<Cia406Encoder&>(*enc);
  EXPECT_EQ(cia406.counters().implausible, 0U);
  sim.command("jump 1.0");
  // A read may see only the newest sample: the jump shows in the counter
  // (and in the sample, if no newer one arrived before the read).
  SwingSample after;
  for (int i = 0; i < 100 && cia406.counters().implausible == 0; ++i) {
    sleep_ms(5);
    after = enc->read(monotonic_now_ns());
  }
  EXPECT_EQ(cia406.counters().implausible, 1U)
      << "1 rad at once is implausible at 1 rad/s (unless the sim stalled > 1 s)";
  sleep_ms(100);
  after = enc->read(monotonic_now_ns());
  EXPECT_TRUE(after.header.valid) << "steady again at the new value";
  EXPECT_NEAR(after.theta_rad, 1.0, 0.05);
  enc->deactivate(monotonic_now_ns());
}

TEST_F(DriveOnSim, Emcy) {
  DriveSim sim;
  activate(sim);
  sim.command("fault emcy");
  expect_fault_and_not_enabled(sim, "emcy");
  EXPECT_EQ(drive->read(monotonic_now_ns()).fault_code, 0x2310U);
}

TEST_F(DriveOnSim, FaultState) {
  DriveSim sim;
  activate(sim);
  sim.command("fault fault-state");
  expect_fault_and_not_enabled(sim, "fault-state");
}

TEST_F(DriveOnSim, LostHeartbeat) {
  DriveSim sim;
  activate(sim);
  sim.command("fault lost-heartbeat");
  expect_fault_and_not_enabled(sim, "lost-heartbeat");
  EXPECT_EQ(drive->read(monotonic_now_ns()).fault_code, kFaultHeartbeatLost);
}

TEST_F(DriveOnSim, Silence) {
  DriveSim sim;
  activate(sim);
  sim.command("fault silence");
  expect_fault_and_not_enabled(sim, "silence");
}

TEST_F(DriveOnSim, BusOffErrorFrame) {
  DriveSim sim;
  activate(sim);
  sim.command("fault bus-off");
  expect_fault_and_not_enabled(sim, "bus-off");
  EXPECT_EQ(drive->read(monotonic_now_ns()).fault_code, kFaultBusOff);
}

TEST_F(DriveOnSim, FaultAtFromTheCommandLine) {
  DriveSim sim({"--fault-at", "1.5", "--fault", "emcy"});
  activate(sim);
  expect_fault_and_not_enabled(sim, "--fault-at 1.5 --fault emcy");
}

}  // namespace
}  // namespace craned::drivers::canopen
