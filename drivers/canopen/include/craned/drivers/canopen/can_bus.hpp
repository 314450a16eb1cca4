// CanBus: the one seam between the CANopen code and the wire. SocketCanBus
// (socketcan.hpp) is the real one; VirtualCanNetwork (virtual_bus.hpp) links
// endpoints in-process so that every codec and state machine is tested on a
// host without kernel CAN.
//
// send() and receive() are RT (non-blocking, allocation-free, no logging);
// wait_readable() blocks and is for start-up code (activate) only. drain_bus()
// is the one receive loop the drivers and StartupLink share.
#pragma once

#include <concepts>
#include <cstdint>

#include "craned/drivers/canopen/can_frame.hpp"

namespace craned::drivers::canopen {

enum class TxStatus : std::uint8_t {
  kOk,
  kQueueFull,  ///< the queue stayed full after bounded immediate retries: not sent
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

/// What one drain_bus() call saw.
struct DrainResult {
  int malformed = 0;        ///< kMalformed reads (discarded; the bus counted them in rx_malformed)
  bool read_error = false;  ///< receive() returned kError; the drain stopped there
};

/// RT (allocation-free, no logging; as RT as `on_frame`). Drains `bus`: calls
/// receive(now, ...) at most `max_frames` times (every call counts, a kMalformed
/// one too) and hands each received frame, data or error frame
/// (CanFrame::is_error()), to `on_frame(const CanFrame&)`, in arrival order.
/// Stops early on kEmpty (drained) or kError (DrainResult::read_error; no
/// further receive()). kMalformed reads are skipped and counted.
template <std::invocable<const CanFrame&> OnFrame>
DrainResult drain_bus(CanBus& bus, TimeNs now, int max_frames, OnFrame&& on_frame) {
  DrainResult result;
  CanFrame f;
  for (int i = 0; i < max_frames; ++i) {
    const RxStatus st = bus.receive(now, f);
    if (st == RxStatus::kEmpty) break;
    if (st == RxStatus::kMalformed) {
      ++result.malformed;
      continue;
    }
    if (st == RxStatus::kError) {
      result.read_error = true;
      break;
    }
    on_frame(f);
  }
  return result;
}

}  // namespace craned::drivers::canopen
