// SocketCanBus: a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) on one
// interface, non-blocking, with exact-id receive filters, the useful error
// frames switched on, SO_RXQ_OVFL (kernel drop counter) and SO_TIMESTAMPNS
// (per-frame receive time). open() runs at start-up; send()/receive() are RT.
//
// The kernel stamps its running drop count on every frame it queues, so
// counters().rx_dropped learns about drops with the first frame queued after
// them.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "craned/drivers/canopen/can_bus.hpp"

namespace craned::drivers::canopen {

struct SocketCanOptions {
  /// Standard COB-IDs to receive (exact match on id, RTR and EFF bits).
  /// Empty: receive every frame.
  std::span<const std::uint16_t> rx_ids;
  /// Subscribe to error frames of kUsefulErrorMask.
  bool error_frames = true;
  /// Also receive the frames this socket sent (tests).
  bool receive_own = false;
};

/// RT. Checks one raw read of `n` bytes (a struct can_frame, or a
/// canfd_frame carrying at most 8 bytes) and copies it into `out` (without a
/// stamp). kMalformed when n is neither CAN_MTU (16) nor CANFD_MTU (72), when
/// the read was truncated, or when len > 8.
RxStatus decode_raw_read(const std::uint8_t* buf, long n, bool truncated, CanFrame& out);

class SocketCanBus final : public CanBus {
 public:
  /// Opens and binds; throws std::runtime_error naming the interface and the
  /// failing call (e.g. "can0: socket(PF_CAN): Address family not supported").
  static std::unique_ptr<SocketCanBus> open(const std::string& iface,
                                            const SocketCanOptions& options);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  TxStatus send(const CanFrame& frame) override;
  RxStatus receive(TimeNs now, CanFrame& out) override;
  bool wait_readable(TimeNs timeout_ns) override;
  const BusCounters& counters() const override { return counters_; }
  int fd() const { return fd_; }

  /// send() on a full transmit queue (ENOBUFS from the qdisc or driver
  /// queue, EAGAIN from the socket's send buffer): it writes again at once, up
  /// to kSendRetries times (1 + kSendRetries writes in all), never waiting, so
  /// the retries only catch room freed within those few microseconds; they do
  /// not wait for the queue to drain (poll(POLLOUT) cannot either: on a CAN raw
  /// socket it sees only the socket's send buffer). A queue still full is
  /// reported as kQueueFull and counted in counters().tx_queue_full; the caller
  /// drops the frame or sends it again on its next cycle.
  static constexpr int kSendRetries = 3;

 private:
  explicit SocketCanBus(int fd) : fd_(fd) {}
  int fd_ = -1;
  std::uint32_t last_drop_count_ = 0;
  BusCounters counters_;
};

}  // namespace craned::drivers::canopen
