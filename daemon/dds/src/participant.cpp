#include "craned/dds/participant.hpp"

#include <openssl/pem.h>
#include <openssl/x509.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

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

void set_stop_qos(dds_qos_t* qos) {
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, kStopDepth);
}

std::string crane_partition(const std::string& crane_id) {
  return "craned/" + crane_id;
}

std::string sender_partition(const std::string& crane_id, const std::string& sender) {
  return "craned/" + crane_id + "/" + sender;
}

std::string senders_of_partition(const std::string& crane_id) {
  return "craned/" + crane_id + "/*";
}

std::string sender_of_partition(const std::string& partition, const std::string& crane_id) {
  const std::string prefix = "craned/" + crane_id + "/";
  if (partition.size() <= prefix.size() || partition.compare(0, prefix.size(), prefix) != 0) {
    return "";
  }
  std::string name = partition.substr(prefix.size());
  return id_problem(name).empty() ? name : "";
}

std::string default_security_plugin_dir() {
  return CRANED_SECURITY_PLUGIN_DIR;
}

namespace {

bool is_file(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

// "file:/abs/path", the form Cyclone's security properties take.
std::string file_uri(const std::string& path) {
  return "file:" + std::filesystem::absolute(path).string();
}

}  // namespace

SecurityFiles security_files_in(const std::string& dir, const std::string& option) {
  SecurityFiles f;
  const std::filesystem::path d(dir);
  f.identity_ca = (d / "identity_ca.pem").string();
  f.permissions_ca = (d / "permissions_ca.pem").string();
  f.governance = (d / "governance.p7s").string();
  f.certificate = (d / "cert.pem").string();
  f.private_key = (d / "key.pem").string();
  f.permissions = (d / "permissions.p7s").string();
  if (is_file((d / "crl.pem").string())) f.crl = (d / "crl.pem").string();
  f.plugin_dir = default_security_plugin_dir();
  check_security_files(f, option);
  return f;
}

void check_security_files(const SecurityFiles& f, const std::string& option) {
  const std::pair<const char*, const std::string*> files[] = {
      {"identity_ca", &f.identity_ca}, {"permissions_ca", &f.permissions_ca},
      {"governance", &f.governance},   {"certificate", &f.certificate},
      {"private_key", &f.private_key}, {"permissions", &f.permissions}};
  for (const auto& [name, path] : files) {
    if (!is_file(*path)) {
      throw std::runtime_error(option + "." + name + " = \"" + *path + "\": no such file");
    }
  }
  if (!f.crl.empty() && !is_file(f.crl)) {
    throw std::runtime_error(option + ".crl = \"" + f.crl + "\": no such file");
  }
  for (const char* lib : {"auth", "ac", "crypto"}) {
    const std::string path = f.plugin_dir + "/libdds_security_" + lib + ".so";
    if (!is_file(path)) {
      throw std::runtime_error(option + ".plugin_dir = \"" + f.plugin_dir + "\": no " + path +
                               " (Debian package libddsc0debian)");
    }
  }
}

std::string certificate_common_name(const std::string& pem_file) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(pem_file.c_str(), "r"), std::fclose);
  if (!file) return "";
  std::unique_ptr<X509, void (*)(X509*)> cert(PEM_read_X509(file.get(), nullptr, nullptr, nullptr),
                                              X509_free);
  if (!cert) return "";
  char cn[256] = {};
  const int n =
      X509_NAME_get_text_by_NID(X509_get_subject_name(cert.get()), NID_commonName, cn, sizeof cn);
  return n > 0 ? std::string(cn, static_cast<std::size_t>(n)) : "";
}

