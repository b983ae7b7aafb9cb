#pragma once
// mrfluid's logging: one named spdlog logger, "mrfluid", that the commands (and any library
// code) log to. A host program replaces it with its own through set_logger(); nothing here
// touches spdlog's registry or its default logger, so a host's logging is left alone.
// CommandLog is the setup of one command run: messages on stderr and in a log file, and on
// a terminal a progress line that is redrawn in place.
//
//   mrf::io::set_logger(my_logger);                     // a host program, once
//   mrf::io::logger()->info("{} particles", n);
//
//   mrf::io::CommandLog log("out/mrfluid.log");         // mrfluid run: stderr + file
//   log.status("t = 1.2 tau, 40 steps");                // terminal only, overwritten
#include <filesystem>
#include <memory>
#include <string_view>

namespace spdlog {
class logger;
}

namespace mrf::io {

/// The current logger: the host's (set_logger) or CommandLog's, else a default "mrfluid"
/// logger that writes to stderr.
std::shared_ptr<spdlog::logger> logger();

/// Makes `replacement` the logger mrfluid logs to; nullptr restores the default.
void set_logger(std::shared_ptr<spdlog::logger> replacement);

/// The logger of one command run, installed with set_logger() while it lives (the
/// previous one comes back after). Its "mrfluid" logger writes to stderr and, when a file
/// is named, to that file (appended to, with dates). When stderr is a terminal, status()
/// shows a line that each call overwrites (carriage return), and log messages are written
/// above it.
class CommandLog {
 public:
  explicit CommandLog(const std::filesystem::path& log_file = {});
  ~CommandLog();
  CommandLog(const CommandLog&) = delete;
  CommandLog& operator=(const CommandLog&) = delete;

  bool terminal() const;  ///< whether stderr is a terminal (isatty)
  spdlog::logger& log() const;
  /// Replaces the status line (terminal only; does nothing otherwise).
  void status(std::string_view line);
  /// Ends the status line, so that what follows starts on a line of its own.
  void end_status();
  /// A message for the log file only (the terminal has it in the status line already).
  void to_file(std::string_view line);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrf::io
