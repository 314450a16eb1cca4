#include "craned/drivers/canopen/nmt.hpp"

namespace craned::drivers::canopen {

const char* to_string(NmtState s) {
  switch (s) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "?";
}

const char* to_string(HeartbeatConsumer::Status s) {
  switch (s) {
    case HeartbeatConsumer::Status::kWaiting:
      return "waiting";
    case HeartbeatConsumer::Status::kAlive:
      return "alive";
    case HeartbeatConsumer::Status::kNeverSeen:
      return "never seen";
    case HeartbeatConsumer::Status::kLost:
      return "lost";
    case HeartbeatConsumer::Status::kStopped:
      return "stopped";
  }
  return "?";
}

CanFrame make_nmt(NmtCommand command, std::uint8_t node) {
  return make_frame(kCobNmt, {static_cast<std::uint8_t>(command), node});
}

std::optional<NmtRequest> decode_nmt(const CanFrame& f) {
  if (!f.is_standard_data() || f.cob_id() != kCobNmt || f.len != 2) return std::nullopt;
  const auto cs = static_cast<NmtCommand>(f.data[0]);
  switch (cs) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      break;
    default:
      return std::nullopt;
  }
  if (f.data[1] > kMaxNodeId) return std::nullopt;
  return NmtRequest{cs, f.data[1]};
}

CanFrame make_heartbeat(std::uint8_t node, NmtState state) {
  return make_frame(static_cast<std::uint16_t>(kCobHeartbeat + node),
                    {static_cast<std::uint8_t>(state)});
}

std::optional<NmtState> decode_heartbeat(const CanFrame& f, std::uint8_t node) {
  if (!f.is_standard_data() || f.cob_id() != kCobHeartbeat + node || f.len != 1)
    return std::nullopt;
  // Bit 7 is the node-guarding toggle; heartbeats send it as 0.
  switch (f.data[0]) {
    case 0x00:
      return NmtState::kBootUp;
    case 0x04:
      return NmtState::kStopped;
    case 0x05:
      return NmtState::kOperational;
    case 0x7F:
      return NmtState::kPreOperational;
    default:
      return std::nullopt;
  }
}

bool PeriodicTimer::due(TimeNs now) {
  if (period_ns_ <= 0) return false;
  if (!started_ || now >= next_ns_) {
    started_ = true;
    next_ns_ = now + period_ns_;
    return true;
  }
  return false;
}

TxStatus HeartbeatProducer::step(TimeNs now, CanBus& bus, NmtState state) {
  if (!timer_.due(now)) return TxStatus::kOk;
  return bus.send(make_heartbeat(node_, state));
}

TxStatus HeartbeatProducer::send_now(TimeNs now, CanBus& bus, NmtState state) {
  timer_.reset();
  (void)timer_.due(now);  // re-arms from now
  return bus.send(make_heartbeat(node_, state));
}

TxStatus SyncProducer::step(TimeNs now, CanBus& bus) {
  if (!timer_.due(now)) return TxStatus::kOk;
  return bus.send(make_frame(kCobSync, {}));
}

void HeartbeatConsumer::start(TimeNs now, TimeNs first_timeout_ns) {
  started_ = true;
  seen_ = false;
  last_state_.reset();
  never_seen_deadline_ns_ = now + first_timeout_ns;
}

bool HeartbeatConsumer::on_frame(const CanFrame& f) {
  if (!f.is_standard_data() || f.cob_id() != kCobHeartbeat + node_) return false;
  const auto s = decode_heartbeat(f, node_);
  if (!s) {
    ++malformed_;
    return true;
  }
  if (*s == NmtState::kBootUp) ++boot_ups_;
  last_state_ = s;
  seen_ = true;
  last_ns_ = f.stamp_ns;
  return true;
}

HeartbeatConsumer::Status HeartbeatConsumer::status(TimeNs now) const {
  if (!started_) return Status::kStopped;
  if (!seen_) return now > never_seen_deadline_ns_ ? Status::kNeverSeen : Status::kWaiting;
  return now - last_ns_ > timeout_ns_ ? Status::kLost : Status::kAlive;
}

}  // namespace craned::drivers::canopen