namespace {

// The dds.sec.* properties of one plugin set (Cyclone's names; the QoS
// takes precedence over any Domain/Security of the XML configuration).
void set_security_qos(dds_qos_t* qos, const SecurityFiles& f) {
  const std::string dir = f.plugin_dir;
  const auto lib = [&](const char* name) { return dir + "/libdds_security_" + name + ".so"; };
  dds_qset_prop(qos, "dds.sec.auth.library.path", lib("auth").c_str());
  dds_qset_prop(qos, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(qos, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(qos, "dds.sec.crypto.library.path", lib("crypto").c_str());
  dds_qset_prop(qos, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(qos, "dds.sec.access.library.path", lib("ac").c_str());
  dds_qset_prop(qos, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(qos, "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", file_uri(f.identity_ca).c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", file_uri(f.certificate).c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", file_uri(f.private_key).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", file_uri(f.permissions_ca).c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", file_uri(f.governance).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", file_uri(f.permissions).c_str());
  if (!f.crl.empty()) {
    dds_qset_prop(qos, "org.eclipse.cyclonedds.sec.auth.crl", file_uri(f.crl).c_str());
  }
}

}  // namespace

Participant::Participant(std::uint32_t domain_id, const std::string& config,
                         const SecurityFiles* security)
    : domain_id_(domain_id), secure_(security != nullptr) {
  if (!config.empty()) {
    const dds_entity_t domain = dds_create_domain(domain_id, config.c_str());
    if (domain >= 0) {
      domain_ = Entity(domain);
    } else if (domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
      // PRECONDITION_NOT_MET: the domain exists in this process; join it.
      throw DdsError("dds_create_domain(" + std::to_string(domain_id) + ")", domain);
    }
  }
  Qos qos;
  if (security != nullptr) {
    check_security_files(*security, "dds.security");
    set_security_qos(qos.get(), *security);
  }
  participant_ = Entity(
      check(dds_create_participant(domain_id, qos.get(), nullptr),
            "dds_create_participant(" + std::to_string(domain_id) +
                (security != nullptr ? ", DDS Security: " + security->certificate : "") + ")"));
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

namespace {

std::string where(const char* what, const std::string& partition) {
  return std::string(what) + (partition.empty() ? "" : ", partition " + partition);
}

}  // namespace

dds_entity_t Participant::create_writer(dds_entity_t topic, void (*set_qos)(dds_qos_t*),
                                        const char* what, const std::string& partition) {
  // A publisher of the partition. The partition is in the writer's QoS too:
  // Cyclone 0.10 checks a writer's permissions against its own QoS, before
  // merging the publisher's (measured: without it "denied by default rule").
  dds_entity_t parent = get();
  Qos qos;
  set_qos(qos.get());
  if (!partition.empty()) {
    Qos pq;
    dds_qset_partition1(pq.get(), partition.c_str());
    parent = check(dds_create_publisher(get(), pq.get(), nullptr),
                   "dds_create_publisher(" + where(what, partition) + ")");
    dds_qset_partition1(qos.get(), partition.c_str());
  }
  return check(dds_create_writer(parent, topic, qos.get(), nullptr),
               "dds_create_writer(" + where(what, partition) + ")");
}

dds_entity_t Participant::create_reader(dds_entity_t topic, void (*set_qos)(dds_qos_t*),
                                        const char* what, const std::string& partition,
                                        const dds_listener_t* listener) {
  dds_entity_t parent = get();
  Qos qos;
  set_qos(qos.get());
  if (!partition.empty()) {
    Qos sq;
    dds_qset_partition1(sq.get(), partition.c_str());
    parent = check(dds_create_subscriber(get(), sq.get(), nullptr),
                   "dds_create_subscriber(" + where(what, partition) + ")");
    dds_qset_partition1(qos.get(), partition.c_str());
  }
  return check(dds_create_reader(parent, topic, qos.get(), listener),
               "dds_create_reader(" + where(what, partition) + ")");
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

std::string sanitized(std::string_view text, std::size_t max_chars) {
  std::string out;
  const std::size_t n = text.size() < max_chars ? text.size() : max_chars;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (text.size() > n) out += "...";
  return out;
}

}  // namespace craned::dds
