#include "craned/drivers/canopen/socketcan.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "craned/drivers/canopen/error_frame.hpp"

namespace craned::drivers::canopen {
namespace {

static_assert(kCanEffFlag == CAN_EFF_FLAG && kCanRtrFlag == CAN_RTR_FLAG &&
              kCanErrFlag == CAN_ERR_FLAG);
static_assert(kCanSffMask == CAN_SFF_MASK && kCanEffMask == CAN_EFF_MASK);
static_assert(sizeof(can_frame) == CAN_MTU && sizeof(canfd_frame) == CANFD_MTU);

[[noreturn]] void fail(const std::string& iface, const char* what, int err) {
  throw std::runtime_error(iface + ": " + what + ": " + std::strerror(err));
}

TimeNs realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

}  // namespace

RxStatus decode_raw_read(const std::uint8_t* buf, long n, bool truncated, CanFrame& out) {
  if (truncated || (n != static_cast<long>(CAN_MTU) && n != static_cast<long>(CANFD_MTU))) {
    return RxStatus::kMalformed;
  }
  canfd_frame in{};
  std::memcpy(&in, buf, static_cast<std::size_t>(n));
  if (in.len > CAN_MAX_DLEN) return RxStatus::kMalformed;  // a CAN FD payload: not CANopen
  out.can_id = in.can_id;
  out.len = in.len;
  out.data = {};
  std::memcpy(out.data.data(), in.data, in.len);
  return RxStatus::kFrame;
}

std::unique_ptr<SocketCanBus> SocketCanBus::open(const std::string& iface,
                                                 const SocketCanOptions& options) {
  if (iface.empty() || iface.size() >= IFNAMSIZ) {
    throw std::runtime_error("CAN interface name '" + iface + "' is empty or longer than " +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) fail(iface, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(fd));

  if (!options.rx_ids.empty()) {
    std::vector<can_filter> filters;
    filters.reserve(options.rx_ids.size());
    for (std::uint16_t id : options.rx_ids) {
      filters.push_back(
          {static_cast<canid_t>(id & CAN_SFF_MASK), CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK});
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
      fail(iface, "setsockopt(CAN_RAW_FILTER)", errno);
    }
  }
  const can_err_mask_t err_mask = options.error_frames ? kUsefulErrorMask : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    fail(iface, "setsockopt(CAN_RAW_ERR_FILTER)", errno);
  }
  const int own = options.receive_own ? 1 : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) {
    fail(iface, "setsockopt(CAN_RAW_RECV_OWN_MSGS)", errno);
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) {
    fail(iface, "setsockopt(SO_RXQ_OVFL)", errno);
  }
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) {
    fail(iface, "setsockopt(SO_TIMESTAMPNS)", errno);
  }

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) fail(iface, "ioctl(SIOCGIFINDEX)", errno);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) fail(iface, "bind", errno);
  return bus;
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

TxStatus SocketCanBus::send(const CanFrame& frame) {
  can_frame out{};
  out.can_id = frame.can_id;
  out.len = frame.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : frame.len;
  std::memcpy(out.data, frame.data.data(), out.len);
  // A full queue (ENOBUFS, EAGAIN) is written again at once, with no wait in
  // between: the retries only catch room freed within these microseconds, and
  // a queue still full is kQueueFull (see kSendRetries in socketcan.hpp).
  for (int attempt = 0;; ++attempt) {
    const ssize_t n = ::write(fd_, &out, CAN_MTU);
    if (n == static_cast<ssize_t>(CAN_MTU)) {
      ++counters_.tx_frames;
      return TxStatus::kOk;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == EINTR) continue;
    if (err != ENOBUFS && err != EAGAIN) {
      ++counters_.tx_errors;
      return TxStatus::kError;
    }
    if (attempt < kSendRetries) continue;
    ++counters_.tx_queue_full;
    return TxStatus::kQueueFull;
  }
}

RxStatus SocketCanBus::receive(TimeNs now, CanFrame& out) {
  canfd_frame in{};
  iovec iov{&in, sizeof in};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;

  ssize_t n;
  do {
    n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return RxStatus::kEmpty;
    ++counters_.rx_errors;
    return RxStatus::kError;
  }

  TimeNs kernel_stamp = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      kernel_stamp = static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      counters_.rx_dropped += drops - last_drop_count_;  // unsigned wrap-around is fine
      last_drop_count_ = drops;
    }
  }

  if (decode_raw_read(reinterpret_cast<const std::uint8_t*>(&in), static_cast<long>(n),
                      (msg.msg_flags & MSG_TRUNC) != 0, out) != RxStatus::kFrame) {
    ++counters_.rx_malformed;
    return RxStatus::kMalformed;
  }
  // Put the kernel's receive time on the caller's clock: now minus its age.
  TimeNs age = 0;
  if (kernel_stamp > 0) {
    age = realtime_now_ns() - kernel_stamp;
    if (age < 0) age = 0;
  }
  out.stamp_ns = now - age;
  ++counters_.rx_frames;
  return RxStatus::kFrame;
}

bool SocketCanBus::wait_readable(TimeNs timeout_ns) {
  if (timeout_ns < 0) timeout_ns = 0;
  pollfd p{fd_, POLLIN, 0};
  timespec ts{static_cast<time_t>(timeout_ns / kNsPerSecond),
              static_cast<long>(timeout_ns % kNsPerSecond)};
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  return r > 0;
}

}  // namespace craned::drivers::canopen
