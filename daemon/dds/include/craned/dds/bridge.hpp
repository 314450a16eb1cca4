// DdsBridge: everything craned does on DDS, on two non-real-time threads and
// as a sink of the EventHub.
//
//   publisher thread   drains RtChannels::state (filled by the real-time loop)
//                      and writes craned/state. Polls every `publish_poll`.
//   command thread     waits on craned/stop and craned/command (waitset,
//                      `command_wait` timeout), takes every stop first, checks
//                      each sample (crane id, the writer's partition = the
//                      sender, CommandValidator) and pushes STOP/ESTOP into
//                      RtChannels::stops and the others into ::commands. It
//                      answers ONLY what it rejects (COMMAND_REJECTED through
//                      the EventHub): everything it passes on is answered by
//                      the loop (COMMAND_APPLIED / COMMAND_REFUSED).
//   EventHub thread    on_event(): writes craned/event (sequence numbers).
//
// Partitions (participant.hpp): state and event in craned/ID; commands and
// stops read from craned/ID/* and the sender is the NAME of the writer's
// craned/ID/NAME, looked up per writer (publication handle) when it is
// matched. With DDS Security the permissions grant an operator exactly its
// own partitions, so this sender is its certificate's identity. A topic
// filter drops, before the reader's history, every sample whose key sender
// is not its writer's NAME: each sender's instance (and its history depth)
// can only be filled by that sender's own writers.
//
// One crane id, one daemon: a reader of craned/state in craned/ID (ignoring
// our own writer) sees any other participant that writes state for our crane
// id. check_unique() (before start) waits `duplicate_check_s` for one and
// throws CraneIdConflict; afterwards every new one raises a CRANE_ID_CONFLICT
// event and an error in the journal.
//
// Lifecycle: the constructor creates the participant, topics, writers and
// readers (throws DdsError / std::invalid_argument / std::runtime_error on
// failure, naming the call or the field); check_unique(); start() starts both
// threads; stop() (also run by the destructor) publishes what is still queued
// and joins. Never call these from the real-time thread; it only touches
// RtChannels.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

#include "craned/dds/command_validator.hpp"
#include "craned/dds/event_hub.hpp"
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
  /// DDS Security (dds.security in craned.yaml); none: an open domain.
  std::optional<SecurityFiles> security;
  CommandPolicy commands;  ///< validation rules for craned/command and craned/stop
  std::chrono::milliseconds publish_poll{5};
  std::chrono::milliseconds command_wait{100};
  double duplicate_check_s = 3.0;  ///< check_unique(): how long to look for another daemon
};

/// Another participant already writes craned/state for our crane id.
class CraneIdConflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Counters, readable from any thread.
struct DdsBridgeStats {
  std::uint64_t states_published = 0;
  std::uint64_t events_published = 0;
  std::uint64_t write_errors = 0;
  std::uint64_t commands_passed = 0;       ///< into RtChannels::commands
  std::uint64_t stops_passed = 0;          ///< into RtChannels::stops
  std::uint64_t commands_rejected = 0;     ///< includes queue-full rejections
  std::uint64_t commands_other_crane = 0;  ///< addressed to another crane id, ignored
  std::uint64_t sender_mismatches = 0;     ///< sample sender != the writer's partition
  std::uint64_t stops_deferred = 0;        ///< stop queue full: kept and pushed later
  std::uint64_t conflicts = 0;             ///< other writers of our craned/state seen
  std::uint64_t samples_filtered = 0;      ///< keyed with another sender than its writer: dropped
                                           ///< before the reader's history
  std::uint64_t read_errors = 0;
};

class DdsBridge : public EventSink {
 public:
  /// `channels` and `events` must outlive the bridge.
  DdsBridge(DdsBridgeConfig config, RtChannels& channels, EventPoster& events);
  ~DdsBridge() override;
  DdsBridge(const DdsBridge&) = delete;
  DdsBridge& operator=(const DdsBridge&) = delete;

