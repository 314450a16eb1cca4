// The CiA 402 trolley drive against the simulated drive on the virtual bus:
// start-up, enable walk, commands, feedback, every fault path, fault reset.
#include <gtest/gtest.h>

#include <algorithm>

#include "bench.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/sdo.hpp"

namespace craned::drivers::canopen {
namespace {

using testing::Bench;
using testing::kMs;
using testing::test_drive_config;

bool contains(const std::vector<std::uint16_t>& v, std::uint16_t x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

struct DriveTest : ::testing::Test {
  Bench bench;
  Cia402Drive drive{bench.env()};

  void activate(const Cia402Config& cfg = test_drive_config()) {
    drive.configure(cfg);
    const Result r = drive.activate(bench.now());
    ASSERT_TRUE(r.ok) << r.message;
  }
  /// `n` 50 ms cycles as the loop runs them: read(), then a command (0 N)
  /// while the drive is enabled or enabling (the drive's RPDO timeout
  /// expects one per cycle then).
  DriveFeedback cycle(int n = 1) {
    DriveFeedback fb;
    bench.cycles(n, [&](TimeNs t) {
      fb = drive.read(t);
      if (fb.state == DriveState::kEnabled || fb.state == DriveState::kEnabling) {
        drive.command_force(t, 0.0);
      }
    });
    return fb;
  }
  /// `n` cycles of read() alone.
  DriveFeedback read_cycles(int n) {
    DriveFeedback fb;
    bench.cycles(n, [&](TimeNs t) { fb = drive.read(t); });
    return fb;
  }
  /// The sim drive is not powered and the driver does not report enabled.
  void expect_not_enabled(const DriveFeedback& fb) {
    EXPECT_NE(fb.state, DriveState::kEnabled);
    EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled)
        << "sim drive state: " << to_string(bench.sim_drive->state());
  }
};

TEST_F(DriveTest, ActivateConfiguresAndReachesOperationEnabled) {
  activate();
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_EQ(fb.state, DriveState::kEnabled);
  EXPECT_EQ(fb.fault_code, 0U);
  EXPECT_TRUE(fb.header.valid);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(bench.sim_drive->nmt_state(), NmtState::kOperational);
  EXPECT_EQ(bench.sim_drive->mode(), kModeCst);
  auto& od = bench.sim_drive->od();
  EXPECT_EQ(od.get(0x1017, 0), 100U);
  EXPECT_EQ(od.get(0x1016, 1), (127U << 16) | 350U);
  EXPECT_EQ(od.get(0x605A, 0), 2U);
  EXPECT_EQ(od.get(0x1A00, 0), 2U);  // TPDO1: position and velocity, sampled together
  EXPECT_EQ(od.get(0x1A00, 1), 0x60640020U);
  EXPECT_EQ(od.get(0x1A00, 2), 0x606C0020U);
  EXPECT_EQ(od.get(0x1A01, 0), 2U);  // TPDO2: statusword and torque
  EXPECT_EQ(od.get(0x1A01, 1), 0x60410010U);
  EXPECT_EQ(od.get(0x1A01, 2), 0x60770010U);
  EXPECT_EQ(od.get(0x6007, 0), 3U);  // abort connection: quick stop
  EXPECT_EQ(od.get(0x1400, 5), 150U) << "RPDO1 receive timeout: 3 periods of 50 ms";
  EXPECT_EQ(od.get(0x1600, 2), 0x60710010U);
  EXPECT_EQ(od.get(0x1800, 5), 10U);
  // The walk: 0x06 -> 0x07 -> 0x0F, in that order.
  const auto cws = bench.controlwords();
  const auto at = [&](std::uint16_t cw) {
    return std::find(cws.begin(), cws.end(), cw) - cws.begin();
  };
  ASSERT_TRUE(contains(cws, 0x06) && contains(cws, 0x07) && contains(cws, 0x0F));
  EXPECT_LT(at(0x06), at(0x07));
  EXPECT_LT(at(0x07), at(0x0F));
  for (std::uint16_t cw : cws) EXPECT_EQ(cw & 0x80, 0) << "no fault reset without a command";
}

TEST_F(DriveTest, ProducesOurHeartbeatWhileRunning) {
  activate();
  const std::size_t before =
      std::count_if(bench.driver_bus->sent.begin(), bench.driver_bus->sent.end(),
                    [](const CanFrame& f) { return f.cob_id() == 0x77F; });
  cycle(20);  // 1 s of 50 ms cycles, 100 ms heartbeat
  const std::size_t after =
      std::count_if(bench.driver_bus->sent.begin(), bench.driver_bus->sent.end(),
                    [](const CanFrame& f) { return f.cob_id() == 0x77F; });
  EXPECT_GE(after - before, 9U);
  EXPECT_LE(after - before, 11U);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kFault) << "the drive's consumer stays happy";
}

TEST_F(DriveTest, ForceBecomesTorqueAndMovesTheTrolley) {
  activate();
  bench.cycles(20, [&](TimeNs t) {
    drive.read(t);
    drive.command_force(t, 10.0);
  });
  EXPECT_EQ(static_cast<std::int16_t>(bench.sim_drive->od().get(0x6071, 0)), 100);
  const DriveFeedback fb = drive.read(bench.now());
  // 10 N on 25 kg for ~1 s: about 0.4 m/s and 0.2 m.
  EXPECT_GT(bench.v_mps, 0.3);
  EXPECT_NEAR(fb.velocity_mps, bench.v_mps, 0.03);
  EXPECT_NEAR(fb.position_m, bench.x_m, 0.01);
  EXPECT_NEAR(fb.force_n, 10.0, 0.2);
  EXPECT_GT(fb.header.sequence, 0U);
}

TEST_F(DriveTest, TorqueIsLimited) {
  auto cfg = test_drive_config();
  cfg.max_torque_permille = 150;
  activate(cfg);
  drive.command_force(bench.now(), 1000.0);
  bench.advance(5 * kMs);
  EXPECT_EQ(static_cast<std::int16_t>(bench.sim_drive->od().get(0x6071, 0)), 150);
}

TEST_F(DriveTest, CsvVelocityCommand) {
  activate(test_drive_config(kModeCsv));
  EXPECT_EQ(bench.sim_drive->mode(), kModeCsv);
  EXPECT_EQ(bench.sim_drive->od().get(0x1600, 2), 0x60FF0020U);
  bench.cycles(40, [&](TimeNs t) {
    drive.read(t);
    drive.command_velocity(t, 0.1);
  });
  EXPECT_EQ(static_cast<std::int32_t>(bench.sim_drive->od().get(0x60FF, 0)), 13038);
  EXPECT_NEAR(drive.read(bench.now()).velocity_mps, 0.1, 0.01);
  drive.command_velocity(bench.now(), 5.0);
  bench.advance(5 * kMs);
  EXPECT_EQ(static_cast<std::int32_t>(bench.sim_drive->od().get(0x60FF, 0)), 65190)
      << "clamped to 0.5 m/s";
}

TEST_F(DriveTest, CsvForceIntegratesIntoVelocity) {
  activate(test_drive_config(kModeCsv));
  bench.cycles(20, [&](TimeNs t) {
    drive.read(t);
    drive.command_force(t, 2.5);  // 0.1 m/s^2 on 25 kg
  });
  // 19 integration steps of 50 ms at 0.1 m/s^2.
  EXPECT_NEAR(drive.read(bench.now()).velocity_mps, 0.095, 0.02);
}

TEST_F(DriveTest, VelocityCommandIgnoredInCst) {
  activate();
  drive.command_velocity(bench.now(), 0.2);
  EXPECT_EQ(drive.counters().ignored_commands, 1U);
  bench.advance(5 * kMs);
  EXPECT_EQ(bench.sim_drive->od().get(0x6071, 0), 0U);
}

TEST_F(DriveTest, EmcyFaults) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kEmcy, bench.now());
  const DriveFeedback fb = cycle();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, 0x2310U);
  expect_not_enabled(fb);
}

