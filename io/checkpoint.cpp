// The checkpoint file (docs/output.md):
//
//   /                 attributes format = "mrfluid checkpoint", version = 1, step,
//                     rejected, frames (int64), t, dt, wall_seconds (float64),
//                     complete (int32 0/1), case_file
//   positions         [N][2]  float64
//   velocities        [N][2]  float64
//   densities         [M]     float64
//   stiffness         attributes stabilized (int32 0/1), rho (float64), rho_step,
//                     stiff_steps, switched_step (int64), h_last, err_last (float64);
//                     dataset mode [N][2] float64
//                     where there is one (absent from older checkpoints: defaults)
//   config            [bytes] uint8    the merged configuration, TOML text
//   counters          attributes, one float64 each
//
// HDF5 rather than a raw dump: h5dump shows what a run stopped at, and the types are
// stored with the numbers.
#include <fcntl.h>
#include <unistd.h>

#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/detail/hdf5.hpp>
#include <stdexcept>

namespace mrf::io {

namespace {

namespace h5 = detail::h5;

constexpr const char* kFormat = "mrfluid checkpoint";
constexpr long long kVersion = 1;

// fsync of a file or a directory: the rename of a checkpoint must not reach the disk
// before its contents.
void sync_path(const std::filesystem::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw std::runtime_error("cannot open for fsync");
  const int status = ::fsync(fd);
  ::close(fd);
  if (status != 0) throw std::runtime_error("fsync failed");
}

void write_pairs(hid_t file, const char* name, const std::vector<Checkpoint::Vec2>& v) {
  std::vector<double> flat;
  flat.reserve(2 * v.size());
  for (const auto& [x, y] : v) flat.push_back(x), flat.push_back(y);
  h5::write_dataset(file, name, flat, {v.size(), 2});
}

std::vector<Checkpoint::Vec2> read_pairs(hid_t file, const char* name) {
  const auto shape = h5::dataset_shape(file, name);
  if (shape.size() != 2 || shape[1] != 2)
    throw std::runtime_error(std::string(name) + " is not of shape [N][2]");
  const auto flat = h5::read_doubles(file, name);
  std::vector<Checkpoint::Vec2> v(shape[0]);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = {flat[2 * k], flat[2 * k + 1]};
  return v;
}

void write_file(const std::filesystem::path& file, const Checkpoint& c) {
  h5::Handle f(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
               "create");
  const hid_t id = f.get();
  h5::write_attribute(id, "format", std::string_view(kFormat));
  h5::write_attribute(id, "version", kVersion);
  h5::write_attribute(id, "step", static_cast<long long>(c.step));
  h5::write_attribute(id, "rejected", static_cast<long long>(c.rejected));
  h5::write_attribute(id, "frames", static_cast<long long>(c.frames));
  h5::write_attribute(id, "t", c.t);
  h5::write_attribute(id, "dt", c.dt);
  h5::write_attribute(id, "wall_seconds", c.wall_seconds);
  h5::write_attribute(id, "complete", c.complete ? 1 : 0);
  h5::write_attribute(id, "case_file", std::string_view(c.case_file));
  write_pairs(id, "positions", c.positions);
  write_pairs(id, "velocities", c.velocities);
  h5::write_dataset(id, "densities", c.densities, {c.densities.size()});
  h5::write_text(id, "config", c.config);
  const auto stiffness = h5::create_group(id, "stiffness");
  const hid_t sid = stiffness.get();
  h5::write_attribute(sid, "stabilized", c.stiffness.stabilized ? 1 : 0);
  h5::write_attribute(sid, "rho", c.stiffness.rho);
  h5::write_attribute(sid, "rho_step", static_cast<long long>(c.stiffness.rho_step));
  h5::write_attribute(sid, "stiff_steps", static_cast<long long>(c.stiffness.stiff_steps));
  h5::write_attribute(sid, "switched_step", static_cast<long long>(c.stiffness.switched_step));
  h5::write_attribute(sid, "h_last", c.stiffness.h_last);
  h5::write_attribute(sid, "err_last", c.stiffness.err_last);
  if (!c.stiffness.mode.empty()) write_pairs(sid, "mode", c.stiffness.mode);
  const auto counters = h5::create_group(id, "counters");
  for (const auto& [name, value] : c.counters) h5::write_attribute(counters.get(), name, value);
  f.close("close");
}

Checkpoint read_file(const std::filesystem::path& file) {
  const h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open");
  const hid_t id = f.get();
  if (!h5::has_attribute(id, "format") || h5::read_string_attribute(id, "format") != kFormat)
    throw std::runtime_error("not an mrfluid checkpoint");
  if (const long long v = h5::read_integer_attribute(id, "version"); v != kVersion)
    throw std::runtime_error("checkpoint format version " + std::to_string(v) +
                             ", this mrfluid reads " + std::to_string(kVersion));
  Checkpoint c;
  c.step = long(h5::read_integer_attribute(id, "step"));
  c.rejected = long(h5::read_integer_attribute(id, "rejected"));
  c.frames = long(h5::read_integer_attribute(id, "frames"));
  c.t = h5::read_double_attribute(id, "t");
  c.dt = h5::read_double_attribute(id, "dt");
  c.wall_seconds = h5::read_double_attribute(id, "wall_seconds");
  c.complete = h5::read_integer_attribute(id, "complete") != 0;
  c.case_file = h5::read_string_attribute(id, "case_file");
  c.positions = read_pairs(id, "positions");
  c.velocities = read_pairs(id, "velocities");
  c.densities = h5::read_doubles(id, "densities");
  c.config = h5::read_text(id, "config");
  if (h5::exists(id, "stiffness")) {
    const auto stiffness = h5::open_group(id, "stiffness");
    const hid_t sid = stiffness.get();
    c.stiffness.stabilized = h5::read_integer_attribute(sid, "stabilized") != 0;
    c.stiffness.rho = h5::read_double_attribute(sid, "rho");
    c.stiffness.rho_step = long(h5::read_integer_attribute(sid, "rho_step"));
    c.stiffness.stiff_steps = long(h5::read_integer_attribute(sid, "stiff_steps"));
    c.stiffness.switched_step = long(h5::read_integer_attribute(sid, "switched_step"));
    c.stiffness.h_last = h5::read_double_attribute(sid, "h_last");
    c.stiffness.err_last = h5::read_double_attribute(sid, "err_last");
    if (h5::exists(sid, "mode")) c.stiffness.mode = read_pairs(sid, "mode");
    if (!c.stiffness.mode.empty() && c.stiffness.mode.size() != c.positions.size())
      throw std::runtime_error(std::to_string(c.stiffness.mode.size()) +
                               " stiffness mode entries for " + std::to_string(c.positions.size()) +
                               " positions");
    if (c.stiffness.stabilized && !(c.stiffness.rho > 0))
      throw std::runtime_error("stiffness: stabilized with rho " + std::to_string(c.stiffness.rho));
  }
  const auto counters = h5::open_group(id, "counters");
  std::vector<std::string> names;
  h5::check(H5Aiterate2(
                counters.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
                [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
                  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
                  return 0;
                },
                &names),
            "list counters");
  for (const std::string& name : names)
    c.counters[name] = h5::read_double_attribute(counters.get(), name);
  if (c.velocities.size() != c.positions.size() || c.positions.empty())
    throw std::runtime_error(std::to_string(c.positions.size()) + " positions and " +
                             std::to_string(c.velocities.size()) + " velocities");
  if (c.step < 0 || c.rejected < 0 || c.frames < 1 || !(c.t >= 0) || !(c.dt > 0))
    throw std::runtime_error("step, rejected, frames, t or dt out of range");
  return c;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c) {
  std::filesystem::path partial = file;
  partial += ".partial";
  h5::QuietErrors quiet;
  try {
    write_file(partial, c);
    sync_path(partial, false);
    std::filesystem::rename(partial, file);
    const auto dir = file.parent_path();
    sync_path(dir.empty() ? "." : dir, true);
  } catch (const std::exception& e) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    throw std::runtime_error(file.string() + ": cannot write the checkpoint: " + e.what());
  }
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(file, error))
    throw std::runtime_error(file.string() + ": no checkpoint (the file does not exist)");
  h5::QuietErrors quiet;
  try {
    return read_file(file);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": not a readable checkpoint: " + e.what());
  }
}

}  // namespace mrf::io
