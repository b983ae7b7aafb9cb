#include "output_dir.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>
#include <mrfluid/io/config_error.hpp>
#include <stdexcept>
#include <string>

namespace mrf::app {

namespace fs = std::filesystem;

void check_output_directory(const fs::path& dir, bool force) {
  std::error_code error;
  const fs::file_status status = fs::status(dir, error);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status))
    throw io::ConfigError(dir.string() + ": the output path exists and is not a directory");
  if (!force && !fs::is_empty(dir, error))
    throw io::ConfigError(dir.string() +
                          ": the output directory exists and is not empty (--force writes "
                          "into it, replacing an earlier run's files)");
}

void prepare_output_directory(const fs::path& dir, bool force) {
  fs::create_directories(dir);
  if (!force) return;
  for (std::string_view name : kRunFiles) fs::remove(dir / name);
}

void write_file_atomically(const fs::path& file, std::string_view text) {
  fs::path partial = file;
  partial += ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    out.write(text.data(), std::streamsize(text.size()));
    out.close();
    if (!out) {
      fs::remove(partial);
      throw std::runtime_error(file.string() + ": cannot write the file");
    }
  }
  fs::rename(partial, file);
}

void sync_file(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY);
  const bool ok = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ::close(fd);
  if (!ok) throw std::runtime_error(file.string() + ": cannot sync the file to disk");
}

}  // namespace mrf::app
