#pragma once
// Block-Jacobi preconditioner over clusters of near-touching particles. What slows
// GMRES at high contrast (lambda -> 1) is the strong, local coupling of particles a few
// per cent of a radius apart (SPEC §2.2); each cluster's block of the discrete operator
// (point sums plus the exact near-field corrections, i.e. exactly what the matvec
// applies) is factored once per geometry and inverted at every iteration.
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
};

class ClusterPreconditioner {
 public:
  ClusterPreconditioner(const Problem& problem, const BoundaryMesh& mesh,
                        const NearMatrix& near_matrix, ClusterOptions options = {});
  ~ClusterPreconditioner();
  ClusterPreconditioner(ClusterPreconditioner&&) noexcept;
  ClusterPreconditioner& operator=(ClusterPreconditioner&&) noexcept;

  /// out = M^{-1} in: cluster blocks inverted, every other unknown passed through.
  void apply(std::span<const double> in, std::span<double> out) const;

  std::size_t clusters() const;          ///< clusters of two particles or more
  std::size_t largest_cluster() const;   ///< particles in the largest
  std::size_t unknowns_covered() const;  ///< unknowns inside clusters

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrf::bem
