// The H5MD layout written by mrfluid (docs/output.md):
//
//   /h5md                      version = [1, 1]
//     author                   name
//     creator                  name = "mrfluid", version
//   /particles/all
//     box                      dimension = D, boundary = ["none", ...]; edges [Lx, Ly(, 0)]
//     position/{step, time, value [frames][N][D]}   D = 2, or 3 with z = 0
//     dipole/{step, time, value [frames][N][D]}     step, time: hard links to position's
//     chain_id/{step, time, value [frames][N]}
//   /observables/<name>/{step, time, value [rows]}
#include <algorithm>
#include <cstdlib>
#include <map>
#include <mrfluid/io/detail/hdf5.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <stdexcept>

namespace mrf::io {

namespace {

constexpr const char* kParticles = "/particles/all";
constexpr hsize_t kChunkRows = 1024;  // step, time and observables: small rows, many at once

// HDF5 calls of one public method, with its failures reported for the file.
template <class F>
auto guarded(const std::filesystem::path& path, F&& f) {
  detail::h5::QuietErrors quiet;
  try {
    return f();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

// File access for the trajectory. A kill can come inside a frame's H5Fflush, after the new
// chunks and the index that points to them are on disk but before the superblock's end of
// allocation (EOA) has been rewritten: the file then holds a reference past its recorded
// end, and HDF5 refuses the frame ("addr overflow") and any later write. Outside SWMR mode
// (which would leave a killed file unopenable without h5clear) HDF5 orders no metadata
// writes, so two measures. Allocations come from 1 MiB blocks (metadata and small raw
// data), so that the EOA moves once per block and not once per frame: a kill at each of
// 400 write calls of a small run left 60 files unreadable with HDF5's 2 kB blocks, none
// with these (tests/io/check_resume.py `tear`), for about 1 MiB of unused space in a file.
// And open() takes the EOA to the end of the file, which is what such a kill left behind.
// MRFLUID_HDF5_BLOCK_BYTES sets the block size, for the test that tears a file at will.
detail::h5::Handle trajectory_access() {
  detail::h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "file access properties");
  hsize_t block = hsize_t(1) << 20;
  if (const char* b = std::getenv("MRFLUID_HDF5_BLOCK_BYTES"))
    if (const long long v = std::atoll(b); v > 0) block = hsize_t(v);
  detail::h5::check(H5Pset_meta_block_size(fapl.get(), block), "metadata block size");
  detail::h5::check(H5Pset_small_data_block_size(fapl.get(), block), "small data block size");
  return fapl;
}

}  // namespace

// One time-dependent element: the datasets that grow together.
struct Series {
  detail::h5::Extensible step, time, value;

  void append(long step_number, double t, const void* value_row) {
    // value first and step last: readers take the frame count from step.
    value.append(value_row);
    time.append(&t);
    const long long s = step_number;
    step.append(&s);
  }

  // Rows up to and including `last_step`; the rest, and the rows of a half-written
  // append (value and time are written before step), go.
  void truncate_after(long last_step) {
    const auto steps = detail::h5::read_integers(step.id(), ".");
    const auto keep =
        hsize_t(std::upper_bound(steps.begin(), steps.end(), last_step) - steps.begin());
    step.truncate(keep);
    time.truncate(keep);
    value.truncate(keep);
    if (time.rows() != keep || value.rows() != keep)
      throw std::runtime_error("step, time and value of a series have different lengths");
  }
};

struct H5mdWriter::Impl {
  std::filesystem::path path;
  detail::h5::Handle file;
  std::size_t particles = 0;
  int dimension = 2;
  long last_step = -1;  // of the last frame
  std::string time_unit;
  Series position;
  detail::h5::Extensible dipole, chain_id;  // share position's step and time
  std::map<std::string, Series, std::less<>> observables;