TEST_F(DriveTest, EmcyAloneFaultsEvenIfTheStatuswordLooksFine) {
  activate();
  Emcy e;
  e.code = 0x4310;  // temperature
  bench.devices.send(make_emcy(1, e));
  const DriveFeedback fb = cycle();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, 0x4310U);
  // We commanded a quick stop and then disable: the sim drive is no longer enabled.
  cycle(4);
  expect_not_enabled(drive.read(bench.now()));
  EXPECT_TRUE(contains(bench.controlwords(), kCwQuickStop));
}

TEST_F(DriveTest, FaultStateWithoutEmcy) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kFaultState, bench.now());
  const DriveFeedback fb = cycle();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultDriveFaultState);
  expect_not_enabled(fb);
}

TEST_F(DriveTest, LostHeartbeat) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kLostHeartbeat, bench.now());
  DriveFeedback fb = cycle(6);  // 300 ms < 350 ms timeout
  EXPECT_EQ(fb.state, DriveState::kEnabled);
  fb = cycle(3);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultHeartbeatLost);
  expect_not_enabled(fb);
}

TEST_F(DriveTest, SilenceIsStaleFeedback) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kSilence, bench.now());
  DriveFeedback fb = cycle(2);
  EXPECT_TRUE(fb.state == DriveState::kEnabled);
  fb = cycle(2);  // 200 ms > 150 ms stale
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultFeedbackStale);
  EXPECT_FALSE(fb.header.valid);
  // The drive still listens: our quick stop reached it.
  expect_not_enabled(fb);
}

