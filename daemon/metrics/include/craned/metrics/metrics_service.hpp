// MetricsService: craned's Prometheus endpoint. It owns the registry, the
// MetricsSink that fills it, the HTTP exposer (prometheus-cpp's civetweb
// server: GET /metrics on metrics.listen) and the metrics thread, which
// every `poll` drains the control loop's MetricsQueue into the sink and runs
// the pollers (the DDS bridge's and the EventHub's counters).
//
// The real-time loop only ever try_push()es into the queue: when this thread
// stalls (a slow scrape holding a histogram's lock, a stopped process part)
// the queue fills, the loop drops the record and counts it
// (LoopCounters::metrics_dropped), and the cycle goes on unchanged.
//
// Start-up: serve() binds the listen address, so a port in use or an
// address not on this machine fails before anything moves (MetricsBindError
// naming the address; craned exits 1). Without serve() (the tests of the
// thread) nothing listens; text() gives what a scrape would.
//
// Threads: construct, serve(), add_poller(), start() and stop() on the start-up
// thread; the metrics thread and the exposer's threads (normal priority,
// created with the caller's signal mask) run until stop().
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/metrics_record.hpp"
#include "craned/metrics/metrics_sink.hpp"

namespace prometheus {
class Exposer;
class Registry;
}  // namespace prometheus

namespace craned::metrics {

/// The listen address cannot be bound; what() names it and the reason.
class MetricsBindError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class MetricsService {
 public:
  /// `queue` must outlive the service; `period_s` is loop.period_s.
  MetricsService(daemon::MetricsQueue& queue, double period_s,
                 std::chrono::milliseconds poll = std::chrono::milliseconds(20));
  ~MetricsService();
  MetricsService(const MetricsService&) = delete;
  MetricsService& operator=(const MetricsService&) = delete;

  /// Binds `config.host:config.port` and serves GET /metrics there (throws
  /// MetricsBindError naming the address and why). Once, before start().
  void serve(const daemon::MetricsConfig& config);
  /// Runs `fn` on the metrics thread after each drain (before start()).
  void add_poller(std::function<void(MetricsSink&)> fn);
  void start();
  /// Drains what is queued, runs the pollers once more, stops the thread and
  /// the HTTP server. Idempotent.
  void stop();

  /// The sink (register it with the EventHub before the hub starts).
  MetricsSink& sink() { return *sink_; }
  /// The address served, "127.0.0.1:9464" (empty before serve()).
  const std::string& address() const { return address_; }
  /// The exposition text, as a scrape would get it (any thread).
  std::string text() const;
  /// Drains the queue and runs the pollers on the calling thread (tests;
  /// not while started).
  void drain_once();

 private:
  void main();

  daemon::MetricsQueue& queue_;
  std::chrono::milliseconds poll_;
  std::string address_;
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<MetricsSink> sink_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::vector<std::function<void(MetricsSink&)>> pollers_;
  std::atomic<bool> stopping_{false};
  bool started_ = false;
  bool stopped_ = false;
  std::thread thread_;
};

/// Binds (and closes) a TCP socket on host:port with SO_REUSEADDR, as the
/// HTTP server will: empty when that works, else the reason (strerror).
std::string probe_listen(const std::string& host, int port);

}  // namespace craned::metrics
