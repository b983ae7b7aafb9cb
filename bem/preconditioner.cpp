#include <oneapi/tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <mrfluid/bem/disjoint_sets.hpp>
#include <mrfluid/bem/preconditioner.hpp>
#include <numbers>

namespace mrf::bem {

struct ClusterPreconditioner::Impl {
  struct Block {
    std::vector<std::size_t> members;   // particles, ascending
    std::vector<std::size_t> offset;    // first block row of each member
    std::vector<std::size_t> unknowns;  // rows / columns of the operator, ascending
    std::vector<double> x, y;           // member centres when factored
    std::shared_ptr<const Eigen::PartialPivLU<Eigen::MatrixXd>> lu;
  };
  std::vector<Block> blocks;
  std::size_t largest = 0, covered = 0, reused = 0;
};

namespace {

// Clusters of particles that never grow past `cap` particles or `cap_unknowns` unknowns.
struct Clusters {
  DisjointSets sets;
  std::vector<std::size_t> unknowns;  // per representative
  explicit Clusters(std::vector<std::size_t> weights)
      : sets(weights.size()), unknowns(std::move(weights)) {}
  void join(std::size_t a, std::size_t b, std::size_t cap, std::size_t cap_unknowns) {
    a = sets.find(a), b = sets.find(b);
    if (a == b || sets.size_of(a) + sets.size_of(b) > cap ||
        unknowns[a] + unknowns[b] > cap_unknowns)
      return;
    const std::size_t n = unknowns[a] + unknowns[b];
    unknowns[sets.join(a, b)] = n;
  }
};

// The factorisation of `old` serves `b` if they couple the same particles through the
// same nodes and the cluster kept its shape to within `shift` radii.
bool same_shape(const ClusterPreconditioner::Impl::Block& b,
                const ClusterPreconditioner::Impl::Block& old, double shift) {
  if (b.members != old.members || b.offset != old.offset ||
      b.unknowns.size() != old.unknowns.size())
    return false;
  for (std::size_t m = 1; m < b.members.size(); ++m) {
    const double dx = (b.x[m] - b.x[0]) - (old.x[m] - old.x[0]);
    const double dy = (b.y[m] - b.y[0]) - (old.y[m] - old.y[0]);
    if (std::hypot(dx, dy) > shift) return false;
  }
  return true;
}

}  // namespace

ClusterPreconditioner::ClusterPreconditioner(const Problem& problem, const BoundaryMesh& mesh,
                                             const NearMatrix& A, ClusterOptions options,
                                             const ClusterPreconditioner* previous)
    : impl_(std::make_unique<Impl>()) {
  const std::size_t M = problem.particles.size();
  auto pairs = close_pairs(problem, options.gap);
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const ClosePair& a, const ClosePair& b) { return a.gap < b.gap; });
  std::vector<std::size_t> nodes(M);
  for (std::size_t k = 0; k < M; ++k)
    nodes[k] = mesh.particle_begin[k + 1] - mesh.particle_begin[k];
  Clusters sets(std::move(nodes));
  for (const auto& p : pairs)
    sets.join(p.k, p.l, std::size_t(std::max(1, options.max_particles)), options.max_unknowns);
  std::vector<std::vector<std::size_t>> members(M);
  for (std::size_t k = 0; k < M; ++k) members[sets.sets.find(k)].push_back(k);
  for (auto& m : members) {
    if (m.size() < 2) continue;
    Impl::Block b;
    b.members = m;
    for (auto k : m) {
      b.x.push_back(problem.particles[k].x), b.y.push_back(problem.particles[k].y);
      b.offset.push_back(b.unknowns.size());
      for (auto t = mesh.particle_begin[k]; t < mesh.particle_begin[k + 1]; ++t)
        b.unknowns.push_back(t);
    }
    impl_->largest = std::max(impl_->largest, m.size());
    impl_->covered += b.unknowns.size();
    impl_->blocks.push_back(std::move(b));
  }
  // Each block: the matvec's own arithmetic restricted to the cluster (SPEC §2.2 rows
  // eta - 2 lambda n . grad phi): point sums of the FMM plus the sparse corrections,
  // between different particles only. A particle's coupling to itself is K' = mean/2,
  // which gives its mean mode the eigenvalue 1 - lambda (1e-3 at mu_r = 2000); inverting
  // that would blow residual-sized means up a thousandfold, and a mean is a net charge
  // the applied field pulls on. Left out, the mean mode keeps eigenvalue ~1 here.
  // Blocks of `previous` by their first member, which identifies a cluster.
  std::vector<const Impl::Block*> old_of(previous ? M : 0, nullptr);
  if (previous)
    for (const auto& b : previous->impl_->blocks)
      if (b.members.front() < M) old_of[b.members.front()] = &b;
  for (auto& b : impl_->blocks)
    if (const Impl::Block* old = previous ? old_of[b.members.front()] : nullptr;
        old && same_shape(b, *old, options.reuse_shift))
      b.lu = old->lu, ++impl_->reused;
  constexpr double inv_2pi = 0.5 / std::numbers::pi;
  tbb::parallel_for(std::size_t{0}, impl_->blocks.size(), [&](std::size_t bi) {
    auto& b = impl_->blocks[bi];
    if (b.lu) return;
    const std::size_t n = b.unknowns.size();
    // Block column of operator column c, or n if c lies outside the cluster.
    auto local = [&](std::size_t c) {
      const int k = mesh.owner[c];
      for (std::size_t m = 0; k >= 0 && m < b.members.size(); ++m)
        if (b.members[m] == std::size_t(k))
          return b.offset[m] + (c - mesh.particle_begin[std::size_t(k)]);
      return n;
    };
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t t = b.unknowns[i];
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t s = b.unknowns[j];
        if (mesh.owner[s] == mesh.owner[t]) continue;
        K(i, j) = inv_2pi * mesh.ds[s] * (mesh.nu[t] / (mesh.z[t] - mesh.z[s])).real();
      }
      for (std::uint32_t e = A.row[t]; e < A.row[t + 1]; ++e)
        for (std::uint32_t c = 0; c < A.col_count[e]; ++c)
          if (const std::size_t j = local(A.col_begin[e] + c);
              j < n && mesh.owner[A.col_begin[e] + c] != mesh.owner[t])
            K(i, j) += A.values[A.value_offset[e] + c];
      K.row(i) *= -2 * mesh.contrast[t];
      K(i, i) += 1;
    }
    b.lu = std::make_shared<const Eigen::PartialPivLU<Eigen::MatrixXd>>(K);
  });
}

