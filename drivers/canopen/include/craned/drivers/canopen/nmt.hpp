// CiA 301 network management: NMT commands, SYNC and heartbeat producers,
// and the heartbeat consumer. All stepped with time passed in; RT-safe.
#pragma once

#include <cstdint>
#include <optional>

#include "craned/drivers/canopen/can_bus.hpp"

namespace craned::drivers::canopen {

// COB-ID bases (add the node id where there is one).
inline constexpr std::uint16_t kCobNmt = 0x000;
inline constexpr std::uint16_t kCobSync = 0x080;
inline constexpr std::uint16_t kCobEmcy = 0x080;
inline constexpr std::uint16_t kCobTpdo1 = 0x180;
inline constexpr std::uint16_t kCobRpdo1 = 0x200;
inline constexpr std::uint16_t kCobTpdo2 = 0x280;
inline constexpr std::uint16_t kCobRpdo2 = 0x300;
inline constexpr std::uint16_t kCobSdoTx = 0x580;  ///< server -> client
inline constexpr std::uint16_t kCobSdoRx = 0x600;  ///< client -> server
inline constexpr std::uint16_t kCobHeartbeat = 0x700;

inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

/// States as a heartbeat reports them.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

const char* to_string(NmtState s);

/// NMT command frame `[cs, node]`; node 0 addresses every node.
CanFrame make_nmt(NmtCommand command, std::uint8_t node);
/// Decodes an NMT command frame (COB-ID 0, length 2, known command).
struct NmtRequest {
  NmtCommand command;
  std::uint8_t node;
};
std::optional<NmtRequest> decode_nmt(const CanFrame& f);

CanFrame make_heartbeat(std::uint8_t node, NmtState state);
/// The state in a heartbeat of `node`; nullopt unless the frame is a standard
/// data frame 0x700+node with exactly one byte holding a known state.
std::optional<NmtState> decode_heartbeat(const CanFrame& f, std::uint8_t node);

/// Sends something every `period_ns` when stepped (the first at the first step).
class PeriodicTimer {
 public:
  explicit PeriodicTimer(TimeNs period_ns = 0) : period_ns_(period_ns) {}
  void set_period(TimeNs period_ns) { period_ns_ = period_ns; }
  void reset() { started_ = false; }
  /// True when a period is due at `now`; then re-arms from `now` (no bursts
  /// after a late step). A zero period is never due.
  bool due(TimeNs now);

 private:
  TimeNs period_ns_;
  TimeNs next_ns_ = 0;
  bool started_ = false;
};

/// Our heartbeat, so that a drive consuming it (0x1016) can tell we died.
class HeartbeatProducer {
 public:
  HeartbeatProducer(std::uint8_t node, TimeNs period_ns) : node_(node), timer_(period_ns) {}
  /// RT. Sends when due; returns kOk when nothing was due.
  TxStatus step(TimeNs now, CanBus& bus, NmtState state = NmtState::kOperational);
  /// Sends one now and restarts the period from `now`.
  TxStatus send_now(TimeNs now, CanBus& bus, NmtState state = NmtState::kOperational);

 private:
  std::uint8_t node_;
  PeriodicTimer timer_;
};

/// SYNC producer (length 0, no counter). Period 0 switches it off.
class SyncProducer {
 public:
  explicit SyncProducer(TimeNs period_ns) : timer_(period_ns) {}
  TxStatus step(TimeNs now, CanBus& bus);

 private:
  PeriodicTimer timer_;
};

/// Watches the heartbeat of one node. A CiA 301 consumer is armed only by
/// the first heartbeat; this one also has a "never seen" deadline from
/// start(), so a node that never speaks is a failure too.
class HeartbeatConsumer {
 public:
  enum class Status : std::uint8_t {
    kWaiting,    ///< started, no heartbeat yet, deadline not passed
    kAlive,      ///< last heartbeat within the timeout
    kNeverSeen,  ///< the first-heartbeat deadline passed
    kLost,       ///< heartbeats stopped for longer than the timeout
    kStopped,    ///< not started
  };

  HeartbeatConsumer() = default;
  HeartbeatConsumer(std::uint8_t node, TimeNs timeout_ns) : node_(node), timeout_ns_(timeout_ns) {}
  /// Arms the never-seen deadline at now + first_timeout_ns.
  void start(TimeNs now, TimeNs first_timeout_ns);
  void stop() { started_ = false; }
  /// RT. Returns true when `f` was a heartbeat of our node (valid or not).
  bool on_frame(const CanFrame& f);
  /// RT.
  Status status(TimeNs now) const;
  std::optional<NmtState> last_state() const { return last_state_; }
  std::uint64_t boot_ups() const { return boot_ups_; }
  std::uint64_t malformed() const { return malformed_; }

 private:
  std::uint8_t node_ = 0;
  TimeNs timeout_ns_ = 0;
  bool started_ = false;
  TimeNs never_seen_deadline_ns_ = 0;
  bool seen_ = false;
  TimeNs last_ns_ = 0;
  std::optional<NmtState> last_state_;
  std::uint64_t boot_ups_ = 0;
  std::uint64_t malformed_ = 0;
};

const char* to_string(HeartbeatConsumer::Status s);

}  // namespace craned::drivers::canopen
