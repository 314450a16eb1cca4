// Small RAII helpers over the Cyclone DDS C API, shared by the daemon's
// DdsBridge, crane-monitor, crane-cmd and the tests: error checking, owned
// entity handles, the topics with their QoS, and opening a domain with an
// explicit Cyclone configuration. Used outside the real-time cycle only.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace craned::dds {

/// Topic names. Cyclone DDS 0.10 accepts '/' in topic names (ROS 2 uses the
/// same form, "rt/chatter"); tests/daemon/dds checks it on every run.
inline constexpr const char* kStateTopic = "craned/state";
inline constexpr const char* kEventTopic = "craned/event";
inline constexpr const char* kCommandTopic = "craned/command";
/// STOP and ESTOP only: their own topic, reader, history and queue to the
/// loop, so that nothing sent on craned/command can delay or displace them.
inline constexpr const char* kStopTopic = "craned/stop";

/// Depth of the keep-last histories: per crane id (state, event), per
/// (crane id, sender) instance (command, stop).
inline constexpr int32_t kStateDepth = 1;
inline constexpr int32_t kEventDepth = 50;
inline constexpr int32_t kCommandDepth = 10;
inline constexpr int32_t kStopDepth = 32;

/// The DDS partitions. Access control can grant a topic per partition but not
/// per key value, so the crane id and the sender are in the partition names,
/// which the permissions documents name (docs/security.md):
///   craned/ID        craned/state, craned/event of crane ID (written by its craned)
///   craned/ID/NAME   craned/command, craned/stop for crane ID written by NAME
/// Ids never contain '/', so "craned/ID/*" matches the senders of crane ID only.
std::string crane_partition(const std::string& crane_id);
std::string sender_partition(const std::string& crane_id, const std::string& sender);
/// What craned's command and stop readers subscribe to: "craned/ID/*".
std::string senders_of_partition(const std::string& crane_id);
/// The sender named by `partition` when it is "craned/<crane_id>/NAME" with
/// NAME a valid id; "" otherwise.
std::string sender_of_partition(const std::string& partition, const std::string& crane_id);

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
/// stop: reliable, volatile, keep last 32 per (crane id, sender).
void set_stop_qos(dds_qos_t* qos);

/// The files of DDS Security (OMG DDS-Security 1.1 with Cyclone's built-in
/// plugins: authentication PKI-DH, access control, AES-GCM cryptography).
/// Absolute paths; tools/craned-pki makes them (docs/security.md).
struct SecurityFiles {
  std::string identity_ca;     ///< PEM: the CA that signs every identity certificate
  std::string permissions_ca;  ///< PEM: the CA that signs governance and permissions
  std::string governance;      ///< S/MIME (.p7s): the domain's protection rules
  std::string certificate;     ///< PEM: this participant's identity certificate
  std::string private_key;     ///< PEM: its private key
  std::string permissions;     ///< S/MIME (.p7s): what this identity may publish/subscribe
  std::string crl;             ///< PEM: revoked identities (optional, "" = none)
  std::string plugin_dir;      ///< where libdds_security_{auth,ac,crypto}.so are
};

/// Where Cyclone's security plugins were found at configure time.
std::string default_security_plugin_dir();

/// The files of an identity folder made by tools/craned-pki (DIR/NAME):
/// identity_ca.pem, permissions_ca.pem, governance.p7s, cert.pem, key.pem,
/// permissions.p7s and, when present, crl.pem. Throws std::runtime_error
/// naming `option`, the folder and the missing file.
SecurityFiles security_files_in(const std::string& dir, const std::string& option);

/// Throws std::runtime_error naming `option` and the first file that does not
/// exist (the plugin libraries included).
void check_security_files(const SecurityFiles& files, const std::string& option);

/// The CN of the subject of a PEM certificate ("" when it cannot be read).
/// With tools/craned-pki the CN is the identity's name (the sender of an
/// operator, "craned.ID" of a daemon).
std::string certificate_common_name(const std::string& pem_file);

/// A participant in `domain_id`, configured with `config`: Cyclone
/// configuration text as in CYCLONEDDS_URI (XML, or file:// URIs, comma
/// separated). When the domain already exists in this process (another
/// participant opened it first) it is joined with the configuration it has.
/// An empty `config` leaves the choice to Cyclone (CYCLONEDDS_URI, else its
/// defaults, which use every interface and multicast: pass a configuration).
///
/// With `security`, the participant authenticates with its certificate and is
/// subject to the governance and its permissions: creating it fails when a
/// document is invalid or not signed by the permissions CA (DdsError), and
/// creating a writer or reader the permissions do not grant fails too.
class Participant {
 public:
  Participant(std::uint32_t domain_id, const std::string& config,
              const SecurityFiles* security = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t get() const { return participant_.get(); }
  std::uint32_t domain_id() const { return domain_id_; }

  /// Creates a topic named `name` of type `descriptor` with `set_qos`'s QoS.
  dds_entity_t create_topic(const dds_topic_descriptor_t* descriptor, const char* name,
                            void (*set_qos)(dds_qos_t*));
  /// A writer / reader on `topic` with `set_qos`'s QoS (owned by the
  /// participant), in its own publisher / subscriber of `partition` (may be
  /// a pattern for a reader, "craned/ID/*"; empty: the default partition).
  dds_entity_t create_writer(dds_entity_t topic, void (*set_qos)(dds_qos_t*), const char* what,
                             const std::string& partition = "");
  dds_entity_t create_reader(dds_entity_t topic, void (*set_qos)(dds_qos_t*), const char* what,
                             const std::string& partition = "",
                             const dds_listener_t* listener = nullptr);
  bool secure() const { return secure_; }

 private:
  std::uint32_t domain_id_;
  bool secure_ = false;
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

/// `text` made safe for a log line or an event reason: printable ASCII kept,
/// every other byte (newline, ESC, UTF-8 ...) written as \xNN, at most
/// `max_chars` input bytes (then "..."). Never allocates more than ~4x max_chars.
std::string sanitized(std::string_view text, std::size_t max_chars = 64);

}  // namespace craned::dds