TEST_F(DriveTest, BusOffErrorFrame) {
  activate();
  bench.devices.send(make_error_frame(kErrBusOff));
  const DriveFeedback fb = cycle();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultBusOff);
  EXPECT_FALSE(fb.header.valid);
  EXPECT_TRUE(drive.bus_health().bus_off());
  EXPECT_EQ(drive.last_controlword(), kCwQuickStop);
  EXPECT_EQ(bench.sim_drive->od().get(0x6071, 0), 0U) << "no torque while faulted";
}

TEST_F(DriveTest, RestartNeedsReactivation) {
  activate();
  bench.devices.send(make_error_frame(kErrBusOff));
  cycle();
  bench.devices.send(make_error_frame(kErrRestarted));
  cycle();
  drive.fault_reset(bench.now());
  const DriveFeedback fb = cycle(3);
  EXPECT_EQ(fb.state, DriveState::kFault) << "after a restart the start-up must run again";
  EXPECT_EQ(fb.fault_code, kFaultBusOff);
  drive.deactivate(bench.now());
  ASSERT_TRUE(drive.activate(bench.now()).ok);
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kEnabled);
}

TEST_F(DriveTest, ErrorPassiveIsNotAFault) {
  activate();
  bench.devices.send(make_error_frame(kErrCrtl, kCrtlRxPassive));
  const DriveFeedback fb = cycle();
  EXPECT_TRUE(drive.bus_health().error_passive());
  EXPECT_EQ(fb.state, DriveState::kEnabled);
}

TEST_F(DriveTest, DriveRebootFaults) {
  activate();
  bench.sim_drive->boot(bench.now());  // power glitch: boot-up heartbeat
  const DriveFeedback fb = cycle();
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultDriveRebooted);
}

TEST_F(DriveTest, NmtStoppedByOthersFaults) {
  activate();
  bench.devices.inject(make_nmt(NmtCommand::kStop, 1));  // another master stops the node
  // Its next heartbeat (<= 100 ms) says "stopped" before the feedback goes stale (150 ms).
  const DriveFeedback fb = cycle(3);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultNodeNotOperational) << fault_text(fb.fault_code);
}

TEST_F(DriveTest, RepeatedSendFailuresFault) {
  activate();
  bench.driver_bus->fail_sends = TxStatus::kQueueFull;
  drive.command_force(bench.now(), 1.0);
  drive.command_force(bench.now(), 1.0);
  EXPECT_NE(drive.read(bench.now()).fault_code, kFaultSendFailed)
      << "two lost frames are tolerated";
  drive.command_force(bench.now(), 1.0);
  EXPECT_EQ(drive.read(bench.now()).fault_code, kFaultSendFailed);
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kFault);
}

