// The one definition of the control cycle's record, as PX4 defines a message
// once in a .msg file: every field of the record the real-time loop hands to
// the other threads each cycle, in one table, with its type, unit, where it
// goes, how the CSV prints it, and what it means. The structs and every
// writer are derived from the table:
//
//   daemon::CycleRecord (telemetry.hpp)   all fields (the loop -> telemetry)
//   dds::StateRecord (dds/records.hpp)    the fields marked `dds`
//   craned::State (daemon/dds/craned.idl) the same fields, same names, same
//                                         order (tests/daemon/dds checks it)
//   the CSV log (--log)                   every field, in this order, header =
//                                         the names
//   the JSON of a State sample            the `dds` fields
//                                         (crane-monitor --json)
//   the recording (issue 14)              walks kCycleFields / for_each_field
//
// Naming: SI units as name suffixes (_m, _mps, _rad, _radps, _n, _s, _ns,
// _us, _ms); counts and flags without one.
//
//   X(type, name, unit, where, csv_precision, valid_if, description)
//     type           u64 | u32 | f64 | boolean | mode
//     where          dds (published in craned/state) | local (CSV, summary, recording)
//     csv_precision  digits after the point in the CSV (f64 only)
//     valid_if       the boolean field that says whether the value means
//                    anything (the CSV then prints nan), or kAlways
//
// Adding a field: one line here (and, for a `dds` field, the same member at
// the same place in craned.idl's State). New fields go at the end (the
// per-side perception fields did): State is @appendable, so an older reader
// still reads a newer writer's samples, and CSV readers by column keep working.
//
// Threads: any (constants and templates only).
#pragma once

#include <cstddef>
#include <cstdint>

