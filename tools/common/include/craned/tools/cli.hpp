// Small helpers shared by the command-line tools (and craned): --version and
// the exit codes in --help (add_standard_flags), parsing with exit code 2 for
// every usage error (parse_cli), a usage error that names the flag and the
// value (exit code 2), number formatting for messages, and the initial-state
// flags (--v0 --theta0 --thetadot0) of the braking tools.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

#include "craned/version/version.hpp"

namespace craned::tools {

/// One exit status of a tool and what it means, for --help.
struct ExitCode {
  int code;
  const char* meaning;
};

/// The help text of `codes`: "Exit status:" and one line per code.
inline std::string exit_codes_text(std::initializer_list<ExitCode> codes) {
  std::string text = "Exit status:\n";
  for (const ExitCode& c : codes) {
    text += "  " + std::to_string(c.code) + "  " + c.meaning + "\n";
  }
  return text;
}

/// Every tool: --version prints "PROGRAM X.Y.Z (git DESCRIBE)" and exits 0;
/// --help ends with `extra` (if any) and the exit codes. Exit code 2 (bad
/// arguments) is every tool's, from parse_cli.
inline void add_standard_flags(CLI::App& app, const std::string& program,
                               std::initializer_list<ExitCode> codes,
                               const std::string& extra = "") {
  app.set_version_flag("--version", version::version_line(program),
                       "print the version (project version and git describe) and exit");
  app.footer((extra.empty() ? "" : extra + "\n\n") + exit_codes_text(codes));
}

/// Parses the command line. Returns -1 to go on, else the exit status: 0
/// after --help or --version, 2 for any usage error (CLI11's own codes are
/// not used, so that every tool's 2 means "bad arguments").
inline int parse_cli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return -1;
}

/// CLI11_PARSE with exit status 2 for usage errors (parse_cli).
#define CRANED_TOOL_PARSE(app, argc, argv)                                            \
  if (const int craned_parse_rc_ = ::craned::tools::parse_cli((app), (argc), (argv)); \
      craned_parse_rc_ >= 0)                                                          \
  return craned_parse_rc_

/// Prints "PROGRAM: MESSAGE" to stderr and exits with 2.
[[noreturn]] inline void usage_error(const std::string& program, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", program.c_str(), message.c_str());
  std::exit(2);
}

/// A number for a message (9 significant digits; JSON goes through
/// craned/json/json.hpp, which reads back to the same double).
inline std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// The state at the braking decision, from --v0 (required), --theta0, --thetadot0.
struct InitialStateFlags {
  double v0 = 0.0;
  double theta0 = 0.0;
  double thetadot0 = 0.0;

  /// v0_required = false: --v0 defaults to 0 (crane-limit --move).
  void add_to(CLI::App& app, bool v0_required = true) {
    auto* v = app.add_option("--v0", v0, "trolley velocity at the braking decision, m/s");
    if (v0_required) v->required();
    app.add_option("--theta0", theta0, "swing angle at the braking decision, rad");
    app.add_option("--thetadot0", thetadot0, "swing rate at the braking decision, rad/s");
  }
  /// Every value finite, or a usage error naming the flag.
  void require_finite(const std::string& program) const {
    check(program, "--v0", v0);
    check(program, "--theta0", theta0);
    check(program, "--thetadot0", thetadot0);
  }

 private:
  static void check(const std::string& program, const char* flag, double v) {
    if (!std::isfinite(v)) {
      usage_error(program, std::string(flag) + ": must be a finite number, got " + number_text(v));
    }
  }
};

}  // namespace craned::tools
