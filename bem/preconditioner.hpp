#pragma once
// Block-Jacobi preconditioner over clusters of near-touching particles. What slows
// GMRES at high contrast (lambda -> 1) is the strong, local coupling of particles a few
// per cent of a radius apart (SPEC §2.2); each cluster's block of the discrete operator
// (point sums plus the exact near-field corrections, i.e. exactly what the matvec
// applies) is factored once per geometry and inverted at every iteration.
//
// A block depends only on its particles' relative positions and node counts (the
// Fourier nodes sit at fixed angles, discretization.cpp), so a time stepper can hand the
// preconditioner of a nearby configuration in: blocks with the same particles, the same
// nodes and relative displacements below `reuse_shift` keep its factorisation. Any
// fixed M is a valid preconditioner; a stale block only costs iterations, never accuracy.
#include <cstddef>
#include <memory>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/near_field.hpp>
#include <span>
#include <vector>

namespace mrf::bem {

struct ClusterOptions {
  double gap = 0.25;      ///< particles closer than this (surface gap, in radii) are joined
  int max_particles = 8;  ///< largest cluster; closest pairs are joined first
  /// Largest cluster in unknowns: factoring costs n^3 and every application n^2, so a
  /// chain of eight finely resolved particles costs more than the iterations it saves
  /// (1024 chained particles at 1e-3: 8 particles a block 49 s, 256 unknowns with reuse
  /// 25 s, for the same steps; perf/RESULTS.md).
  std::size_t max_unknowns = 256;
  /// A block of `previous` is reused when no member moved more than this (radii)
  /// relative to the block's first member.
  double reuse_shift = 0.05;
};

class ClusterPreconditioner {
 public:
  /// `previous`, if given, lends the factorisations of its blocks that still fit
  /// (see above); it may be destroyed afterwards.
  ClusterPreconditioner(const Problem& problem, const BoundaryMesh& mesh,
                        const NearMatrix& near_matrix, ClusterOptions options = {},
                        const ClusterPreconditioner* previous = nullptr);
  ~ClusterPreconditioner();
  ClusterPreconditioner(ClusterPreconditioner&&) noexcept;
  ClusterPreconditioner& operator=(ClusterPreconditioner&&) noexcept;

  /// out = M^{-1} in: cluster blocks inverted, every other unknown passed through.
  void apply(std::span<const double> in, std::span<double> out) const;

  std::size_t clusters() const;          ///< clusters of two particles or more
  std::size_t largest_cluster() const;   ///< particles in the largest
  std::size_t unknowns_covered() const;  ///< unknowns inside clusters
  std::size_t reused() const;            ///< blocks whose factorisation came from `previous`

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrf::bem
