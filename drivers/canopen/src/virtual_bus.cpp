#include "craned/drivers/canopen/virtual_bus.hpp"

#include <algorithm>

namespace craned::drivers::canopen {

TxStatus VirtualCanEndpoint::send(const CanFrame& frame) {
  if (fail_sends) {
    if (*fail_sends == TxStatus::kQueueFull) ++counters_.tx_queue_full;
    if (*fail_sends == TxStatus::kError) ++counters_.tx_errors;
    return *fail_sends;
  }
  CanFrame f = frame;
  f.stamp_ns = net_.now();
  sent.push_back(f);
  ++counters_.tx_frames;
  net_.deliver(*this, f);
  return TxStatus::kOk;
}

RxStatus VirtualCanEndpoint::receive(TimeNs /*now*/, CanFrame& out) {
  if (fail_receive) {
    ++counters_.rx_errors;
    return RxStatus::kError;
  }
  if (pending_malformed_ > 0) {
    --pending_malformed_;
    ++counters_.rx_malformed;
    return RxStatus::kMalformed;
  }
  if (rx_count_ == 0) return RxStatus::kEmpty;
  out = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % kQueueCapacity;
  --rx_count_;
  ++counters_.rx_frames;
  return RxStatus::kFrame;
}

bool VirtualCanEndpoint::wait_readable(TimeNs timeout_ns) {
  if (rx_count_ > 0 || pending_malformed_ > 0) return true;
  if (net_.idle) {
    net_.idle(timeout_ns);
  } else {
    net_.set_now(net_.now() + timeout_ns);
  }
  return rx_count_ > 0;
}

void VirtualCanEndpoint::set_filter(std::vector<std::uint16_t> ids, bool error_frames) {
  ids_ = std::move(ids);
  error_frames_ = error_frames;
}

bool VirtualCanEndpoint::accepts(const CanFrame& f) const {
  if (f.is_error()) return error_frames_;
  if (ids_.empty()) return true;
  if (!f.is_standard_data()) return false;  // exact-id filters also match the EFF and RTR bits
  return std::find(ids_.begin(), ids_.end(), f.cob_id()) != ids_.end();
}

void VirtualCanEndpoint::push(const CanFrame& f) {
  if (rx_count_ == kQueueCapacity) {
    ++counters_.rx_dropped;
    return;
  }
  rx_[(rx_head_ + rx_count_) % kQueueCapacity] = f;
  ++rx_count_;
}

void VirtualCanEndpoint::inject(const CanFrame& frame) {
  push(frame);
}

VirtualCanEndpoint& VirtualCanNetwork::endpoint() {
  endpoints_.push_back(std::unique_ptr<VirtualCanEndpoint>(new VirtualCanEndpoint(*this)));
  return *endpoints_.back();
}

namespace {
// Forwards to an endpoint the network keeps owning.
class BorrowedBus final : public CanBus {
 public:
  explicit BorrowedBus(CanBus& b) : b_(b) {}
  TxStatus send(const CanFrame& f) override { return b_.send(f); }
  RxStatus receive(TimeNs now, CanFrame& out) override { return b_.receive(now, out); }
  bool wait_readable(TimeNs t) override { return b_.wait_readable(t); }
  const BusCounters& counters() const override { return b_.counters(); }

 private:
  CanBus& b_;
};
}  // namespace

std::unique_ptr<CanBus> VirtualCanNetwork::borrowed_endpoint(VirtualCanEndpoint** raw) {
  VirtualCanEndpoint& e = endpoint();
  if (raw) *raw = &e;
  return std::make_unique<BorrowedBus>(e);
}

void VirtualCanNetwork::deliver(const VirtualCanEndpoint& from, const CanFrame& f) {
  if (cut) return;
  // Index loop: a receiver may add endpoints while we deliver.
  for (std::size_t i = 0; i < endpoints_.size(); ++i) {
    VirtualCanEndpoint& e = *endpoints_[i];
    if (&e == &from || !e.accepts(f)) continue;
    e.push(f);
  }
}

}  // namespace craned::drivers::canopen
