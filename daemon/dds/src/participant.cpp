#include "craned/dds/participant.hpp"

#include <time.h>

#include <cstdlib>
#include <filesystem>

namespace craned::dds {

DdsError::DdsError(const std::string& call, dds_return_t rc)
    : std::runtime_error(call + ": " + dds_strretcode(rc < 0 ? -rc : rc)), rc_(rc) {}

dds_entity_t check(dds_entity_t handle_or_rc, const std::string& call) {
  if (handle_or_rc < 0) throw DdsError(call, handle_or_rc);
  return handle_or_rc;
}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    reset();
    handle_ = other.release();
  }
  return *this;
}

dds_entity_t Entity::release() noexcept {
  const dds_entity_t h = handle_;
  handle_ = 0;
  return h;
}

void Entity::reset() noexcept {
  // A failure here (already deleted with its parent) leaves nothing to do.
  if (handle_ > 0) (void)dds_delete(handle_);
  handle_ = 0;
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);
}

Qos::~Qos() {
  dds_delete_qos(qos_);
}

void set_state_qos(dds_qos_t* qos) {
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kStateDepth);
}

void set_event_qos(dds_qos_t* qos) {
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kEventDepth);
  // Cyclone keeps durability_service.history.depth samples per instance for
  // late joiners (default 1), not history.depth: set it too.
  dds_qset_durability_service(qos, 0, DDS_HISTORY_KEEP_LAST, kEventDepth, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
}

void set_command_qos(dds_qos_t* qos) {
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kCommandDepth);
}

Participant::Participant(std::uint32_t domain_id, const std::string& config)
    : domain_id_(domain_id) {
  if (!config.empty()) {
    const dds_entity_t domain = dds_create_domain(domain_id, config.c_str());
    if (domain >= 0) {
      domain_ = Entity(domain);
    } else if (domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
      // PRECONDITION_NOT_MET: the domain exists in this process; join it.
      throw DdsError("dds_create_domain(" + std::to_string(domain_id) + ")", domain);
    }
  }
  participant_ = Entity(check(dds_create_participant(domain_id, nullptr, nullptr),
                              "dds_create_participant(" + std::to_string(domain_id) + ")"));
}

Participant::~Participant() {
  participant_.reset();
  if (domain_.get() > 0) {
    // Deleting a domain deletes every participant in it: keep it while other
    // participants of this process still use it (Cyclone deletes it at exit).
    const dds_return_t children = dds_get_children(domain_.get(), nullptr, 0);
    if (children == 0) {
      domain_.reset();
    } else {
      (void)domain_.release();
    }
  }
}

dds_entity_t Participant::create_topic(const dds_topic_descriptor_t* descriptor, const char* name,
                                       void (*set_qos)(dds_qos_t*)) {
  Qos qos;
  set_qos(qos.get());
  return check(dds_create_topic(get(), descriptor, name, qos.get(), nullptr),
               std::string("dds_create_topic(") + name + ")");
}

dds_entity_t Participant::create_writer(dds_entity_t topic, void (*set_qos)(dds_qos_t*),
                                        const char* what) {
  Qos qos;
  set_qos(qos.get());
  return check(dds_create_writer(get(), topic, qos.get(), nullptr),
               std::string("dds_create_writer(") + what + ")");
}

dds_entity_t Participant::create_reader(dds_entity_t topic, void (*set_qos)(dds_qos_t*),
                                        const char* what) {
  Qos qos;
  set_qos(qos.get());
  return check(dds_create_reader(get(), topic, qos.get(), nullptr),
               std::string("dds_create_reader(") + what + ")");
}

std::string loopback_config_xml() {
  return "<CycloneDDS><Domain id=\"any\">"
         "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><Peers><Peer address=\"127.0.0.1\"/></Peers>"
         "<ParticipantIndex>auto</ParticipantIndex></Discovery>"
         "</Domain></CycloneDDS>";
}

std::string file_config_uri(const std::string& path, const std::string& option) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw std::runtime_error(option + " = \"" + path + "\": no such file");
  }
  return "file://" + std::filesystem::absolute(path).string();
}

std::string resolve_tool_config(const std::string& cli_file) {
  if (!cli_file.empty()) return file_config_uri(cli_file, "--dds-config");
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    return uri;
  }
  std::error_code ec;
  for (const char* candidate : {CRANED_SOURCE_DDS_CONFIG, CRANED_INSTALLED_DDS_CONFIG}) {
    if (std::filesystem::is_regular_file(candidate, ec)) return file_config_uri(candidate, "");
  }
  throw std::runtime_error(std::string("no DDS configuration: neither ") +
                           CRANED_SOURCE_DDS_CONFIG + " nor " + CRANED_INSTALLED_DDS_CONFIG +
                           " exists; pass --dds-config FILE or set CYCLONEDDS_URI");
}

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

std::string id_problem(const std::string& id) {
  if (id.empty()) return "must not be empty";
  if (id.size() > 31) return "longer than 31 characters";
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-' || c == '@' || c == ':';
    if (!ok) return "may contain only letters, digits and . _ - @ :";
  }
  return "";
}

}  // namespace craned::dds
