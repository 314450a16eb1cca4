#include "craned/drivers/canopen/sim/object_dictionary.hpp"

#include <cstdio>

#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/sdo.hpp"

namespace craned::drivers::canopen::sim {
namespace {
constexpr TimeNs kMs = 1'000'000;
constexpr std::uint32_t kPdoInvalid = 0x80000000U;
constexpr std::uint16_t tpdo_comm(int n) {
  return static_cast<std::uint16_t>(0x1800 + n - 1);
}
constexpr std::uint16_t tpdo_map(int n) {
  return static_cast<std::uint16_t>(0x1A00 + n - 1);
}
constexpr std::uint16_t rpdo_comm(int n) {
  return static_cast<std::uint16_t>(0x1400 + n - 1);
}
constexpr std::uint16_t rpdo_map(int n) {
  return static_cast<std::uint16_t>(0x1600 + n - 1);
}
constexpr std::uint16_t tpdo_cob(int n, std::uint8_t node) {
  return static_cast<std::uint16_t>(0x180 + 0x100 * (n - 1) + node);
}
constexpr std::uint16_t rpdo_cob(int n, std::uint8_t node) {
  return static_cast<std::uint16_t>(0x200 + 0x100 * (n - 1) + node);
}
}  // namespace

// ------------------------------------------------------------ ObjectDictionary

void ObjectDictionary::add(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                           std::uint8_t size, Access access, bool mappable) {
  entries_[key(index, sub)] = OdEntry{value, size, access, mappable};
}

bool ObjectDictionary::has(std::uint16_t index, std::uint8_t sub) const {
  return entries_.count(key(index, sub)) != 0;
}

bool ObjectDictionary::has_index(std::uint16_t index) const {
  const auto it = entries_.lower_bound(key(index, 0));
  return it != entries_.end() && (it->first >> 8) == index;
}

OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) {
  const auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

const OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t sub) const {
  const auto it = entries_.find(key(index, sub));
  return it == entries_.end() ? nullptr : &it->second;
}

std::uint32_t ObjectDictionary::get(std::uint16_t index, std::uint8_t sub) const {
  const OdEntry* e = find(index, sub);
  return e ? e->value : 0;
}

void ObjectDictionary::set(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
  if (OdEntry* e = find(index, sub)) e->value = value;
}

std::optional<CanFrame> ObjectDictionary::serve_sdo(const CanFrame& req, std::uint8_t node) {
  const auto reply_cob = static_cast<std::uint16_t>(kCobSdoTx + node);
  if (!req.is_standard_data() || req.cob_id() != kCobSdoRx + node || req.len != 8)
    return std::nullopt;
  const std::uint8_t cmd = req.data[0];
  const std::uint16_t index = get_u16(&req.data[1]);
  const std::uint8_t sub = req.data[3];
  const auto abort = [&](std::uint32_t code) {
    return make_sdo_abort(reply_cob, index, sub, code);
  };
  if (cmd == 0x80) return std::nullopt;  // the client aborted

  OdEntry* e = find(index, sub);
  const bool upload = cmd == 0x40;
  const bool download = (cmd & 0xE0) == 0x20;
  if (!upload && !download) return abort(kSdoAbortBadCommand);
  if (!e) return abort(has_index(index) ? kSdoAbortNoSubindex : kSdoAbortNoObject);

  if (upload) {
    if (e->access == Access::kWrite) return abort(kSdoAbortWriteOnly);
    CanFrame f;
    f.can_id = reply_cob;
    f.len = 8;
    f.data[0] = static_cast<std::uint8_t>(0x43 | ((4 - e->size) << 2));
    put_u16(&f.data[1], index);
    f.data[3] = sub;
    put_u32(&f.data[4], e->value);
    return f;
  }
  if ((cmd & 0x02) == 0) return abort(kSdoAbortBadCommand);  // segmented: not supported
  if (e->access == Access::kRead) return abort(kSdoAbortReadOnly);
  const std::uint8_t n = (cmd & 0x01) ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 4;
  if (n != e->size) return abort(kSdoAbortLength);
  std::uint32_t v = get_u32(&req.data[4]);
  if (n < 4) v &= (1U << (8 * n)) - 1U;
  if (check_write) {
    if (const std::uint32_t code = check_write(index, sub, v); code != 0) return abort(code);
  }
  e->value = v;
  if (on_write) on_write(index, sub, v);
  CanFrame f;
  f.can_id = reply_cob;
  f.len = 8;
  f.data[0] = 0x60;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  return f;
}