  hid_t id() const {
    if (file.get() < 0) throw std::logic_error(path.string() + ": the H5MD file is closed");
    return file.get();
  }
};

namespace {

using detail::h5::Extensible;

// step (int64) and time (double) of a new element, time with its unit.
void create_clock(Series& s, hid_t group, const std::string& time_unit) {
  s.step = Extensible::create(group, "step", H5T_STD_I64LE, H5T_NATIVE_LLONG, {}, kChunkRows);
  s.time = Extensible::create(group, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, kChunkRows);
  detail::h5::write_attribute(s.time.id(), "unit", time_unit);
}

void write_header(H5mdWriter::Impl& m, const H5mdHeader& h) {
  const hid_t f = m.id();
  const auto h5md = detail::h5::create_group(f, "h5md");
  const int version[] = {1, 1};
  detail::h5::write_attribute(h5md.get(), "version", version);
  const auto author = detail::h5::create_group(h5md.get(), "author");
  detail::h5::write_attribute(author.get(), "name", h.author);
  const auto creator = detail::h5::create_group(h5md.get(), "creator");
  detail::h5::write_attribute(creator.get(), "name", "mrfluid");
  detail::h5::write_attribute(creator.get(), "version", h.creator_version);

  const auto particles = detail::h5::create_group(f, "particles");
  const auto all = detail::h5::create_group(particles.get(), "all");
  const auto box = detail::h5::create_group(all.get(), "box");
  const auto D = hsize_t(m.dimension);
  detail::h5::write_attribute(box.get(), "dimension", m.dimension);
  const std::string_view boundary[] = {"none", "none", "none"};  // walls or free: not periodic
  detail::h5::write_attribute(box.get(), "boundary", std::span(boundary, D));
  if (h.box_edges) {
    const double lengths[] = {(*h.box_edges)[0], (*h.box_edges)[1], 0.0};  // z = 0 in 3D
    detail::h5::write_dataset(box.get(), "edges", std::span(lengths, D), {D});
    const detail::h5::Handle edges(H5Dopen2(box.get(), "edges", H5P_DEFAULT), H5Dclose,
                                   "open box/edges");
    detail::h5::write_attribute(edges.get(), "unit", h.length_unit);
  }

  const hsize_t n = m.particles;
  const auto position = detail::h5::create_group(all.get(), "position");
  create_clock(m.position, position.get(), h.time_unit);
  // One frame per chunk: a frame is written, flushed and read as a whole.
  m.position.value =
      Extensible::create(position.get(), "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, D}, 1);
  detail::h5::write_attribute(m.position.value.id(), "unit", h.length_unit);

  auto shared_clock = [&](const char* name) {
    auto group = detail::h5::create_group(all.get(), name);
    for (const char* link : {"step", "time"}) {
      const std::string target = std::string(kParticles) + "/position/" + link;
      detail::h5::check(
          H5Lcreate_hard(f, target.c_str(), group.get(), link, H5P_DEFAULT, H5P_DEFAULT),
          std::string("link ") + name + "/" + link);
    }
    return group;
  };
  const auto dipole = shared_clock("dipole");
  m.dipole =
      Extensible::create(dipole.get(), "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, D}, 1);
  detail::h5::write_attribute(m.dipole.id(), "unit", h.dipole_unit);
  const auto chain_id = shared_clock("chain_id");
  m.chain_id = Extensible::create(chain_id.get(), "value", H5T_STD_I32LE, H5T_NATIVE_INT, {n}, 1);
}

void open_layout(H5mdWriter::Impl& m) {
  const hid_t f = m.id();
  const auto position = detail::h5::open_group(f, std::string(kParticles) + "/position");
  m.position.step = Extensible::open(position.get(), "step", H5T_NATIVE_LLONG);
  m.position.time = Extensible::open(position.get(), "time", H5T_NATIVE_DOUBLE);
  m.position.value = Extensible::open(position.get(), "value", H5T_NATIVE_DOUBLE);
  m.time_unit = detail::h5::read_string_attribute(m.position.time.id(), "unit");
  const auto& row = m.position.value.row();
  if (row.size() != 2 || (row[1] != 2 && row[1] != 3))
    throw std::runtime_error("position/value is not of shape [frames][N][2 or 3]");
  m.particles = row[0];
  m.dimension = int(row[1]);
  const auto steps = detail::h5::read_integers(position.get(), "step");
  if (!steps.empty()) m.last_step = long(steps.back());
  const auto dipole = detail::h5::open_group(f, std::string(kParticles) + "/dipole");
  m.dipole = Extensible::open(dipole.get(), "value", H5T_NATIVE_DOUBLE);
  const auto chain_id = detail::h5::open_group(f, std::string(kParticles) + "/chain_id");
  m.chain_id = Extensible::open(chain_id.get(), "value", H5T_NATIVE_INT);
  if (m.dipole.row() != row || m.chain_id.row() != std::vector<hsize_t>{row[0]})
    throw std::runtime_error("dipole or chain_id does not match the shape of position");

  if (!detail::h5::exists(f, "observables")) return;
  const auto observables = detail::h5::open_group(f, "observables");
  H5G_info_t info;
  detail::h5::check(H5Gget_info(observables.get(), &info), "list /observables");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256] = {};
    detail::h5::check(H5Lget_name_by_idx(observables.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i,
                                         name, sizeof name, H5P_DEFAULT),
                      "list /observables");
    const auto group = detail::h5::open_group(observables.get(), name);
    Series s;
    s.step = Extensible::open(group.get(), "step", H5T_NATIVE_LLONG);
    s.time = Extensible::open(group.get(), "time", H5T_NATIVE_DOUBLE);
    s.value = Extensible::open(group.get(), "value", H5T_NATIVE_DOUBLE);
    m.observables.emplace(name, std::move(s));
  }
}

// Rows of [N][2] as rows of [N][D], z = 0.
std::vector<double> padded(std::span<const H5mdWriter::Vec2> v, int dimension) {
  std::vector<double> out;
  out.reserve(v.size() * std::size_t(dimension));
  for (const auto& [x, y] : v) {
    out.push_back(x), out.push_back(y);
    if (dimension == 3) out.push_back(0.0);
  }
  return out;
}

}  // namespace

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
H5mdWriter::H5mdWriter(H5mdWriter&&) noexcept = default;
H5mdWriter& H5mdWriter::operator=(H5mdWriter&&) noexcept = default;

H5mdWriter::~H5mdWriter() {
  if (!impl_) return;
  try {
    close();
  } catch (...) {  // a destructor must not throw; close() reports the same failure
  }
}

H5mdWriter H5mdWriter::create(const std::filesystem::path& file, const H5mdHeader& header) {
  if (header.particles == 0)
    throw std::invalid_argument(file.string() + ": an H5MD trajectory needs at least 1 particle");
  if (header.dimension != 2 && header.dimension != 3)
    throw std::invalid_argument(file.string() + ": dimension " + std::to_string(header.dimension) +
                                ", expected 2 or 3");
  auto m = std::make_unique<Impl>();
  m->path = file;
  m->particles = header.particles;
  m->dimension = header.dimension;
  m->time_unit = header.time_unit;
  guarded(file, [&] {
    m->file = detail::h5::Handle(
        H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, trajectory_access().get()), H5Fclose,
        "create");
    write_header(*m, header);
    detail::h5::check(H5Fflush(m->file.get(), H5F_SCOPE_GLOBAL), "flush");
  });
  return H5mdWriter(std::move(m));
}

H5mdWriter H5mdWriter::open(const std::filesystem::path& file) {
  auto m = std::make_unique<Impl>();
  m->path = file;
  guarded(file, [&] {
    m->file = detail::h5::Handle(H5Fopen(file.c_str(), H5F_ACC_RDWR, trajectory_access().get()),
                                 H5Fclose, "open for appending");
    // EOA = max(EOA, end of file): covers what a kill inside a flush wrote past the
    // recorded end (above); changes nothing in a file that was closed or flushed whole.
    detail::h5::check(H5Fincrement_filesize(m->file.get(), 0), "end of allocation");
    open_layout(*m);
  });
  return H5mdWriter(std::move(m));
}

void H5mdWriter::append_frame(long step, double time, std::span<const Vec2> positions,
                              std::span<const Vec2> dipoles, std::span<const int> chain_ids) {
  Impl& m = *impl_;
  const std::size_t n = m.particles;
  if (positions.size() != n || dipoles.size() != n || chain_ids.size() != n)
    throw std::invalid_argument(
        m.path.string() + ": a frame needs " + std::to_string(n) +
        " positions, dipoles and chain ids; got " + std::to_string(positions.size()) + ", " +
        std::to_string(dipoles.size()) + ", " + std::to_string(chain_ids.size()));
  guarded(m.path, [&] {
    m.id();
    m.dipole.append(padded(dipoles, m.dimension).data());
    m.chain_id.append(chain_ids.data());
    m.position.append(step, time, padded(positions, m.dimension).data());
    m.last_step = step;
    detail::h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), "flush");
  });
}

