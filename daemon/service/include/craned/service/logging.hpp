// Logging set-up of craned and its tools (spdlog). On a terminal: coloured
// console output on stderr. Under systemd ($INVOCATION_ID or $JOURNAL_STREAM
// set): the journal, through spdlog's systemd sink, with the log level as the
// journal priority. The console sink is then kept only when stderr is NOT
// already the journal stream (e.g. StandardError=tty), so that a line is
// never written to the journal twice. Called once at start-up from main();
// the real-time thread never logs.
#pragma once

#include <spdlog/common.h>

#include <optional>
#include <string>

namespace craned::service {

struct LogTargets {
  bool console = true;
  bool journal = false;
};

/// The decision, from the environment: `invocation_id` and `journal_stream`
/// are $INVOCATION_ID and $JOURNAL_STREAM (nullptr when unset);
/// `stderr_device_inode` is "<st_dev>:<st_ino>" of file descriptor 2 (the
/// format of $JOURNAL_STREAM), empty when unknown.
LogTargets choose_log_targets(const char* invocation_id, const char* journal_stream,
                              const std::string& stderr_device_inode);

/// Installs the default logger named `name` with the targets chosen from this
/// process's environment, at `level`. Returns the targets used.
LogTargets setup_logging(const std::string& name, spdlog::level::level_enum level);

}  // namespace craned::service
