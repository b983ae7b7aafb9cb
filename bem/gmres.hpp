#pragma once
// Restarted GMRES with right preconditioning (Saad & Schultz 1986), matrix-free: the
// operator and the preconditioner are callables on spans. Written here rather than
// taken from Eigen's unsupported module so that the matvec can be a task graph run and
// the residual history is ours to report.
#include <functional>
#include <span>
#include <vector>

namespace mrf::bem {

struct GmresOptions {
  double tolerance = 1e-10;  ///< on ||b - A x|| / ||b||
  int max_iterations = 1000;
  int restart = 200;
};

struct GmresResult {
  int iterations = 0;
  double residual = 0;  ///< relative, recomputed from b - A x at the end
  bool converged = false;
  std::vector<double> history;  ///< relative residual estimate after each iteration
};

using LinearMap = std::function<void(std::span<const double> x, std::span<double> y)>;

/// Solves A x = b from the initial x given (zeros for a cold start). `precondition` may be
/// empty (identity); it is applied on the right, y = M^{-1} x.
GmresResult gmres(const LinearMap& A, const LinearMap& precondition, std::span<const double> b,
                  std::span<double> x, const GmresOptions& options);

/// Deterministic parallel dot product (fixed blocking, independent of thread count).
double dot(std::span<const double> a, std::span<const double> b);

}  // namespace mrf::bem
