// CanBus: the one seam between the CANopen code and the wire. SocketCanBus
// (socketcan.hpp) is the real one; VirtualCanNetwork (virtual_bus.hpp) links
// endpoints in-process so that every codec and state machine is tested on a
// host without kernel CAN.
//
// send() and receive() are RT (non-blocking, allocation-free, no logging);
// wait_readable() blocks and is for start-up code (activate) only.
#pragma once

#include <cstdint>

#include "craned/drivers/canopen/can_frame.hpp"

namespace craned::drivers::canopen {

enum class TxStatus : std::uint8_t {
  kOk,
  kQueueFull,  ///< the transmit queue stayed full (ENOBUFS) after bounded retries
  kError,      ///< the interface is gone or down
};

enum class RxStatus : std::uint8_t {
  kFrame,      ///< `out` holds a frame (data or error frame)
  kEmpty,      ///< nothing queued (EAGAIN): the drain is complete
  kMalformed,  ///< a read was discarded (bad size or length); counted, call again
  kError,      ///< the interface is gone or down
};

/// Running counters of a bus endpoint. Monotonic, never reset.
struct BusCounters {
  std::uint64_t rx_frames = 0;     ///< frames handed out by receive()
  std::uint64_t rx_dropped = 0;    ///< frames the kernel dropped for us (SO_RXQ_OVFL)
  std::uint64_t rx_malformed = 0;  ///< reads rejected (size not CAN_MTU/CANFD_MTU, len > 8)
  std::uint64_t rx_errors = 0;     ///< read errors other than EAGAIN
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_queue_full = 0;  ///< sends given up after the ENOBUFS retries
  std::uint64_t tx_errors = 0;
};

class CanBus {
 public:
  virtual ~CanBus() = default;
  /// RT. Queues one frame for transmission.
  virtual TxStatus send(const CanFrame& frame) = 0;
  /// RT. Takes the next received frame; its stamp_ns is put on the caller's
  /// clock (`now` minus the frame's age). Call until kEmpty to drain.
  virtual RxStatus receive(TimeNs now, CanFrame& out) = 0;
  /// Not RT. Blocks until a frame may be readable or `timeout_ns` passed.
  virtual bool wait_readable(TimeNs timeout_ns) = 0;
  virtual const BusCounters& counters() const = 0;
};

}  // namespace craned::drivers::canopen
