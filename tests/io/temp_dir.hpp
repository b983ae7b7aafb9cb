#pragma once
// A fresh directory for one test's files, named after the test file's prefix and the
// process (ctest may run several test executables at once), removed afterwards.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <string_view>

namespace mrf::io::testing {

struct TempDir {
  std::filesystem::path path;
  explicit TempDir(std::string_view prefix)
      : path(std::filesystem::temp_directory_path() /
             (std::string(prefix) + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace mrf::io::testing
