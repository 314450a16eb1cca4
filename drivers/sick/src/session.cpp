// Start-up handshake, reconnect back-off and stale detection. See session.hpp.
#include "craned/drivers/sick/session.hpp"

#include <algorithm>

#include "craned/drivers/sick/cola.hpp"

namespace craned::drivers::sick {

namespace {

struct StepInfo {
  const char* request;     ///< payload sent for this step
  const char* reply_type;  ///< the reply that answers it
  const char* reply_name;
  const char* no_reply;  ///< failure text when it does not come
};

StepInfo info(StartupSequence::Step step) {
  using S = StartupSequence::Step;
  switch (step) {
    case S::kSetAccessMode:
      return {"sMN SetAccessMode 03 F4724744", "sAN", "SetAccessMode", "no reply to SetAccessMode"};
    case S::kStartMeasurement:
      return {"sMN LMCstartmeas", "sAN", "LMCstartmeas", "no reply to LMCstartmeas"};
    case S::kWaitReady:
      return {"sRN STlms", "sRA", "STlms", "no reply to STlms"};
    case S::kRun:
      return {"sMN Run", "sAN", "Run", "no reply to Run"};
    case S::kEnableScans:
      return {"sEN LMDscandata 1", "sEA", "LMDscandata", "no reply to sEN LMDscandata"};
    default:
      return {"", "", "", ""};
  }
}

}  // namespace

const char* to_string(StartupSequence::Step step) {
  using S = StartupSequence::Step;
  switch (step) {
    case S::kIdle:
      return "idle";
    case S::kSetAccessMode:
      return "set access mode";
    case S::kStartMeasurement:
      return "start measurement";
    case S::kWaitReady:
      return "wait until ready";
    case S::kRun:
      return "run";
    case S::kEnableScans:
      return "enable scans";
    case S::kStreaming:
      return "streaming";
    case S::kFailed:
      return "failed";
  }
  return "unknown";
}

void StartupSequence::start(TimeNs now) {
  failure_ = "";
  device_error_.reset();
  ready_polls_ = 0;
  enter(Step::kSetAccessMode, now);
}

void StartupSequence::enter(Step step, TimeNs now) {
  step_ = step;
  awaiting_reply_ = false;
  request_due_ = step != Step::kStreaming && step != Step::kFailed && step != Step::kIdle;
  due_at_ = now;
  if (step == Step::kWaitReady) ready_since_ = now;
}

void StartupSequence::fail(const char* why) {
  step_ = Step::kFailed;
  failure_ = why;
  request_due_ = false;
  awaiting_reply_ = false;
}

std::optional<std::string_view> StartupSequence::poll(TimeNs now) {
  if (step_ == Step::kIdle || done() || failed()) return std::nullopt;
  if (awaiting_reply_ && now - sent_at_ > timing_.reply_timeout_ns) {
    fail(info(step_).no_reply);
    return std::nullopt;
  }
  if (step_ == Step::kWaitReady && now - ready_since_ > timing_.ready_timeout_ns) {
    fail("device did not get ready (STlms != 7)");
    return std::nullopt;
  }
  if (!request_due_ || now < due_at_) return std::nullopt;
  request_due_ = false;
  awaiting_reply_ = true;
  sent_at_ = now;
  if (step_ == Step::kWaitReady) ++ready_polls_;
  return std::string_view(info(step_).request);
}

void StartupSequence::on_telegram(std::string_view payload, TimeNs now) {
  if (!awaiting_reply_) {
    ++ignored_;
    return;
  }
  const auto reply = parse_reply(payload);
  if (!reply) {
    ++ignored_;
    return;
  }
  if (reply->type == "sFA") {
    device_error_ = reply->value;
    fail("device answered sFA (error)");
    return;
  }
  const StepInfo expected = info(step_);
  if (reply->type != expected.reply_type || reply->name != expected.reply_name) {
    ++ignored_;  // e.g. an sSN LMDscandata from a previous session
    return;
  }
  const std::optional<std::uint32_t> v = reply->value;
  switch (step_) {
    case Step::kSetAccessMode:
      if (v != 1u) return fail("SetAccessMode refused (password)");
      return enter(Step::kStartMeasurement, now);
    case Step::kStartMeasurement:
      if (v != 0u) return fail("LMCstartmeas refused");
      return enter(Step::kWaitReady, now);
    case Step::kWaitReady:
      if (v == 7u) return enter(Step::kRun, now);
      // Not ready yet: ask again after the poll interval.
      awaiting_reply_ = false;
      request_due_ = true;
      due_at_ = now + timing_.ready_poll_interval_ns;
      return;
    case Step::kRun:
      if (v != 1u) return fail("Run refused");
      return enter(Step::kEnableScans, now);
    case Step::kEnableScans:
      if (v != 1u) return fail("sEN LMDscandata refused");
      return enter(Step::kStreaming, now);
    default:
      ++ignored_;
      return;
  }
}

ReconnectBackoff::ReconnectBackoff(TimeNs min_ns, TimeNs max_ns)
    : min_ns_(min_ns), max_ns_(std::max(min_ns, max_ns)), next_ns_(min_ns) {}

TimeNs ReconnectBackoff::on_failure(TimeNs now) {
  const TimeNs delay = next_ns_;
  ++failures_;
  next_ns_ = delay >= max_ns_ / 2 ? max_ns_ : delay * 2;
  return now + delay;
}

void ReconnectBackoff::on_success() {
  next_ns_ = min_ns_;
  failures_ = 0;
}

void StaleMonitor::on_new_sample(TimeNs now) {
  seen_ = true;
  last_ns_ = now;
  stale_ = false;
}

bool StaleMonitor::update(TimeNs now) {
  if (!seen_) return stale_;
  const bool stale_now = now - last_ns_ > stale_after_ns_;
  if (stale_now && !stale_) ++stale_events_;
  stale_ = stale_now;
  return stale_;
}

}  // namespace craned::drivers::sick