TEST_F(DriveTest, BusReadErrorFaults) {
  activate();
  bench.driver_bus->fail_receive = true;
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultBusReadError);
}

TEST_F(DriveTest, FaultResetIsAnEdgeAndOnlyOnCommand) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kEmcy, bench.now());
  cycle(10);
  EXPECT_EQ(bench.sim_drive->fault_resets(), 0U) << "never resets by itself";
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kFault);
  const std::size_t before = bench.controlwords().size();
  drive.fault_reset(bench.now());
  DriveFeedback fb = cycle(2);
  const auto cws = bench.controlwords();
  // Bit 7 rises exactly once, after a word with it low, and falls again.
  int rises = 0;
  for (std::size_t i = std::max<std::size_t>(before, 1); i < cws.size(); ++i) {
    if ((cws[i] & 0x80) && !(cws[i - 1] & 0x80)) ++rises;
  }
  EXPECT_EQ(rises, 1);
  EXPECT_EQ(cws.back() & 0x80, 0);
  EXPECT_EQ(bench.sim_drive->fault_resets(), 1U);
  EXPECT_EQ(fb.state, DriveState::kDisabled) << "reset leaves it disabled, never enabled by itself";
  EXPECT_EQ(fb.fault_code, 0U);
  drive.enable(bench.now());
  fb = cycle(3);
  EXPECT_EQ(fb.state, DriveState::kEnabled);
}

TEST_F(DriveTest, FaultResetDoesNotClearWhileTheCauseRemains) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kLostHeartbeat, bench.now());
  cycle(10);
  drive.fault_reset(bench.now());
  // The cause outlasts the reset's window (enable_timeout_ms = 1 s): the reset is void.
  DriveFeedback fb = cycle(25);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultHeartbeatLost);
  bench.sim_drive->clear_comm_faults(bench.now());
  cycle(4);
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kFault)
      << "a cleared cause still needs an acknowledgement";
  drive.fault_reset(bench.now());
  fb = cycle(2);
  EXPECT_EQ(fb.fault_code, 0U);
  EXPECT_EQ(fb.state, DriveState::kDisabled);
}

TEST_F(DriveTest, EnableWhileFaultedIsIgnored) {
  activate();
  bench.sim_drive->inject(sim::DriveFault::kEmcy, bench.now());
  cycle();
  drive.enable(bench.now());
  EXPECT_EQ(drive.counters().ignored_commands, 1U);
  EXPECT_EQ(cycle(3).state, DriveState::kFault);
}

TEST_F(DriveTest, DisableQuickStopAndEnable) {
  activate();
  drive.disable(bench.now());
  DriveFeedback fb = cycle(2);
  EXPECT_EQ(fb.state, DriveState::kDisabled);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled);
  drive.enable(bench.now());
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kEnabling);
  fb = cycle(3);  // one walk step per cycle: 0x06, 0x07, 0x0F
  EXPECT_EQ(fb.state, DriveState::kEnabled);
  // Quick stop while moving: kQuickStop until stopped, then disabled.
  bench.cycles(10, [&](TimeNs t) { drive.command_force(t, 10.0); });
  drive.quick_stop(bench.now());
  bench.advance(2 * kMs);
  EXPECT_EQ(drive.read(bench.now()).state, DriveState::kQuickStop);
  fb = cycle(20);
  EXPECT_EQ(fb.state, DriveState::kDisabled);
  EXPECT_NEAR(bench.v_mps, 0.0, 0.01);
}

TEST_F(DriveTest, EnableTimeout) {
  activate();
  drive.disable(bench.now());
  cycle(2);
  // The drive stops taking our RPDO (its feedback and heartbeat go on).
  bench.sim_drive->od().set(0x1400, 1, 0x80000000U | 0x201);
  drive.enable(bench.now());
  DriveFeedback fb = cycle(19);
  EXPECT_EQ(fb.state, DriveState::kEnabling);
  fb = cycle(2);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultEnableTimeout);
}

