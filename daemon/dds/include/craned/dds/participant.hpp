// Small RAII helpers over the Cyclone DDS C API, shared by the daemon's
// DdsBridge, crane-monitor, crane-cmd and the tests: error checking, owned
// entity handles, the topics with their QoS, and opening a domain with an
// explicit Cyclone configuration. Used outside the real-time cycle only.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace craned::dds {

/// Topic names. Cyclone DDS 0.10 accepts '/' in topic names (ROS 2 uses the
/// same form, "rt/chatter"); tests/daemon/dds checks it on every run.
inline constexpr const char* kStateTopic = "craned/state";
inline constexpr const char* kEventTopic = "craned/event";
inline constexpr const char* kCommandTopic = "craned/command";

/// Depth of the keep-last histories (per crane id).
inline constexpr int32_t kStateDepth = 1;
inline constexpr int32_t kEventDepth = 50;
inline constexpr int32_t kCommandDepth = 10;

/// Crane id used by the tools and the daemon when none is configured.
inline constexpr const char* kDefaultCraneId = "crane-1";

/// A failed DDS call. what() reads "dds_create_topic(craned/state): Bad Parameter".
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& call, dds_return_t rc);
  dds_return_t code() const { return rc_; }

 private:
  dds_return_t rc_;
};

/// Throws DdsError when `handle_or_rc` is negative; returns it otherwise.
dds_entity_t check(dds_entity_t handle_or_rc, const std::string& call);

/// An owned entity handle, deleted (with its children) on destruction.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(Entity&& other) noexcept : handle_(other.release()) {}
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  dds_entity_t release() noexcept;
  void reset() noexcept;

 private:
  dds_entity_t handle_ = 0;
};

/// An owned QoS object.
class Qos {
 public:
  Qos();  // throws DdsError if dds_create_qos fails
  ~Qos();
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// The QoS of each topic, for its topic, writers and readers:
/// state: best effort, volatile, keep last 1;
/// event: reliable, transient local, keep last 50;
/// command: reliable, volatile, keep last 10.
void set_state_qos(dds_qos_t* qos);
void set_event_qos(dds_qos_t* qos);
void set_command_qos(dds_qos_t* qos);

/// A participant in `domain_id`, configured with `config`: Cyclone
/// configuration text as in CYCLONEDDS_URI (XML, or file:// URIs, comma
/// separated). When the domain already exists in this process (another
/// participant opened it first) it is joined with the configuration it has.
/// An empty `config` leaves the choice to Cyclone (CYCLONEDDS_URI, else its
/// defaults, which use every interface and multicast: pass a configuration).
class Participant {
 public:
  Participant(std::uint32_t domain_id, const std::string& config);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t get() const { return participant_.get(); }
  std::uint32_t domain_id() const { return domain_id_; }

  /// Creates a topic named `name` of type `descriptor` with `set_qos`'s QoS.
  dds_entity_t create_topic(const dds_topic_descriptor_t* descriptor, const char* name,
                            void (*set_qos)(dds_qos_t*));
  /// A writer / reader on `topic` with `set_qos`'s QoS (owned by the participant).
  dds_entity_t create_writer(dds_entity_t topic, void (*set_qos)(dds_qos_t*), const char* what);
  dds_entity_t create_reader(dds_entity_t topic, void (*set_qos)(dds_qos_t*), const char* what);

 private:
  std::uint32_t domain_id_;
  Entity domain_;  // set when this object created the domain
  Entity participant_;
};

/// The loopback-only Cyclone configuration (the content of
/// config/cyclonedds.xml): 127.0.0.1, no multicast, unicast discovery.
std::string loopback_config_xml();

/// The configuration a tool uses: `--dds-config FILE` if given (must exist),
/// else $CYCLONEDDS_URI if set, else the default file (config/cyclonedds.xml
/// of the source tree, else <sysconfdir>/craned/cyclonedds.xml). Throws
/// std::runtime_error naming the file when none can be used.
std::string resolve_tool_config(const std::string& cli_file);

/// "file:///abs/path" for an existing file; throws std::runtime_error naming
/// `option` and the path when it does not exist.
std::string file_config_uri(const std::string& path, const std::string& option);

/// CLOCK_MONOTONIC in ns (the clock of every stamp_ns).
std::uint64_t monotonic_ns();

/// `id` is a valid crane id or sender name: 1..31 characters from
/// [A-Za-z0-9._@:-]. Returns "" when valid, else the reason ("must not be empty", ...).
std::string id_problem(const std::string& id);

}  // namespace craned::dds
