#pragma once
// A trajectory file in the H5MD 1.1 layout (https://www.nongnu.org/h5md/h5md.html), the
// HDF5 format MD codes and their readers share: /h5md (version, author, creator),
// /particles/all/{box, position, dipole, chain_id} as time-dependent elements (step,
// time, value [frames][N][...]) with `unit` attributes, and /observables/<name>. 2D, or
// 3D with z = 0 for readers that assume three dimensions (output.dimension). Plain
// spans in, no HDF5 types out (the public header carries none), no dependency on the
// dynamics. Every frame is flushed to disk, so after a crash the file holds every frame
// appended before it. docs/output.md describes the layout and how to read it.
//
//   mrf::io::H5mdWriter out = mrf::io::H5mdWriter::create("trajectory.h5",
//       {.particles = 4, .box_edges = {{12.0, 12.0}}, .creator_version = "0.1.0"});
//   out.append_frame(0, 0.0, positions, dipoles, chain_ids);  // spans of N each
//   out.append_observable("mu_eff", 0, 0.0, 1.07);
//   out.close();                                              // or let it go out of scope
#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace mrf::io {

/// What a new file records once, before its first frame.
struct H5mdHeader {
  std::size_t particles = 0;  ///< N, fixed for the file; at least 1
  /// 2, or 3: positions, dipoles and box edges get z = 0 (box dimension 3).
  int dimension = 2;
  /// Container [0, Lx] x [0, Ly] (box/edges); none: free space (no edges written).
  std::optional<std::array<double, 2>> box_edges = std::nullopt;
  std::string author = "unknown";  ///< /h5md/author name
  std::string creator_version;     ///< /h5md/creator version (creator name is "mrfluid")
  std::string time_unit = "tau";   ///< `unit` of every time dataset
  std::string length_unit = "R";   ///< of positions and box edges
  std::string dipole_unit = "H0 R^2";
};

class H5mdWriter {
 public:
  using Vec2 = std::array<double, 2>;

  /// A new file (an existing one is replaced) holding the header and no frames.
  /// Throws std::runtime_error naming the file if HDF5 fails, std::invalid_argument for
  /// a header without particles.
  static H5mdWriter create(const std::filesystem::path& file, const H5mdHeader& header);
  /// A file that create() made, to append to (a continued run): N, dimension, units and
  /// the observables written so far are read from it.
  static H5mdWriter open(const std::filesystem::path& file);

  H5mdWriter(H5mdWriter&&) noexcept;
  H5mdWriter& operator=(H5mdWriter&&) noexcept;
  ~H5mdWriter();  ///< closes; errors on closing are swallowed here, not in close()

  /// One frame of /particles/all/{position, dipole, chain_id} at `step` and `time`; each
  /// span has N entries (std::invalid_argument otherwise), padded with z = 0 in 3D.
  /// Flushes the file.
  void append_frame(long step, double time, std::span<const Vec2> positions,
                    std::span<const Vec2> dipoles, std::span<const int> chain_ids);
  /// One scalar of /observables/<name>/{step, time, value}, created at its first use
  /// with `unit` on its value (none if empty: dimensionless). Not flushed until the next
  /// frame or flush().
  void append_observable(std::string_view name, long step, double time, double value,
                         std::string_view unit = {});
  void flush();
  /// Flushes and closes; later appends throw std::logic_error.
  void close();

  /// Drops every frame and observable row after `step`, and what a crash left of a frame
  /// half written, so that a run continued from a checkpoint at `step` appends without a
  /// doubled frame. Flushes. Throws std::runtime_error if the datasets of an element do
  /// not agree on their length below that (a damaged file).
  void truncate_after(long step);

  std::size_t frames() const;     ///< frames in the file
  long last_frame_step() const;   ///< step of the last frame; -1 without frames
  std::size_t particles() const;  ///< N
  int dimension() const;          ///< 2 or 3
  /// Rows of /observables/<name> (0 if it does not exist).
  std::size_t observable_rows(std::string_view name) const;
  const std::filesystem::path& path() const;

  struct Impl;

 private:
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The HDF5 library's version, "1.10.8".
std::string hdf5_version();

}  // namespace mrf::io