ClusterPreconditioner::~ClusterPreconditioner() = default;
ClusterPreconditioner::ClusterPreconditioner(ClusterPreconditioner&&) noexcept = default;
ClusterPreconditioner& ClusterPreconditioner::operator=(ClusterPreconditioner&&) noexcept = default;

void ClusterPreconditioner::apply(std::span<const double> in, std::span<double> out) const {
  std::copy(in.begin(), in.end(), out.begin());
  tbb::parallel_for(std::size_t{0}, impl_->blocks.size(), [&](std::size_t bi) {
    const auto& b = impl_->blocks[bi];
    Eigen::VectorXd x(b.unknowns.size());
    for (std::size_t i = 0; i < b.unknowns.size(); ++i) x[i] = in[b.unknowns[i]];
    const Eigen::VectorXd y = b.lu->solve(x);
    for (std::size_t i = 0; i < b.unknowns.size(); ++i) out[b.unknowns[i]] = y[i];
  });
}

std::size_t ClusterPreconditioner::clusters() const {
  return impl_->blocks.size();
}
std::size_t ClusterPreconditioner::largest_cluster() const {
  return impl_->largest;
}
std::size_t ClusterPreconditioner::unknowns_covered() const {
  return impl_->covered;
}
std::size_t ClusterPreconditioner::reused() const {
  return impl_->reused;
}

}  // namespace mrf::bem