// clang-format off
#define CRANED_CYCLE_FIELDS(X)                                                                   \
  X(u64, stamp_ns, "ns", dds, 0, kAlways,                                                        \
    "time of the cycle on the loop's clock (CLOCK_MONOTONIC; the simulated clock with --clock sim)") \
  X(f64, t_s, "s", local, 3, kAlways, "time since the loop's start (the first release)")         \
  X(u64, cycle, "", dds, 0, kAlways, "control cycle counter since start")                       \
  X(mode, mode, "", dds, 0, kAlways, "the supervisor's mode after this cycle")                  \
  X(f64, x_m, "m", dds, 6, kAlways, "trolley position the cycle used (drive sample, carried to the cycle's time)") \
  X(f64, v_mps, "m/s", dds, 6, kAlways, "trolley velocity the cycle used")                        \
  X(f64, theta_rad, "rad", dds, 6, kAlways, "swing angle the cycle used (observer, carried to the cycle's time)") \
  X(f64, theta_dot_radps, "rad/s", dds, 6, kAlways, "swing angular velocity the cycle used")    \
  X(boolean, estimate_valid, "", dds, 0, kAlways,                                                \
    "the estimate is finite, initialised and fresh enough to control on (StateEstimator::valid)") \
  X(f64, theta_measured_rad, "rad", local, 6, kAlways, "the encoder's last sample")              \
  X(f64, force_n, "N", dds, 4, kAlways, "force commanded to the trolley for the next period (0: none)") \
  X(boolean, obstacle_present, "", dds, 0, kAlways, "an obstacle is tracked in the direction of travel") \
  X(f64, obstacle_distance_m, "m", dds, 4, obstacle_present,                                     \
    "filtered distance from the trolley position x to the obstacle's nearest point")             \
  X(f64, obstacle_velocity_mps, "m/s", dds, 4, obstacle_present,                                 \
    "the obstacle's filtered velocity, world frame (positive: away from the crane)")            \
  X(boolean, obstacle_gated, "", local, 0, kAlways, "this cycle's measurement was rejected as a jump by the tracker") \
  X(f64, zone_length_m, "m", dds, 4, kAlways, "length L of the danger zone from x")             \
  X(f64, x_d_m, "m", local, 4, kAlways, "predicted braking reach x_d used in the zone (braking now or at the next cycle)")           \
  X(f64, predicted_reach_m, "m", dds, 4, kAlways,                                                \
    "x + l sin(theta) + x_d: the furthest payload centre if braking starts now or at the next cycle")     \
  X(f64, predicted_stop_time_s, "s", local, 3, kAlways, "state predictor: time to rest if braking now (velocity model: 0)") \
  X(boolean, in_envelope, "", dds, 0, kAlways,                                                  \
    "the state is inside the envelope the safe-distance model was learned on (no guarantee outside)") \
  X(boolean, has_target, "", local, 0, kAlways, "a positioning target is set")                   \
  X(f64, target_m, "m", dds, 4, has_target, "the positioning target")                           \
  X(boolean, at_rest, "", local, 0, kAlways, "the crane is at rest (speed and swing amplitude below the rest criterion)") \
  X(boolean, braking_started, "", local, 0, kAlways, "the braking decision was taken in this cycle") \
  X(u32, actuation, "", local, 0, kAlways,                                                      \
    "which controller drove the trolley: 0 none, 1 nominal, 2 braking, 3 hold (safety::Actuation)") \
  X(u32, brake_reason, "", local, 0, kAlways,                                                   \
    "why it brakes: 0 none, 1 obstacle, 2 stop, 3 fault, 4 estop (safety::BrakeReason)")      \
  X(boolean, controller_ok, "", dds, 0, kAlways, "the active controller's step succeeded (StepInfo::ok)") \
  X(u32, qp_iterations, "", local, 0, kAlways, "active-set iterations of the active controller's QP") \
  X(u32, fault_flags, "", dds, 0, kAlways, "why the loop raised the fault input (FaultFlag bits; 0: none)") \
  X(f64, latency_us, "us", local, 1, kAlways, "wake-up latency: wake-up - release")              \
  X(f64, exec_us, "us", local, 1, kAlways, "wake-up to the end of the cycle's work")            \
  X(f64, solve_us, "us", dds, 1, kAlways, "time SafetyCycle::step took (supervisor + controller)") \
  X(f64, command_us, "us", local, 1, kAlways, "from the solve's start to the drive's command written (0: none)") \
  X(f64, drive_age_ms, "ms", local, 3, kAlways, "age of the drive sample at the cycle's time")  \
  X(f64, swing_age_ms, "ms", local, 3, kAlways, "age of the swing estimate at the cycle's time") \
  X(f64, lead_ms, "ms", local, 3, kAlways, "how far beyond the cycle's time the controllers' state was carried") \
  X(u64, overruns, "", dds, 0, kAlways, "missed deadlines since start")                         \
  X(boolean, has_truth, "", local, 0, kAlways, "the true_* fields hold the simulated world's state") \
  X(f64, world_t_s, "s", local, 6, has_truth, "the simulated world's time since its epoch")    \
  X(f64, true_x_m, "m", local, 6, has_truth, "simulated world: true trolley position")           \
  X(f64, true_v_mps, "m/s", local, 6, has_truth, "simulated world: true trolley velocity")       \
  X(f64, true_theta_rad, "rad", local, 6, has_truth, "simulated world: true swing angle")       \
  X(f64, true_theta_dot_radps, "rad/s", local, 6, has_truth, "simulated world: true swing rate") \
  X(u32, obstacle_side, "", dds, 0, kAlways,                                                     \
    "which corridor the obstacle_* fields show: 0 towards +x, 1 towards -x (the one that brakes the crane, else the direction of travel)") \
  X(boolean, plus_x_covered, "", dds, 0, kAlways,                                                \
    "some usable scanner covers the corridor towards +x out to the look-ahead")                 \
  X(boolean, plus_x_obstacle_present, "", dds, 0, kAlways, "an obstacle is tracked in the corridor towards +x") \
  X(f64, plus_x_obstacle_distance_m, "m", dds, 4, plus_x_obstacle_present,                       \
    "its filtered distance from x to its nearest point, along +x")                              \
  X(f64, plus_x_obstacle_velocity_mps, "m/s", dds, 4, plus_x_obstacle_present,                   \
    "its filtered velocity, world frame (+x positive)")                                         \
  X(boolean, minus_x_covered, "", dds, 0, kAlways,                                               \
    "some usable scanner covers the corridor towards -x out to the look-ahead")                 \
  X(boolean, minus_x_obstacle_present, "", dds, 0, kAlways, "an obstacle is tracked in the corridor towards -x") \
  X(f64, minus_x_obstacle_distance_m, "m", dds, 4, minus_x_obstacle_present,                     \
    "its filtered distance from x to its nearest point, along -x")                              \
  X(f64, minus_x_obstacle_velocity_mps, "m/s", dds, 4, minus_x_obstacle_present,                 \
    "its filtered velocity, world frame (+x positive)")
// clang-format on

// The C++ type of each `type` token (Mode: the struct's own mode type).
#define CRANED_RECORD_CPP_TYPE_u64 std::uint64_t
#define CRANED_RECORD_CPP_TYPE_u32 std::uint32_t
#define CRANED_RECORD_CPP_TYPE_f64 double
#define CRANED_RECORD_CPP_TYPE_boolean bool
#define CRANED_RECORD_CPP_TYPE_mode Mode
#define CRANED_RECORD_CPP_TYPE(type) CRANED_RECORD_CPP_TYPE_##type