void H5mdWriter::append_observable(std::string_view name, long step, double time, double value,
                                   std::string_view unit) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    auto it = m.observables.find(name);
    if (it == m.observables.end()) {
      const std::string path = "observables/" + std::string(name);
      Series s;
      if (detail::h5::exists(m.id(), path)) {  // from an earlier run of this file
        const auto group = detail::h5::open_group(m.id(), path);
        s.step = Extensible::open(group.get(), "step", H5T_NATIVE_LLONG);
        s.time = Extensible::open(group.get(), "time", H5T_NATIVE_DOUBLE);
        s.value = Extensible::open(group.get(), "value", H5T_NATIVE_DOUBLE);
      } else {
        if (!detail::h5::exists(m.id(), "observables"))
          detail::h5::create_group(m.id(), "observables");
        const auto group = detail::h5::create_group(m.id(), path);
        create_clock(s, group.get(), m.time_unit);
        s.value = Extensible::create(group.get(), "value", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {},
                                     kChunkRows);
        if (!unit.empty()) detail::h5::write_attribute(s.value.id(), "unit", unit);
      }
      it = m.observables.emplace(std::string(name), std::move(s)).first;
    }
    it->second.append(step, time, &value);
  });
}

void H5mdWriter::flush() {
  Impl& m = *impl_;
  guarded(m.path, [&] { detail::h5::check(H5Fflush(m.id(), H5F_SCOPE_GLOBAL), "flush"); });
}

