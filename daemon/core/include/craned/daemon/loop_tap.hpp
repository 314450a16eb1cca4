// What the control loop hands a recorder besides its drivers' samples (those
// are taken at the driver interface by wrapping the drivers): the inputs
// that reach the loop from other threads and its outputs, each with the
// loop clock's time of the cycle. A replay feeds the inputs back at the same
// cycles (crane-replay) and compares the outputs.
//
//   started     once, from ControlLoop::start(): the loop's epoch (t_s = 0)
//   command     every DDS command the cycle took from its queues, in the
//               order taken (its verdict is one of the events)
//   shutdown    the cycle in which the loop saw the shutdown request
//   margin      every stop-margin update the cycle took from the stop
//               monitor (before applying it)
//   event       every event the loop pushed (mode changes, brake decisions,
//               faults, verdicts, overruns), stamped by the loop
//   cycle       every cycle's record (the one field table, daemon/records)
//
// Threads: the control thread (RT): an implementation copies the record into
// a fixed-size queue and returns; it never allocates, blocks, logs or writes
// a file (daemon/recording's DaemonRecorder). started() runs on the start-up
// thread before the control thread starts.
#pragma once

#include "craned/daemon/clock.hpp"
#include "craned/daemon/stop_channels.hpp"
#include "craned/daemon/telemetry.hpp"
#include "craned/dds/records.hpp"

namespace craned::daemon {

class LoopTap {
 public:
  virtual ~LoopTap() = default;
  virtual void started(TimeNs epoch_ns) = 0;
  virtual void command(TimeNs now_ns, const dds::CommandRecord& c) = 0;
  virtual void shutdown(TimeNs now_ns) = 0;
  virtual void margin(TimeNs now_ns, const MarginUpdate& u) = 0;
  virtual void event(const dds::EventRecord& e) = 0;
  virtual void cycle(TimeNs now_ns, const CycleRecord& r) = 0;
};

}  // namespace craned::daemon