// Expands its arguments only for the fields published on DDS.
#define CRANED_RECORD_IF_DDS_dds(...) __VA_ARGS__
#define CRANED_RECORD_IF_DDS_local(...)
#define CRANED_RECORD_IF_DDS(where, ...) CRANED_RECORD_IF_DDS_##where(__VA_ARGS__)

/// The members of a record struct: every field, or (where == dds) the DDS ones.
#define CRANED_RECORD_MEMBER_ALL(type, name, unit, where, precision, valid, description) \
  CRANED_RECORD_CPP_TYPE(type) name{};
#define CRANED_RECORD_MEMBER_DDS(type, name, unit, where, precision, valid, description) \
  CRANED_RECORD_IF_DDS(where, CRANED_RECORD_CPP_TYPE(type) name{};)

namespace craned::records {

enum class FieldType : std::uint8_t { kUInt64, kUInt32, kDouble, kBool, kMode };

struct FieldInfo {
  const char* name;  ///< as in the CSV header, the IDL and the JSON key
  const char* unit;  ///< SI unit ("" for counts, flags and the mode)
  FieldType type;
  bool dds;              ///< published in craned/state
  int csv_precision;     ///< digits after the point in the CSV (doubles)
  const char* valid_if;  ///< the boolean field that makes it meaningful, or nullptr
  const char* description;
};

namespace detail {
inline constexpr FieldType field_type_u64 = FieldType::kUInt64;
inline constexpr FieldType field_type_u32 = FieldType::kUInt32;
inline constexpr FieldType field_type_f64 = FieldType::kDouble;
inline constexpr FieldType field_type_boolean = FieldType::kBool;
inline constexpr FieldType field_type_mode = FieldType::kMode;
inline constexpr bool is_dds_dds = true;
inline constexpr bool is_dds_local = false;
constexpr const char* valid_name(const char* name) {
  return name[0] == 'k' && name[1] == 'A' ? nullptr : name;  // kAlways -> nullptr
}
}  // namespace detail

#define CRANED_RECORD_FIELD_INFO(type, name, unit, where, precision, valid, description) \
  FieldInfo{#name,                                                                       \
            unit,                                                                        \
            detail::field_type_##type,                                                   \
            detail::is_dds_##where,                                                      \
            precision,                                                                   \
            detail::valid_name(#valid),                                                  \
            description},
/// Every field of the cycle record, in the table's order.
inline constexpr FieldInfo kCycleFields[] = {CRANED_CYCLE_FIELDS(CRANED_RECORD_FIELD_INFO)};
#undef CRANED_RECORD_FIELD_INFO
inline constexpr std::size_t kCycleFieldCount = sizeof kCycleFields / sizeof kCycleFields[0];

/// Calls fn(info, value, valid) for every field of a record with all the
/// fields (daemon::CycleRecord), in the table's order; `valid` is the value of
/// the field's valid_if (true for kAlways).
template <class Record, class Fn>
void for_each_field(Record& r, Fn&& fn) {
  std::size_t i = 0;
#define CRANED_RECORD_VISIT(type, name, unit, where, precision, valid, description) \
  fn(kCycleFields[i++], r.name, static_cast<bool>(r.valid));
  CRANED_CYCLE_FIELDS(CRANED_RECORD_VISIT)
#undef CRANED_RECORD_VISIT
}

/// Calls fn(info, value) for every `dds` field of a record that has them
/// (dds::StateRecord, craned_State), in the table's order.
template <class Record, class Fn>
void for_each_dds_field(Record& r, Fn&& fn) {
  std::size_t i = 0;
#define CRANED_RECORD_VISIT(type, name, unit, where, precision, valid, description) \
  CRANED_RECORD_IF_DDS(where, fn(kCycleFields[i], r.name);)                         \
  ++i;
  CRANED_CYCLE_FIELDS(CRANED_RECORD_VISIT)
#undef CRANED_RECORD_VISIT
}

/// Copies every `dds` field from `from` to `to` (two records with those
/// fields, e.g. CycleRecord -> StateRecord -> craned_State) through
/// convert(out, in), which must exist for each pair of member types (same
/// type: a plain copy; the mode enums: a mapping).
template <class To, class From, class Convert>
void copy_dds_fields(To& to, const From& from, Convert&& convert) {
#define CRANED_RECORD_COPY(type, name, unit, where, precision, valid, description) \
  CRANED_RECORD_IF_DDS(where, convert(to.name, from.name);)
  CRANED_CYCLE_FIELDS(CRANED_RECORD_COPY)
#undef CRANED_RECORD_COPY
}

}  // namespace craned::records