TEST_F(DriveTest, MalformedFramesAreCountedAndIgnored) {
  activate();
  VirtualCanEndpoint& bus = *bench.driver_bus;
  const auto before = drive.counters();
  bus.inject(make_frame(0x181, {0x08, 0x00}));  // TPDO1 with DLC 2 claiming "fault"
  CanFrame rtr = make_frame(0x181, {});
  rtr.can_id |= kCanRtrFlag;
  bus.inject(rtr);
  CanFrame ext = make_frame(0x181, {0x08, 0, 0, 0, 0, 0, 0, 0});
  ext.can_id |= kCanEffFlag;
  bus.inject(ext);
  bus.inject(make_frame(0x281, {1, 2}));        // TPDO2 too short
  bus.inject(make_frame(0x081, {0x10, 0x23}));  // EMCY too short
  bus.inject(make_frame(0x701, {0x05, 0x05}));  // heartbeat DLC 2
  bus.inject(make_frame(0x123, {1}));           // a COB-ID we never asked for
  CanFrame bad_err = make_error_frame(kErrBusOff);
  bad_err.len = 3;
  bus.inject(bad_err);
  bus.inject_malformed();  // a read of the wrong size
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  EXPECT_EQ(drive.counters().malformed_frames - before.malformed_frames, 8U);
  EXPECT_EQ(drive.counters().unexpected_frames - before.unexpected_frames, 1U);
  EXPECT_FALSE(drive.bus_health().bus_off());
}

TEST_F(DriveTest, DeactivateDisablesAndStopsTheWatch) {
  activate();
  drive.deactivate(bench.now());
  bench.advance(10 * kMs);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled);
  EXPECT_EQ(bench.sim_drive->nmt_state(), NmtState::kPreOperational);
  EXPECT_EQ(bench.sim_drive->od().get(0x1016, 1), 0U);
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_NE(fb.state, DriveState::kEnabled);
  EXPECT_FALSE(fb.header.valid);
}

TEST_F(DriveTest, OurHeartbeatArmsTheDrivesConsumerAtOnce) {
  activate();
  // CiA 301: the drive's consumer arms on the first heartbeat after 0x1016 is
  // written. One goes out right after that write, before the next SDO request.
  const auto& sent = bench.driver_bus->sent;
  const auto is_sdo_request = [](const CanFrame& f) { return f.cob_id() == 0x601; };
  std::size_t i = 0;
  while (i < sent.size() && !(is_sdo_request(sent[i]) && get_u16(&sent[i].data[1]) == 0x1016)) ++i;
  ASSERT_LT(i, sent.size()) << "0x1016 was never written";
  bool heartbeat = false;
  for (++i; i < sent.size() && !is_sdo_request(sent[i]); ++i)
    heartbeat |= sent[i].cob_id() == 0x77F;
  EXPECT_TRUE(heartbeat) << "no heartbeat between the 0x1016 write and the next SDO request";
}

TEST_F(DriveTest, TheDriveNoticesWhenWeDieRightAfterActivate) {
  activate();
  bench.advance(2'000 * kMs);  // no read() at all after activate()
  // Its RPDO timeout (150 ms) and its heartbeat consumer (350 ms) both fired:
  // quick stop (0x6007 = 3), at rest switch on disabled, latched.
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled);
  EXPECT_EQ(bench.sim_drive->comm_error(), kEmcyRpdoTimeout) << "the first cause";
}

TEST_F(DriveTest, TheDriveNoticesWhenWeDie) {
  activate();
  // The daemon stops cycling (no heartbeat, no RPDO): the drive's own
  // supervision takes it out of operation.
  bench.advance(500 * kMs);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  EXPECT_NE(bench.sim_drive->comm_error(), 0U);
}

// ------------------------------------------------------------ the drive's own stall rule
//
// craned stalls (SIGSTOP, a stuck control thread) or dies: the drive must
// stop by itself. Both its signs of life come from the control thread (the
// driver's RT calls): RPDO1 against 0x1400 sub 5, our heartbeat against
// 0x1016. The bench's trolley runs at ~0.3 m/s when the calls stop.

