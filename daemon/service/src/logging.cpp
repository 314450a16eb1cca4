#include "craned/service/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <cstdlib>
#include <memory>
#include <vector>

namespace craned::service {

LogTargets choose_log_targets(const char* invocation_id, const char* journal_stream,
                              const std::string& stderr_device_inode) {
  const auto set = [](const char* v) { return v != nullptr && *v != '\0'; };
  LogTargets t;
  t.journal = set(invocation_id) || set(journal_stream);
  // JOURNAL_STREAM names the stream systemd connected stdout/stderr to.
  const bool stderr_is_journal =
      set(journal_stream) && !stderr_device_inode.empty() && stderr_device_inode == journal_stream;
  t.console = !(t.journal && stderr_is_journal);
  return t;
}

LogTargets setup_logging(const std::string& name, spdlog::level::level_enum level) {
  std::string stderr_id;
  struct stat st {};
  if (fstat(2, &st) == 0) {
    stderr_id = std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
                std::to_string(static_cast<unsigned long long>(st.st_ino));
  }
  const LogTargets t =
      choose_log_targets(std::getenv("INVOCATION_ID"), std::getenv("JOURNAL_STREAM"), stderr_id);

  std::vector<spdlog::sink_ptr> sinks;
  if (t.console) sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (t.journal) sinks.push_back(std::make_shared<spdlog::sinks::systemd_sink_mt>(name));
  auto logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  logger->set_level(level);
  spdlog::set_default_logger(logger);
  return t;
}

}  // namespace craned::service
