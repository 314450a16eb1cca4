// DdsBridge: everything craned does on DDS, on two non-real-time threads.
//
//   publisher thread   drains RtChannels::state and RtChannels::events (filled
//                      by the real-time loop) and the command reader's own
//                      events, and does every dds_write. Polls the queues
//                      every `publish_poll` (the queues cannot wake it).
//   command thread     waits on craned/command (waitset, `command_wait`
//                      timeout), takes the commands addressed to our crane
//                      id, validates them (CommandValidator), pushes the
//                      accepted ones into RtChannels::commands and answers
//                      every one with a COMMAND_ACCEPTED / COMMAND_REJECTED
//                      event. Commands for other crane ids are ignored.
//
// Lifecycle: the constructor creates the participant, topics, writers and
// reader (throws DdsError / std::invalid_argument on failure, naming the call
// or the field); start() starts both threads and publishes a STARTED event;
// stop() (also run by the destructor) publishes what is still queued and a
// STOPPING event, then joins the threads. None of this may be called from the
// real-time thread; the real-time thread only touches RtChannels.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "craned/dds/command_validator.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"

struct craned_Command;  // generated from craned.idl

namespace craned::dds {

struct DdsBridgeConfig {
  std::uint32_t domain_id = 0;
  std::string crane_id = kDefaultCraneId;  ///< key of every sample we publish; 1..31 chars
  /// Cyclone configuration as in CYCLONEDDS_URI: XML text or file:// URIs
  /// (e.g. file_config_uri("/etc/craned/cyclonedds.xml", ...)). Empty: Cyclone's
  /// own choice (CYCLONEDDS_URI, else all interfaces with multicast).
  std::string dds_config;
  CommandPolicy commands;  ///< validation rules for craned/command
  std::chrono::milliseconds publish_poll{5};
  std::chrono::milliseconds command_wait{100};
};

/// Counters, readable from any thread.
struct DdsBridgeStats {
  std::uint64_t states_published = 0;
  std::uint64_t events_published = 0;
  std::uint64_t write_errors = 0;
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;     ///< includes queue-full rejections
  std::uint64_t commands_other_crane = 0;  ///< addressed to another crane id, ignored
  std::uint64_t events_dropped = 0;        ///< command answers lost to a full queue
  std::uint64_t read_errors = 0;
};

class DdsBridge {
 public:
  /// `channels` must outlive the bridge.
  DdsBridge(DdsBridgeConfig config, RtChannels& channels);
  ~DdsBridge();
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  /// Starts the publisher and command threads. Call once.
  void start();
  /// Publishes what is queued, then a STOPPING event, and joins the threads.
  /// Idempotent.
  void stop();

  DdsBridgeStats stats() const;
  const DdsBridgeConfig& config() const { return config_; }

 private:
  void publisher_main();
  void command_main();
  void publish_pending();
  void publish_state(const StateRecord& r);
  void publish_event(const EventRecord& r);
  void handle_command(const craned_Command& sample);
  void answer(bool accepted, const std::string& reason, std::uint32_t sequence, const char* sender,
              double value);

  DdsBridgeConfig config_;
  RtChannels& channels_;
  CommandValidator validator_;  // command thread only
  /// Answers of the command thread, drained by the publisher thread.
  std::unique_ptr<rt::SpscQueue<EventRecord, 64>> command_events_;

  Participant participant_;
  dds_entity_t state_writer_ = 0;
  dds_entity_t event_writer_ = 0;
  dds_entity_t command_reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t wake_ = 0;  // guard condition that wakes the command thread on stop

  StateRecord latest_state_;  // publisher thread only: state copied into command answers
  bool have_state_ = false;
  std::uint32_t event_sequence_ = 0;  // publisher thread only

  std::atomic<bool> stopping_{false};  // stop() called; ends the command thread
  bool started_ = false;
  bool publisher_stop_ = false;  // guarded by wake_mutex_; ends the publisher
  std::mutex wake_mutex_;
  std::condition_variable wake_cv_;
  std::thread publisher_;
  std::thread commands_;

  struct AtomicStats {
    std::atomic<std::uint64_t> states_published{0}, events_published{0}, write_errors{0},
        commands_accepted{0}, commands_rejected{0}, commands_other_crane{0}, events_dropped{0},
        read_errors{0};
  } stats_;
};

}  // namespace craned::dds
