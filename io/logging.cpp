#include <spdlog/logger.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <mrfluid/io/logging.hpp>
#include <mutex>
#include <string>
#include <utility>

namespace mrf::io {

namespace {

constexpr const char* kName = "mrfluid";
constexpr const char* kTerminalPattern = "[%T] [%l] %v";
constexpr const char* kFilePattern = "[%Y-%m-%d %T.%e] [%l] %v";

std::mutex& logger_mutex() {
  static std::mutex m;
  return m;
}

std::shared_ptr<spdlog::logger>& current() {
  static std::shared_ptr<spdlog::logger> l;
  return l;
}

std::shared_ptr<spdlog::logger> default_logger() {
  static const auto l = [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    sink->set_pattern(kTerminalPattern);
    return std::make_shared<spdlog::logger>(kName, std::move(sink));
  }();
  return l;
}

// stderr on a terminal: each message first erases the status line ("\r" and erase to end
// of line, ESC [K), and the status line is drawn again below it, so messages and the
// progress line never run into each other.
class TerminalSink : public spdlog::sinks::base_sink<std::mutex> {
 public:
  void status(std::string_view line) {
    std::lock_guard lock(mutex_);
    status_.assign(line);
    draw_status();
  }
  void end_status() {
    std::lock_guard lock(mutex_);
    if (!status_.empty()) std::fputs("\n", stderr);
    status_.clear();
    std::fflush(stderr);
  }

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    spdlog::memory_buf_t text;
    formatter_->format(msg, text);
    std::fputs("\r\033[K", stderr);
    std::fwrite(text.data(), 1, text.size(), stderr);
    draw_status();
  }
  void flush_() override { std::fflush(stderr); }

 private:
  void draw_status() {
    if (status_.empty()) return;
    // A line longer than the terminal wraps, and "\r" then only returns to the start of
    // its last row: cut it to the width so that it is redrawn in place.
    std::size_t width = status_.size();
    winsize size{};
    if (ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 1)
      width = std::min<std::size_t>(width, size.ws_col - 1);
    std::fputs("\r", stderr);
    std::fwrite(status_.data(), 1, width, stderr);
    std::fputs("\033[K", stderr);
    std::fflush(stderr);
  }
  std::string status_;
};

}  // namespace

std::shared_ptr<spdlog::logger> logger() {
  std::lock_guard lock(logger_mutex());
  return current() ? current() : default_logger();
}

void set_logger(std::shared_ptr<spdlog::logger> replacement) {
  std::lock_guard lock(logger_mutex());
  current() = std::move(replacement);
}

struct CommandLog::Impl {
  std::shared_ptr<spdlog::logger> previous, logger;
  std::shared_ptr<TerminalSink> terminal;          // when stderr is a terminal
  std::shared_ptr<spdlog::logger> file = nullptr;  // the file sink alone, for to_file()
};

CommandLog::CommandLog(const std::filesystem::path& log_file) : impl_(std::make_unique<Impl>()) {
  std::vector<spdlog::sink_ptr> sinks;
  if (isatty(STDERR_FILENO)) {
    impl_->terminal = std::make_shared<TerminalSink>();
    sinks.push_back(impl_->terminal);
  } else {
    sinks.push_back(std::make_shared<spdlog::sinks::stderr_sink_mt>());
  }
  sinks.back()->set_pattern(kTerminalPattern);
  if (!log_file.empty()) {
    auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_file.string());
    file->set_pattern(kFilePattern);
    sinks.push_back(file);
    impl_->file = std::make_shared<spdlog::logger>(kName, file);
    impl_->file->flush_on(spdlog::level::trace);  // the log of a crashed run is complete
  }
  impl_->logger = std::make_shared<spdlog::logger>(kName, sinks.begin(), sinks.end());
  impl_->logger->flush_on(spdlog::level::trace);
  std::lock_guard lock(logger_mutex());
  impl_->previous = current();
  current() = impl_->logger;
}

CommandLog::~CommandLog() {
  end_status();
  std::lock_guard lock(logger_mutex());
  current() = impl_->previous;
}

bool CommandLog::terminal() const {
  return impl_->terminal != nullptr;
}

spdlog::logger& CommandLog::log() const {
  return *impl_->logger;
}

void CommandLog::status(std::string_view line) {
  if (impl_->terminal) impl_->terminal->status(line);
}

void CommandLog::end_status() {
  if (impl_->terminal) impl_->terminal->end_status();
}

void CommandLog::to_file(std::string_view line) {
  if (impl_->file) impl_->file->info("{}", line);
}

}  // namespace mrf::io