struct StallTest : DriveTest {
  /// Activates with `cfg` and drives the trolley to about 0.3 m/s.
  void move(const Cia402Config& cfg) {
    activate(cfg);
    bench.cycles(20, [&](TimeNs t) {
      drive.read(t);
      drive.command_force(t, bench.v_mps < 0.3 ? 10.0 : 0.0);
    });
    ASSERT_GT(bench.v_mps, 0.25);
    ASSERT_EQ(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  }
  /// EMCY codes the simulated drive sent, oldest first.
  std::vector<std::uint16_t> emcys() const {
    std::vector<std::uint16_t> codes;
    for (const CanFrame& f : bench.devices.sent) {
      if (f.cob_id() == 0x081 && f.len == 8) codes.push_back(get_u16(&f.data[0]));
    }
    return codes;
  }
};

TEST_F(StallTest, ActivateConfiguresTheDrivesOwnStallProtection) {
  auto cfg = test_drive_config();
  cfg.quick_stop_decel_mps2 = 0.5;
  cfg.rpdo_timeout_ms = 200;
  cfg.abort_connection_option = 1;
  activate(cfg);
  auto& od = bench.sim_drive->od();
  EXPECT_EQ(od.get(0x1400, 5), 200U);
  EXPECT_EQ(od.get(0x6007, 0), 1U);
  EXPECT_NEAR(bench.sim_drive->quick_stop_decel_mps2(), 0.5, 1e-4);
  EXPECT_EQ(od.get(0x1016, 1), (127U << 16) | 350U);
}

TEST_F(StallTest, OurCommandsStopTheDriveQuickStopsOnItsRampAndStaysLatched) {
  auto cfg = test_drive_config();
  cfg.rpdo_timeout_ms = 150;
  cfg.drive_consumer_timeout_ms = 1000;  // only the RPDO timeout can fire in this test
  move(cfg);
  const TimeNs last = bench.now();
  const double v0 = bench.v_mps;
  bench.advance(140 * kMs);  // a stall shorter than the timeout: nothing happens
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  bench.advance(20 * kMs);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kQuickStopActive) << "at last RPDO + 150 ms";
  EXPECT_EQ(bench.sim_drive->comm_error(), kEmcyRpdoTimeout);
  EXPECT_EQ(emcys().back(), kEmcyRpdoTimeout);
  // On its ramp (0x6085, 0.3 m/s^2 by default), not faster, not slower.
  bench.advance(500 * kMs);
  const double t_ramp = to_seconds(bench.now() - last) - 0.15;
  EXPECT_NEAR(bench.v_mps, v0 - 0.3 * t_ramp, 0.06);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kQuickStopActive);
  bench.advance(2000 * kMs);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled) << "at rest: 0x605A = 2";
  EXPECT_NEAR(bench.v_mps, 0.0, 0.01);
  // craned resumes: its driver hears the EMCY and latches it.
  DriveFeedback fb = drive.read(bench.now());
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kEmcyRpdoTimeout);
  EXPECT_STREQ(fault_text(fb.fault_code), "RPDO timeout");
  // Commands and enable() alone do not restart it.
  bench.cycles(10, [&](TimeNs t) {
    drive.read(t);
    drive.enable(t);
    drive.command_force(t, 10.0);
  });
  expect_not_enabled(drive.read(bench.now()));
  EXPECT_NEAR(bench.v_mps, 0.0, 0.01);
  // The operator's reset, then enable: it runs again.
  drive.fault_reset(bench.now());
  cycle(2);
  EXPECT_EQ(bench.sim_drive->comm_error(), 0U);
  EXPECT_EQ(drive.read(bench.now()).fault_code, 0U);
  drive.enable(bench.now());
  fb = cycle(4);
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kOperationEnabled);
}

TEST_F(StallTest, OurHeartbeatStopsTheDriveQuickStops) {
  auto cfg = test_drive_config();
  cfg.heartbeat_period_ms = 50;
  cfg.drive_consumer_timeout_ms = 150;
  cfg.rpdo_timeout_ms = 1000;  // only the heartbeat consumer can fire first
  move(cfg);
  bench.advance(250 * kMs);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kQuickStopActive);
  EXPECT_EQ(bench.sim_drive->comm_error(), kEmcyHeartbeat);
  bench.advance(3000 * kMs);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled);
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kEmcyHeartbeat);
}

