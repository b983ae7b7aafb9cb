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
  /// Inexact Krylov (Bouras & Fraysse 2005; Simoncini & Szyld 2003): once the residual
  /// has fallen to r (relative), a new Krylov vector's product only adds a correction
  /// of size r, so it may be computed about 1/r times less accurately than the products
  /// that set the final residual. With `relax`, the k-th product of a cycle (k from 0)
  /// is given slack 1 / ((k + 1) max(r, tolerance)) (RelaxedMap): the 1/(k + 1) keeps
  /// the errors summed over a cycle near the unrelaxed ones (without it, 51 products
  /// on a hard dense system added up to a missed tolerance; tests/bem/test_gmres.cpp).
  /// Residuals b - A x are always exact (slack 1), and a cycle whose exact residual
  /// misses the tolerance ends relaxation for the rest of the solve.
  bool relax = false;
};

struct GmresResult {
  int iterations = 0;
  double residual = 0;  ///< relative, recomputed from b - A x at the end
  bool converged = false;
  std::vector<double> history;  ///< relative residual estimate after each iteration
  std::vector<double> slack;    ///< the slack each iteration's product was given
  int products = 0;             ///< operator applications, residuals included
};

using LinearMap = std::function<void(std::span<const double> x, std::span<double> y)>;
/// An operator that may be applied less accurately: `slack` >= 1 is the factor by which
/// this product's error may exceed the error allowed at convergence.
using RelaxedMap =
    std::function<void(std::span<const double> x, std::span<double> y, double slack)>;

/// Solves A x = b from the initial x given (zeros for a cold start). `precondition` may be
/// empty (identity); it is applied on the right, y = M^{-1} x.
/// A zero initial x costs no product.
GmresResult gmres(const RelaxedMap& A, const LinearMap& precondition, std::span<const double> b,
                  std::span<double> x, const GmresOptions& options);
GmresResult gmres(const LinearMap& A, const LinearMap& precondition, std::span<const double> b,
                  std::span<double> x, const GmresOptions& options);

/// Deterministic parallel dot product (fixed blocking, independent of thread count).
double dot(std::span<const double> a, std::span<const double> b);
double norm(std::span<const double> a);  ///< sqrt(dot(a, a))

/// An Arnoldi step's orthogonalisation, as GMRES takes it: w -= V[0..k] c with c = V[0..k]^T
/// w, twice ("twice is enough", Giraud, Langou & Rozloznik 2005), each c added to h[0..k];
/// returns the norm of w after. Deterministic whatever the thread count.
double orthogonalise(const std::vector<std::vector<double>>& V, int k, std::span<double> w,
                     std::span<double> h);

}  // namespace mrf::bem
