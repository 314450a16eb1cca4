// Simulated CANopen devices, part 1: an object dictionary with an expedited
// SDO server, and SimNode, the NMT / heartbeat / PDO machinery a simulated
// slave shares (boot-up, heartbeat producer 0x1017, heartbeat consumer
// 0x1016, PDO communication and mapping 0x1400/0x1600/0x1800/0x1A00 as
// configured over SDO, SYNC-counted or event-timed TPDOs, and the RPDO
// deadline monitoring of CiA 301: an RPDO's event timer 0x1400+n sub 5 is
// its receive timeout, armed by the first RPDO received while operational).
//
// Used by tools/crane-drive-sim (on SocketCAN) and by the unit tests (on the
// virtual bus). Not part of the daemon; not RT (it allocates).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "craned/drivers/canopen/can_bus.hpp"
#include "craned/drivers/canopen/nmt.hpp"

namespace craned::drivers::canopen::sim {

enum class Access : std::uint8_t { kRead, kWrite, kReadWrite };

struct OdEntry {
  std::uint32_t value = 0;
  std::uint8_t size = 4;  ///< bytes
  Access access = Access::kReadWrite;
  bool mappable = false;
};

class ObjectDictionary {
 public:
  void add(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
           Access access = Access::kReadWrite, bool mappable = false);
  bool has(std::uint16_t index, std::uint8_t sub) const;
  bool has_index(std::uint16_t index) const;
  OdEntry* find(std::uint16_t index, std::uint8_t sub);
  const OdEntry* find(std::uint16_t index, std::uint8_t sub) const;
  std::uint32_t get(std::uint16_t index, std::uint8_t sub) const;
  /// Sets a value from the application side (no access check).
  void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value);

  /// Called before an SDO write is stored; returns 0 to accept or an abort code.
  std::function<std::uint32_t(std::uint16_t index, std::uint8_t sub, std::uint32_t value)>
      check_write;
  /// Called after an SDO write was stored.
  std::function<void(std::uint16_t index, std::uint8_t sub, std::uint32_t value)> on_write;

  /// Answers one SDO request (frame to 0x600+node); nullopt for frames that
  /// need no answer (a client's abort) or that are not SDO requests.
  std::optional<CanFrame> serve_sdo(const CanFrame& request, std::uint8_t node);

 private:
  static std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
    return (static_cast<std::uint32_t>(index) << 8) | sub;
  }
  std::map<std::uint32_t, OdEntry> entries_;
};

/// Receives "key":value fields of one event (without braces); the simulator
/// prints them as a JSON line.
using EventSink = std::function<void(TimeNs now, const std::string& fields)>;

class SimNode {
 public:
  SimNode(CanBus& bus, std::uint8_t node);
  virtual ~SimNode() = default;

  /// Boot-up: sends the boot-up heartbeat and enters pre-operational.
  void boot(TimeNs now);
  /// Every frame seen on the bus.
  void on_frame(const CanFrame& f, TimeNs now);
  /// Periodic work: heartbeat, event-timed TPDOs, consumer heartbeat check.
  void step(TimeNs now);

  std::uint8_t node() const { return node_; }
  NmtState nmt_state() const { return nmt_; }
  ObjectDictionary& od() { return od_; }

  /// Fault switches common to every node.
  bool silent = false;           ///< sends nothing at all (its receiver still works)
  bool deaf = false;             ///< receives nothing (with silent: off the bus)
  bool heartbeat_muted = false;  ///< sends no heartbeat (the rest goes on)
  EventSink on_event;

 protected:
  void emit(TimeNs now, const std::string& fields) const;
  void send(const CanFrame& f);
  /// Adds 0x1017, 0x1016 and PDO n (1-based) communication/mapping entries.
  void add_tpdo(int n, std::vector<std::uint32_t> default_mapping, std::uint8_t transmission,
                std::uint16_t event_ms);
  void add_rpdo(int n, std::vector<std::uint32_t> default_mapping);
  /// Packs TPDO n from the mapped objects and sends it (if valid and operational).
  void send_tpdo(int n, TimeNs now);
  /// A mapped object changed: event-driven TPDOs that map it go out now.
  void object_changed(std::uint16_t index, TimeNs now);
  /// The consumed heartbeat (0x1016) timed out and has not come back.
  bool consumer_lost() const { return consumer_tripped_; }

  // Hooks for the profile.
  virtual void on_nmt_change(NmtState from, NmtState to, TimeNs now) {
    (void)from, (void)to, (void)now;
  }
  virtual void on_rpdo(int n, TimeNs now) { (void)n, (void)now; }
  virtual void on_consumer_timeout(std::uint8_t producer, TimeNs now) { (void)producer, (void)now; }
  /// RPDO n (1-based) was not received for its event timer (0x1400+n-1 sub 5)
  /// while operational. Once per silence: re-armed by the next RPDO.
  virtual void on_rpdo_timeout(int n, TimeNs now) { (void)n, (void)now; }
  virtual void on_step(TimeNs now) { (void)now; }
  /// Extra checks on SDO writes (0 = accept, else an abort code).
  virtual std::uint32_t check_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
    (void)index, (void)sub, (void)value;
    return 0;
  }
  virtual void on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, TimeNs now) {
    (void)index, (void)sub, (void)value, (void)now;
  }

  CanBus& bus_;
  std::uint8_t node_;
  NmtState nmt_ = NmtState::kBootUp;
  ObjectDictionary od_;

 private:
  void set_nmt(NmtState s, TimeNs now);
  std::uint32_t check_pdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value);
  void receive_rpdo(int n, const CanFrame& f, TimeNs now);
  struct TpdoTimer {
    TimeNs next_ns = 0;
    int syncs = 0;
  };
  std::map<int, TpdoTimer> tpdo_timers_;
  std::vector<int> tpdos_;
  std::vector<int> rpdos_;
  TimeNs next_heartbeat_ns_ = 0;
  TimeNs last_now_ = 0;
  // RPDO deadline monitoring, per RPDO.
  struct RpdoWatch {
    bool armed = false;  ///< an RPDO was received since operational
    bool tripped = false;
    TimeNs last_ns = 0;
  };
  std::map<int, RpdoWatch> rpdo_watch_;
  // Heartbeat consumer (0x1016 sub 1 only).
  bool consumer_seen_ = false;
  bool consumer_tripped_ = false;
  TimeNs consumer_last_ns_ = 0;
};

}  // namespace craned::drivers::canopen::sim