  /// Waits up to duplicate_check_s for another writer of craned/state for our
  /// crane id; throws CraneIdConflict naming it. Before start().
  void check_unique();

  /// Starts the publisher and command threads. Call once.
  void start();
  /// Publishes the queued state and joins the threads. Idempotent.
  void stop();

  /// EventSink: writes one craned/event sample (EventHub thread).
  void on_event(const EventRecord& e, std::uint64_t now_ns) override;

  DdsBridgeStats stats() const;
  const DdsBridgeConfig& config() const { return config_; }
  bool secure() const { return participant_.secure(); }

 private:
  void publisher_main();
  void command_main();
  void publish_pending_state();
  void publish_state(const StateRecord& r);
  void handle_command(const craned_Command& sample, const dds_sample_info_t& info, bool stop_topic);
  void reject(const std::string& reason, std::uint32_t sequence, std::string_view sender);
  bool push_stop(const CommandRecord& r);
  void retry_deferred_stops();
  void report_filtered();
  /// The NAME of the writer's partition craned/ID/NAME ("" when unknown).
  std::string writer_sender(dds_entity_t reader, dds_instance_handle_t writer);
  void on_command_match(dds_entity_t reader, const dds_subscription_matched_status_t& st);
  void on_state_writer_match(dds_entity_t reader, const dds_subscription_matched_status_t& st);
  std::string describe_writer(dds_entity_t reader, dds_instance_handle_t writer);
  static void command_match_cb(dds_entity_t reader, const dds_subscription_matched_status_t st,
                               void* self);
  /// Topic filter (Cyclone's receive thread): false drops a sample whose key
  /// sender is not its writer's partition, before it takes history depth.
  static bool sample_filter_cb(const void* sample, const dds_sample_info_t* info, void* self);
  bool keep_sample(const craned_Command& c, const dds_sample_info_t& info);
  static void state_match_cb(dds_entity_t reader, const dds_subscription_matched_status_t st,
                             void* self);

  DdsBridgeConfig config_;
  RtChannels& channels_;
  EventPoster& events_;
  CommandValidator validator_;  // command thread only

  Participant participant_;
  dds_entity_t state_writer_ = 0;
  dds_entity_t event_writer_ = 0;
  dds_entity_t command_reader_ = 0;
  dds_entity_t stop_reader_ = 0;
  dds_entity_t state_watch_ = 0;  // other writers of craned/state for our crane id
  dds_entity_t waitset_ = 0;
  dds_entity_t wake_ = 0;  // guard condition that wakes the command thread on stop

  std::mutex writers_mutex_;  // writer handle -> sender (from the partition)
  std::unordered_map<dds_instance_handle_t, std::string> writer_senders_;

  std::atomic<int> latest_mode_{static_cast<int>(Mode::kIdle)};
  std::atomic<bool> started_watch_{false};  // check_unique() done: conflicts become events
  std::uint32_t event_sequence_ = 0;        // EventHub thread only

  // What the topic filter dropped and was reported (command thread).
  std::uint64_t filtered_reported_ = 0;
  std::uint64_t filtered_report_ns_ = 0;
  // Stops that found the stop queue full, newest per kind (command thread).
  std::optional<CommandRecord> deferred_stop_, deferred_estop_;

  std::atomic<bool> stopping_{false};  // stop() called; ends the command thread
  bool started_ = false;
  bool publisher_stop_ = false;  // guarded by wake_mutex_; ends the publisher
  std::mutex wake_mutex_;
  std::condition_variable wake_cv_;
  std::thread publisher_;
  std::thread commands_;

  struct AtomicStats {
    std::atomic<std::uint64_t> states_published{0}, events_published{0}, write_errors{0},
        commands_passed{0}, stops_passed{0}, commands_rejected{0}, commands_other_crane{0},
        sender_mismatches{0}, stops_deferred{0}, conflicts{0}, samples_filtered{0}, read_errors{0};
  } stats_;
};

}  // namespace craned::dds
