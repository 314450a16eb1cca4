// The `dds:` section of craned.yaml, read at start-up (never in the
// real-time cycle):
//
//   dds:
//     domain_id: 0                   # 0..230
//     crane_id: crane-1              # key of our samples; 1..31 of [A-Za-z0-9._@:-]
//     config_file: cyclonedds.xml    # Cyclone DDS configuration; relative to this file
//     duplicate_check_s: 3           # look this long for another craned of crane_id
//     commands:                      # optional
//       max_per_second: 5            # per sender; STOP and ESTOP are never limited
//       allowed_senders: []          # empty or absent: any sender
//       max_senders: 64              # senders remembered (never forgotten)
//       sequence_window: 60000       # numbers a sender may jump ahead beyond the elapsed ms
//     security:                      # DDS Security (docs/security.md); absent: an OPEN
//                                    # domain (anyone on the network may command), warned
//       identity_ca: identity_ca.pem       # every path relative to this file
//       permissions_ca: permissions_ca.pem
//       governance: governance.p7s
//       certificate: cert.pem              # craned's own identity (craned-pki daemon DIR ID)
//       private_key: key.pem
//       permissions: permissions.p7s
//       crl: crl.pem                       # optional: revoked identities
//       plugin_dir: /usr/lib/...            # optional: Cyclone's security plugins
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/dds/bridge.hpp"

namespace craned::dds {

struct DdsSettings {
  std::uint32_t domain_id = 0;
  std::string crane_id = kDefaultCraneId;
  std::string config_file;  ///< absolute or relative to the working directory
  double duplicate_check_s = 3.0;
  std::uint32_t max_per_second = 5;
  std::vector<std::string> allowed_senders;
  std::uint32_t max_senders = 64;
  std::uint32_t sequence_window = 60'000;
  std::optional<SecurityFiles> security;  ///< absent: open domain
};

/// Reads the mapping (unknown keys, bad ids, a missing config file are
/// config::ConfigError naming the key and value).
DdsSettings read_dds_settings(config::MapReader& dds);

/// The bridge configuration: the settings plus the crane's travel limits
/// (the GOTO targets the validator accepts), m.
DdsBridgeConfig make_bridge_config(const DdsSettings& settings, double x_min_m, double x_max_m);

}  // namespace craned::dds