void H5mdWriter::close() {
  Impl& m = *impl_;
  if (m.file.get() < 0) return;
  guarded(m.path, [&] {
    detail::h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), "flush");
    // Datasets first: the file only really closes when nothing in it is open.
    m.observables.clear();
    m.position = {};
    m.dipole = {};
    m.chain_id = {};
    m.file.close("close");
  });
}

void H5mdWriter::truncate_after(long step) {
  Impl& m = *impl_;
  guarded(m.path, [&] {
    m.id();
    m.position.truncate_after(step);
    const hsize_t frames = m.position.step.rows();
    const auto steps = detail::h5::read_integers(m.position.step.id(), ".");
    m.last_step = steps.empty() ? -1 : long(steps.back());
    m.dipole.truncate(frames);
    m.chain_id.truncate(frames);
    if (m.dipole.rows() != frames || m.chain_id.rows() != frames)
      throw std::runtime_error("dipole or chain_id has fewer frames than position");
    for (auto& [name, series] : m.observables) series.truncate_after(step);
    detail::h5::check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), "flush");
  });
}

std::size_t H5mdWriter::frames() const {
  return std::size_t(impl_->position.step.rows());
}

long H5mdWriter::last_frame_step() const {
  return impl_->last_step;
}

std::size_t H5mdWriter::particles() const {
  return impl_->particles;
}

int H5mdWriter::dimension() const {
  return impl_->dimension;
}

std::size_t H5mdWriter::observable_rows(std::string_view name) const {
  const auto it = impl_->observables.find(name);
  return it == impl_->observables.end() ? 0 : std::size_t(it->second.step.rows());
}

const std::filesystem::path& H5mdWriter::path() const {
  return impl_->path;
}

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

}  // namespace mrf::io
