#include "craned/metrics/metrics_service.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <prometheus/exposer.h>
#include <prometheus/registry.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace craned::metrics {

std::string probe_listen(const std::string& host, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::string("socket: ") + std::strerror(errno);
  const int on = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  std::string why;
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    why = "not an IPv4 address";
  } else if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    why = std::strerror(errno);
  }
  ::close(fd);
  return why;
}

MetricsService::MetricsService(daemon::MetricsQueue& queue, double period_s,
                               std::chrono::milliseconds poll)
    : queue_(queue),
      poll_(poll),
      registry_(std::make_shared<prometheus::Registry>()),
      sink_(std::make_unique<MetricsSink>(*registry_, period_s)) {}

void MetricsService::serve(const daemon::MetricsConfig& config) {
  if (exposer_ || started_) throw std::logic_error("MetricsService::serve: once, before start()");
  const std::string address = config.host + ":" + std::to_string(config.port);
  const std::string what = "metrics.listen " + address + ": cannot serve /metrics: ";
  // civetweb says only "possible problem binding to port": find the reason first.
  if (const std::string why = probe_listen(config.host, config.port); !why.empty()) {
    throw MetricsBindError(what + why);
  }
  try {
    // Two workers; a client that stalls a request is dropped after 5 s.
    exposer_ = std::make_unique<prometheus::Exposer>(std::vector<std::string>{
        "listening_ports", address, "num_threads", "2", "request_timeout_ms", "5000"});
  } catch (const std::exception& e) {
    throw MetricsBindError(what + e.what());
  }
  exposer_->RegisterCollectable(registry_);
  address_ = address;
}

MetricsService::~MetricsService() {
  stop();
}

void MetricsService::add_poller(std::function<void(MetricsSink&)> fn) {
  pollers_.push_back(std::move(fn));
}

void MetricsService::start() {
  if (started_) return;
  started_ = true;
  thread_ = std::thread([this] { main(); });
}

void MetricsService::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
  if (started_ && !stopped_) {
    stopped_ = true;
    drain_once();  // the loop's last records
  }
  exposer_.reset();  // stops the HTTP server and joins its threads
}

std::string MetricsService::text() const {
  return to_text(*registry_);
}

void MetricsService::drain_once() {
  daemon::MetricsRecord r;
  while (queue_.try_pop(r)) sink_->consume(r);
  for (const auto& fn : pollers_) fn(*sink_);
}

void MetricsService::main() {
  while (!stopping_) {
    drain_once();
    std::this_thread::sleep_for(poll_);
  }
}

}  // namespace craned::metrics