// ------------------------------------------------------------ SimNode

SimNode::SimNode(CanBus& bus, std::uint8_t node) : bus_(bus), node_(node) {
  od_.add(0x1000, 0, 0, 4, Access::kRead);  // device type, set by the profile
  od_.add(0x1001, 0, 0, 1, Access::kRead);  // error register
  od_.add(0x1016, 0, 1, 1, Access::kRead);
  od_.add(0x1016, 1, 0, 4);  // consumer: (node << 16) | ms
  od_.add(0x1017, 0, 0, 2);  // producer heartbeat, ms
  od_.check_write = [this](std::uint16_t i, std::uint8_t s, std::uint32_t v) {
    if (const std::uint32_t code = check_pdo_write(i, s, v); code != 0) return code;
    return check_od_write(i, s, v);
  };
  od_.on_write = [this](std::uint16_t i, std::uint8_t s, std::uint32_t v) {
    if (i == 0x1016) consumer_seen_ = false;  // re-armed by the next heartbeat
    on_od_write(i, s, v, last_now_);
  };
}

void SimNode::emit(TimeNs now, const std::string& fields) const {
  if (on_event) on_event(now, fields);
}

void SimNode::send(const CanFrame& f) {
  if (silent) return;
  (void)bus_.send(f);
}

void SimNode::boot(TimeNs now) {
  nmt_ = NmtState::kBootUp;
  rpdo_watch_.clear();
  consumer_seen_ = false;
  consumer_tripped_ = false;
  send(make_heartbeat(node_, NmtState::kBootUp));
  emit(now, "\"event\":\"boot-up\"");
  set_nmt(NmtState::kPreOperational, now);
  next_heartbeat_ns_ = now;
}

void SimNode::set_nmt(NmtState s, TimeNs now) {
  if (s == nmt_) return;
  const NmtState from = nmt_;
  nmt_ = s;
  emit(now, std::string("\"event\":\"nmt\",\"state\":\"") + to_string(s) + "\"");
  if (s != NmtState::kOperational) rpdo_watch_.clear();  // PDOs stop: so does their watch
  on_nmt_change(from, s, now);
  if (s == NmtState::kOperational) {
    for (int n : tpdos_) {
      tpdo_timers_[n] = TpdoTimer{now, 0};
      send_tpdo(n, now);
    }
  }
}

void SimNode::add_tpdo(int n, std::vector<std::uint32_t> mapping, std::uint8_t transmission,
                       std::uint16_t event_ms) {
  od_.add(tpdo_comm(n), 0, 5, 1, Access::kRead);
  od_.add(tpdo_comm(n), 1, tpdo_cob(n, node_), 4);
  od_.add(tpdo_comm(n), 2, transmission, 1);
  od_.add(tpdo_comm(n), 5, event_ms, 2);
  od_.add(tpdo_map(n), 0, static_cast<std::uint32_t>(mapping.size()), 1);
  for (std::uint8_t i = 1; i <= 8; ++i) {
    od_.add(tpdo_map(n), i, i <= mapping.size() ? mapping[i - 1U] : 0, 4);
  }
  tpdos_.push_back(n);
}

void SimNode::add_rpdo(int n, std::vector<std::uint32_t> mapping) {
  od_.add(rpdo_comm(n), 0, 5, 1, Access::kRead);
  od_.add(rpdo_comm(n), 1, rpdo_cob(n, node_), 4);
  od_.add(rpdo_comm(n), 2, 255, 1);
  od_.add(rpdo_comm(n), 5, 0, 2);  // event timer = receive timeout, ms (0: off)
  od_.add(rpdo_map(n), 0, static_cast<std::uint32_t>(mapping.size()), 1);
  for (std::uint8_t i = 1; i <= 8; ++i) {
    od_.add(rpdo_map(n), i, i <= mapping.size() ? mapping[i - 1U] : 0, 4);
  }
  rpdos_.push_back(n);
}