TEST_F(StallTest, TheRpdoTimeoutCatchesAStalledLoopWhoseHeartbeatGoesOn) {
  // If our heartbeat came from a thread of its own, a stalled control thread
  // would keep it going: the RPDO timeout must catch the stall regardless.
  auto cfg = test_drive_config();
  cfg.rpdo_timeout_ms = 150;
  move(cfg);
  for (int i = 0; i < 20; ++i) {  // 1 s of heartbeats, not one RPDO
    bench.devices.send(make_heartbeat(127, NmtState::kOperational));
    bench.advance(50 * kMs);
  }
  EXPECT_EQ(bench.sim_drive->comm_error(), kEmcyRpdoTimeout);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
}

TEST_F(StallTest, ALoopThatStopsCommandingIsNoStall) {
  // After our own quick stop the loop commands nothing, but it keeps
  // calling read() every cycle: one RPDO per cycle keeps the drive's timer
  // fed, so no communication error is latched.
  auto cfg = test_drive_config();
  cfg.rpdo_timeout_ms = 100;  // the minimum, 2 periods
  move(cfg);
  drive.quick_stop(bench.now());
  const auto keepalives = drive.counters().keepalive_rpdo_sent;
  cycle(60);
  EXPECT_EQ(bench.sim_drive->comm_error(), 0U);
  EXPECT_GE(drive.counters().keepalive_rpdo_sent - keepalives, 59U);
  EXPECT_EQ(bench.sim_drive->state(), Cia402State::kSwitchOnDisabled) << "our quick stop ended";
  // And while commanding, no extra RPDO: one per cycle.
  drive.enable(bench.now());
  cycle(4);
  const auto commanding = [&](TimeNs t) {
    drive.read(t);
    drive.command_force(t, 0.0);
  };
  bench.cycles(1, commanding);
  const auto before = drive.counters().rpdo_sent;
  bench.cycles(10, commanding);
  EXPECT_EQ(drive.counters().rpdo_sent - before, 10U);
}

TEST_F(StallTest, ALoopThatStopsCommandingAnEnabledDriveIsStoppedByIt) {
  // Alive (read() every cycle) but no command while the drive is enabled:
  // no sign of life for the drive's RPDO timeout, as for the sim drive.
  auto cfg = test_drive_config();
  cfg.rpdo_timeout_ms = 150;
  move(cfg);
  read_cycles(4);
  EXPECT_EQ(bench.sim_drive->comm_error(), kEmcyRpdoTimeout);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(drive.read(bench.now()).fault_code, kEmcyRpdoTimeout);
}

TEST_F(DriveTest, PositionAndVelocityCarryTheTimeOfTheFrameThatCarriedBoth) {
  activate();
  bench.cycles(10, [&](TimeNs t) {
    drive.read(t);
    drive.command_force(t, 5.0);
  });
  // Mute TPDO1 (position, velocity): the statusword frame TPDO2 goes on.
  auto& od = bench.sim_drive->od();
  const std::uint32_t cob1 = od.get(0x1800, 1);
  od.set(0x1800, 1, cob1 | 0x80000000U);
  const DriveFeedback before = drive.read(bench.now());
  bench.advance(60 * kMs);
  const DriveFeedback later = drive.read(bench.now());
  // No new position or velocity: the same sample, the same stamp, although
  // a newer frame (TPDO2) arrived meanwhile.
  EXPECT_EQ(later.header.sequence, before.header.sequence);
  EXPECT_EQ(later.header.stamp_ns, before.header.stamp_ns);
  EXPECT_EQ(later.position_m, before.position_m);
  EXPECT_GT(drive.counters().tpdo2_received, 0U);
  // Back on: the stamp is the new frame's, and both quantities are the
  // trolley's at that instant (the bench's point mass, one count apart).
  od.set(0x1800, 1, cob1);
  bench.advance(10 * kMs);
  const DriveFeedback fb = drive.read(bench.now());
  EXPECT_GT(fb.header.sequence, before.header.sequence);
  const CanFrame* tpdo1 = nullptr;
  for (const CanFrame& f : bench.devices.sent) {
    if (f.cob_id() == 0x181) tpdo1 = &f;
  }
  ASSERT_NE(tpdo1, nullptr);
  EXPECT_EQ(fb.header.stamp_ns, tpdo1->stamp_ns);
  const DriveScaling sc = test_drive_config().scaling;
  EXPECT_DOUBLE_EQ(fb.position_m, sc.position_m(get_i32(&tpdo1->data[0])));
  EXPECT_DOUBLE_EQ(fb.velocity_mps, sc.velocity_mps(get_i32(&tpdo1->data[4])));
}

