// An in-process CAN network for host tests and fuzzing: every frame sent by
// one endpoint is delivered to all the others (optionally filtered by exact
// COB-ID, like SocketCanBus). Time is the network's own, advanced by the test;
// wait_readable() on an empty queue runs the idle hook (a test steps its
// simulated devices there) instead of sleeping.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "craned/drivers/canopen/can_bus.hpp"

namespace craned::drivers::canopen {

class VirtualCanNetwork;

class VirtualCanEndpoint final : public CanBus {
 public:
  TxStatus send(const CanFrame& frame) override;
  RxStatus receive(TimeNs now, CanFrame& out) override;
  bool wait_readable(TimeNs timeout_ns) override;
  const BusCounters& counters() const override { return counters_; }

  /// Exact COB-IDs accepted (empty: all); error frames pass when error_frames.
  void set_filter(std::vector<std::uint16_t> ids, bool error_frames);
  /// Puts a frame straight into this endpoint's receive queue.
  void inject(const CanFrame& frame);
  /// Makes the next receive() report a malformed read.
  void inject_malformed() { ++pending_malformed_; }
  /// Every frame this endpoint sent, oldest first (tests inspect it; reserve
  /// it where a test counts allocations).
  std::vector<CanFrame> sent;
  /// Receive queue capacity in frames; more are dropped and counted in
  /// counters().rx_dropped, like the kernel's socket queue (SO_RXQ_OVFL).
  static constexpr std::size_t kQueueCapacity = 1024;
  /// Fail sends with this status while set.
  std::optional<TxStatus> fail_sends;
  /// Makes receive() return kError while set.
  bool fail_receive = false;
  std::size_t queued() const { return rx_count_; }

 private:
  friend class VirtualCanNetwork;
  explicit VirtualCanEndpoint(VirtualCanNetwork& net) : net_(net), rx_(kQueueCapacity) {}
  bool accepts(const CanFrame& f) const;
  void push(const CanFrame& f);
  VirtualCanNetwork& net_;
  std::vector<CanFrame> rx_;  // ring buffer, allocated once
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  std::vector<std::uint16_t> ids_;
  bool error_frames_ = true;
  int pending_malformed_ = 0;
  BusCounters counters_;
};

class VirtualCanNetwork {
 public:
  /// A new endpoint, owned by the network (stable address).
  VirtualCanEndpoint& endpoint();
  /// As endpoint(), wrapped for code that takes ownership of its bus; the
  /// network must outlive it.
  std::unique_ptr<CanBus> borrowed_endpoint(VirtualCanEndpoint** raw = nullptr);

  TimeNs now() const { return now_; }
  void set_now(TimeNs t) { now_ = t; }
  /// Called by wait_readable() when the waiting endpoint has nothing queued.
  /// Default: advance time by the timeout.
  std::function<void(TimeNs timeout_ns)> idle;
  /// Drop every frame instead of delivering it (a cut cable) while true.
  bool cut = false;

  void deliver(const VirtualCanEndpoint& from, const CanFrame& f);

 private:
  std::vector<std::unique_ptr<VirtualCanEndpoint>> endpoints_;
  TimeNs now_ = 0;
};

}  // namespace craned::drivers::canopen