std::uint32_t SimNode::check_pdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) {
  const bool tmap = index >= 0x1A00 && index < 0x1A00 + 4;
  const bool rmap = index >= 0x1600 && index < 0x1600 + 4;
  if (!tmap && !rmap) return 0;
  const auto comm =
      static_cast<std::uint16_t>(tmap ? 0x1800 + (index - 0x1A00) : 0x1400 + (index - 0x1600));
  // Mapping may change only while the PDO is invalid (CiA 301).
  if ((od_.get(comm, 1) & kPdoInvalid) == 0) return kSdoAbortDeviceState;
  if (sub == 0) {
    std::uint32_t bits = 0;
    for (std::uint8_t i = 1; i <= value && i <= 8; ++i) bits += od_.get(index, i) & 0xFF;
    if (value > 8 || bits > 64) return 0x06040042;  // PDO length exceeded
    return 0;
  }
  if (od_.get(index, 0) != 0) return kSdoAbortDeviceState;  // sub 0 must be 0 while mapping
  const auto obj = static_cast<std::uint16_t>(value >> 16);
  const auto osub = static_cast<std::uint8_t>(value >> 8);
  const auto bits = static_cast<std::uint8_t>(value);
  const OdEntry* e = od_.find(obj, osub);
  if (!e) return kSdoAbortNoObject;
  if (!e->mappable || bits != e->size * 8) return kSdoAbortNotMappable;
  return 0;
}

void SimNode::send_tpdo(int n, TimeNs now) {
  (void)now;
  if (nmt_ != NmtState::kOperational) return;
  const std::uint32_t cob = od_.get(tpdo_comm(n), 1);
  if (cob & kPdoInvalid) return;
  CanFrame f;
  f.can_id = cob & kCanSffMask;
  const std::uint32_t count = od_.get(tpdo_map(n), 0);
  std::size_t pos = 0;
  for (std::uint8_t i = 1; i <= count && i <= 8; ++i) {
    const std::uint32_t m = od_.get(tpdo_map(n), i);
    const std::size_t bytes = (m & 0xFF) / 8;
    const std::uint32_t v =
        od_.get(static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8));
    for (std::size_t b = 0; b < bytes && pos < 8; ++b)
      f.data[pos++] = static_cast<std::uint8_t>(v >> (8 * b));
  }
  f.len = static_cast<std::uint8_t>(pos);
  send(f);
}

void SimNode::object_changed(std::uint16_t index, TimeNs now) {
  for (int n : tpdos_) {
    const std::uint32_t type = od_.get(tpdo_comm(n), 2);
    if (type < 254) continue;
    const std::uint32_t count = od_.get(tpdo_map(n), 0);
    for (std::uint8_t i = 1; i <= count && i <= 8; ++i) {
      if ((od_.get(tpdo_map(n), i) >> 16) == index) {
        send_tpdo(n, now);
        break;
      }
    }
  }
}

void SimNode::receive_rpdo(int n, const CanFrame& f, TimeNs now) {
  const std::uint32_t count = od_.get(rpdo_map(n), 0);
  std::size_t need = 0;
  for (std::uint8_t i = 1; i <= count && i <= 8; ++i) need += (od_.get(rpdo_map(n), i) & 0xFF) / 8;
  if (f.len < need) {
    Emcy e;
    e.code = 0x8210;  // PDO not processed due to length error
    send(make_emcy(node_, e));
    emit(now, "\"event\":\"rpdo-length-error\",\"len\":" + std::to_string(f.len));
    return;
  }
  std::size_t pos = 0;
  for (std::uint8_t i = 1; i <= count && i <= 8; ++i) {
    const std::uint32_t m = od_.get(rpdo_map(n), i);
    const std::size_t bytes = (m & 0xFF) / 8;
    std::uint32_t v = 0;
    for (std::size_t b = 0; b < bytes; ++b)
      v |= static_cast<std::uint32_t>(f.data[pos++]) << (8 * b);
    od_.set(static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8), v);
  }
  RpdoWatch& w = rpdo_watch_[n];
  w.armed = true;
  w.tripped = false;
  w.last_ns = now;
  on_rpdo(n, now);
}