TEST_F(DriveTest, ConfigureBeforeActivate) {
  Cia402Drive fresh(bench.env());
  const Result r = fresh.activate(bench.now());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("configure"), std::string::npos);
}

TEST(DriveActivation, FailsWhenTheBusCannotBeOpened) {
  Bench bench;
  DriverEnvironment env = bench.env();
  env.open_bus = [](const std::string& iface,
                    std::span<const std::uint16_t>) -> std::unique_ptr<CanBus> {
    throw std::runtime_error(iface + ": socket(PF_CAN): Address family not supported");
  };
  Cia402Drive drive(env);
  drive.configure(test_drive_config());
  const Result r = drive.activate(bench.now());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("Address family"), std::string::npos) << r.message;
  EXPECT_NE(drive.read(bench.now()).state, DriveState::kEnabled);
}

TEST(DriveActivation, SdoAbortNamesTheObject) {
  Bench bench(false, false, false);
  bench.bare_node = std::make_unique<sim::SimNode>(bench.devices, 1);  // no CiA 402 objects
  bench.boot_devices();
  Cia402Drive drive(bench.env());
  drive.configure(test_drive_config());
  const Result r = drive.activate(bench.now());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("0x6060:00"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("object does not exist"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("node 1"), std::string::npos) << r.message;
}

TEST(DriveActivation, SdoTimeoutWhenNobodyAnswers) {
  Bench bench(false, false, false);
  Cia402Drive drive(bench.env());
  drive.configure(test_drive_config());
  const TimeNs t0 = bench.now();
  const Result r = drive.activate(t0);
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("timeout"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("0x1017"), std::string::npos) << r.message;
  EXPECT_LE(bench.now() - t0, 200 * kMs) << "gave up after the SDO timeout";
}

TEST(DriveActivation, DriveInFaultIsNotResetByActivate) {
  Bench bench;
  bench.sim_drive->inject(sim::DriveFault::kFaultState, bench.now());
  Cia402Drive drive(bench.env());
  drive.configure(test_drive_config());
  const Result r = drive.activate(bench.now());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("fault"), std::string::npos) << r.message;
  EXPECT_EQ(bench.sim_drive->fault_resets(), 0U);
  for (std::uint16_t cw : bench.controlwords()) EXPECT_EQ(cw & 0x80, 0);
}

TEST(DriveActivation, NoHeartbeatMeansNoActivation) {
  Bench bench;
  bench.sim_drive->heartbeat_muted = true;
  Cia402Drive drive(bench.env());
  drive.configure(test_drive_config());
  const Result r = drive.activate(bench.now());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("heartbeat"), std::string::npos) << r.message;
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
}

TEST(DriveActivation, WithSync) {
  Bench bench;
  Cia402Drive drive(bench.env());
  auto cfg = test_drive_config();
  cfg.sync_period_ms = 50;
  drive.configure(cfg);
  ASSERT_TRUE(drive.activate(bench.now()).ok);
  bench.cycles(10, [&](TimeNs t) { drive.read(t); });
  const auto& sent = bench.driver_bus->sent;
  EXPECT_GE(std::count_if(sent.begin(), sent.end(),
                          [](const CanFrame& f) { return f.cob_id() == 0x080 && f.len == 0; }),
            9);
}

}  // namespace
}  // namespace craned::drivers::canopen
