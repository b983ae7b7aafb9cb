#pragma once
// The output directory of `mrfluid run`: which files a run writes there, when a directory
// may receive them, and writing a whole file so that it is either complete or absent
// (docs/output.md).
#include <filesystem>
#include <string_view>

namespace mrf::app {

/// Every file `mrfluid run` writes into its output directory.
inline constexpr std::string_view kRunFiles[] = {
    "config.toml",   "observables.csv", "trajectory.h5", "trajectory.xmf",
    "checkpoint.h5", "mrfluid.log",     "summary.json"};

/// Throws io::ConfigError naming `dir` unless it is absent, an empty directory or (with
/// `force`) any directory: an earlier run's results are never overwritten by accident.
void check_output_directory(const std::filesystem::path& dir, bool force);

/// Creates `dir` (and its parents). With `force`, removes the run files an earlier run
/// left there (kRunFiles only), so none of them can be taken for this run's.
void prepare_output_directory(const std::filesystem::path& dir, bool force);

/// Writes `text` to `file` through a temporary file renamed into place, so a reader (or a
/// crash) never sees half of it. Throws std::runtime_error naming the file.
void write_file_atomically(const std::filesystem::path& file, std::string_view text);

/// fsync: what was written to `file` is on the disk, not only in the system's cache, so a
/// checkpoint written after it never refers to data a power cut could lose. Throws
/// std::runtime_error naming the file.
void sync_file(const std::filesystem::path& file);

}  // namespace mrf::app