void SimNode::on_frame(const CanFrame& f, TimeNs now) {
  last_now_ = now;
  if (deaf || !f.is_standard_data()) return;
  const std::uint16_t id = f.cob_id();
  if (const auto nmt = decode_nmt(f)) {
    if (nmt->node != 0 && nmt->node != node_) return;
    switch (nmt->command) {
      case NmtCommand::kStart:
        set_nmt(NmtState::kOperational, now);
        break;
      case NmtCommand::kStop:
        set_nmt(NmtState::kStopped, now);
        break;
      case NmtCommand::kEnterPreOperational:
        set_nmt(NmtState::kPreOperational, now);
        break;
      case NmtCommand::kResetNode:
      case NmtCommand::kResetCommunication:
        boot(now);
        break;
    }
    return;
  }
  if (id == kCobSdoRx + node_) {
    if (nmt_ == NmtState::kStopped) return;
    const auto reply = od_.serve_sdo(f, node_);
    if (reply) {
      send(*reply);
      if (reply->data[0] == 0x80) {
        char buf[96];
        std::snprintf(buf, sizeof buf,
                      "\"event\":\"sdo-abort\",\"index\":\"0x%04X\",\"sub\":%u,\"code\":\"0x%08X\"",
                      get_u16(&f.data[1]), f.data[3], get_u32(&reply->data[4]));
        emit(now, buf);
      }
    }
    return;
  }
  if (id == kCobSync) {
    if (nmt_ != NmtState::kOperational) return;
    for (int n : tpdos_) {
      const std::uint32_t type = od_.get(tpdo_comm(n), 2);
      if (type < 1 || type > 240) continue;
      TpdoTimer& t = tpdo_timers_[n];
      if (++t.syncs >= static_cast<int>(type)) {
        t.syncs = 0;
        send_tpdo(n, now);
      }
    }
    return;
  }
  for (int n : rpdos_) {
    const std::uint32_t cob = od_.get(rpdo_comm(n), 1);
    if ((cob & kPdoInvalid) == 0 && id == (cob & kCanSffMask)) {
      if (nmt_ == NmtState::kOperational) receive_rpdo(n, f, now);
      return;
    }
  }
  const std::uint32_t consumer = od_.get(0x1016, 1);
  const auto producer = static_cast<std::uint8_t>((consumer >> 16) & 0x7F);
  if ((consumer & 0xFFFF) != 0 && producer != 0 && decode_heartbeat(f, producer)) {
    consumer_seen_ = true;
    consumer_last_ns_ = now;
  }
}

void SimNode::step(TimeNs now) {
  const std::uint32_t hb_ms = od_.get(0x1017, 0);
  if (hb_ms > 0 && now >= next_heartbeat_ns_ && nmt_ != NmtState::kBootUp) {
    next_heartbeat_ns_ = now + static_cast<TimeNs>(hb_ms) * kMs;
    if (!heartbeat_muted) send(make_heartbeat(node_, nmt_));
  }
  if (nmt_ == NmtState::kOperational) {
    for (int n : tpdos_) {
      const std::uint32_t type = od_.get(tpdo_comm(n), 2);
      const std::uint32_t ev = od_.get(tpdo_comm(n), 5);
      if (type < 254 || ev == 0) continue;
      TpdoTimer& t = tpdo_timers_[n];
      if (now >= t.next_ns) {
        t.next_ns = now + static_cast<TimeNs>(ev) * kMs;
        send_tpdo(n, now);
      }
    }
  }
  if (nmt_ == NmtState::kOperational) {
    for (auto& [n, w] : rpdo_watch_) {
      if (od_.get(rpdo_comm(n), 1) & kPdoInvalid) {
        w.armed = false;  // an invalid PDO is not there: nothing to watch
        continue;
      }
      const TimeNs limit = static_cast<TimeNs>(od_.get(rpdo_comm(n), 5)) * kMs;
      if (limit > 0 && w.armed && !w.tripped && now - w.last_ns > limit) {
        w.tripped = true;
        emit(now, "\"event\":\"rpdo-timeout\",\"rpdo\":" + std::to_string(n) +
                      ",\"timeout_ms\":" + std::to_string(limit / kMs));
        on_rpdo_timeout(n, now);
      }
    }
  }
  const std::uint32_t consumer = od_.get(0x1016, 1);
  const TimeNs timeout = static_cast<TimeNs>(consumer & 0xFFFF) * kMs;
  if (timeout > 0 && consumer_seen_ && !consumer_tripped_ && now - consumer_last_ns_ > timeout) {
    consumer_tripped_ = true;
    emit(now, "\"event\":\"consumer-heartbeat-timeout\",\"producer\":" +
                  std::to_string((consumer >> 16) & 0x7F));
    on_consumer_timeout(static_cast<std::uint8_t>((consumer >> 16) & 0x7F), now);
  }
  if (consumer_tripped_ && consumer_seen_ && now - consumer_last_ns_ <= timeout)
    consumer_tripped_ = false;
  on_step(now);
}

}  // namespace craned::drivers::canopen::sim
