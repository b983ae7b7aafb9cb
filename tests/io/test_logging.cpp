// mrfluid's logger (io/logging.hpp): named "mrfluid", replaceable by a host program, and the
// command setup that logs to a file as well and gives the host's logger back afterwards.
#include <doctest/doctest.h>
#include <spdlog/logger.h>
#include <spdlog/sinks/ostream_sink.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <mrfluid/io/logging.hpp>
#include <sstream>
#include <string>

namespace {

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("logging: a named logger that a host program can replace") {
  CHECK(mrf::io::logger()->name() == "mrfluid");
  std::ostringstream captured;
  auto host = std::make_shared<spdlog::logger>(
      "host", std::make_shared<spdlog::sinks::ostream_sink_st>(captured));
  mrf::io::set_logger(host);
  CHECK(mrf::io::logger() == host);
  mrf::io::logger()->info("to the host");
  CHECK(captured.str().find("to the host") != std::string::npos);
  mrf::io::set_logger(nullptr);
  CHECK(mrf::io::logger()->name() == "mrfluid");
}

TEST_CASE("logging: a command's log goes to its file and gives the previous logger back") {
  const auto file = std::filesystem::temp_directory_path() /
                    ("mrfluid_log_" + std::to_string(::getpid()) + ".log");
  std::ostringstream captured;
  auto host = std::make_shared<spdlog::logger>(
      "host", std::make_shared<spdlog::sinks::ostream_sink_st>(captured));
  mrf::io::set_logger(host);
  {
    mrf::io::CommandLog log(file);
    CHECK(mrf::io::logger()->name() == "mrfluid");
    CHECK(&*mrf::io::logger() == &log.log());
    mrf::io::logger()->warn("a warning for both");
    log.to_file("only in the file");
    log.status("a status line");  // nothing when stderr is not a terminal; harmless if it is
  }
  CHECK(mrf::io::logger() == host);
  const std::string text = read(file);
  CHECK(text.find("[warning] a warning for both") != std::string::npos);
  CHECK(text.find("only in the file") != std::string::npos);
  CHECK(text.find("a status line") == std::string::npos);
  CHECK(captured.str().empty());  // the host's logger was not used meanwhile
  mrf::io::set_logger(nullptr);
  std::filesystem::remove(file);
}
