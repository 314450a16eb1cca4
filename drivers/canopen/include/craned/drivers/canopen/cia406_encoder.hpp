// canopen_cia406: the swing-angle encoder as a CiA 406 device on CANopen.
//
// activate() (blocking): NMT pre-operational, 0x6200 cyclic timer (TPDO1
// period), optionally check 0x6001 steps per revolution, NMT start, then wait
// for the first position value. read() (RT) drains the bus and returns the
// newest position as an angle: counts -> rad with steps per revolution, zero
// offset and direction. A sample is invalid when it moved implausibly fast,
// when it is older than stale_ms, while an EMCY error is active, or when
// the bus is off.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/bus_factory.hpp"
#include "craned/drivers/canopen/can_log.hpp"
#include "craned/drivers/canopen/cia406.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/sdo.hpp"
#include "craned/drivers/driver.hpp"

namespace craned::drivers::canopen {

struct Cia406Config {
  std::string interface = "can0";
  /// candump -l file of every frame this driver receives and sends ("" none).
  std::string can_log;
  std::uint8_t node_id = 2;
  EncoderScaling scaling;
  double max_rate_radps = 5.0;          ///< faster changes are implausible
  std::uint16_t cyclic_period_ms = 10;  ///< 0x6200
  std::uint16_t stale_ms = 100;
  std::uint16_t sdo_timeout_ms = 100;
  std::uint16_t start_timeout_ms = 1000;  ///< first position value after NMT start
  bool check_steps_per_rev = true;        ///< read 0x6001 and compare
  bool signed_position = false;           ///< 0x6004 is I32 (else U32)
};

Cia406Config read_cia406_config(config::MapReader& params);

struct Cia406Counters {
  std::uint64_t samples = 0;
  std::uint64_t implausible = 0;
  std::uint64_t malformed_frames = 0;
  std::uint64_t unexpected_frames = 0;
  std::uint64_t emcy_received = 0;
};

class Cia406Encoder final : public SwingAngleSensor {
 public:
  explicit Cia406Encoder(DriverEnvironment env);
  ~Cia406Encoder() override;

  void configure(const DriverParameters& params) override;
  void configure(const Cia406Config& config);
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override;
  SwingSample read(TimeNs now) override;

  const Cia406Config& config() const { return cfg_; }
  const Cia406Counters& counters() const { return counters_; }
  const BusHealth& bus_health() const { return health_; }
  /// The can_log's counters while the bus is open with a log; nullopt otherwise.
  std::optional<CanLogCounters> can_log_counters() const {
    const auto* log = dynamic_cast<const LoggedCanBus*>(bus_.get());
    return log ? std::optional<CanLogCounters>(log->log_counters()) : std::nullopt;
  }
  std::uint16_t active_emcy() const { return emcy_code_; }

 private:
  void on_frame(const CanFrame& f);
  void drain(TimeNs now);

  DriverEnvironment env_;
  Cia406Config cfg_;
  bool configured_ = false;
  std::unique_ptr<CanBus> bus_;
  bool can_log_opened_ = false;  // the first activate truncates, later ones append
  SdoClient sdo_;
  BusHealth health_;
  RatePlausibility plausibility_;
  Cia406Counters counters_;
  bool bus_read_error_ = false;
  std::uint16_t emcy_code_ = 0;
  SwingSample sample_;  // newest decoded
  bool have_sample_ = false;
};

}  // namespace craned::drivers::canopen
