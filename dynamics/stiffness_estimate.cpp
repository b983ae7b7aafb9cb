#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <mrfluid/bem/gmres.hpp>
#include <mrfluid/dynamics/stiffness_estimate.hpp>

namespace mrf::dynamics {
namespace {

using bem::norm;

// The stable Ritz pair of the leading j x j block of the Hessenberg matrix: |theta| of
// the largest magnitude with Re theta < 0, its eigenvector's last component's modulus
// (for the residual) and the eigenvector itself; and the largest real part.
struct RitzPair {
  double stable = 0, most_positive = 0, last = 0;
  Eigen::VectorXcd y;
};

RitzPair stable_ritz(const Eigen::MatrixXd& H, int j) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(H.topLeftCorner(j, j), true);
  RitzPair r;
  const auto& theta = es.eigenvalues();
  int best = -1;
  for (int i = 0; i < j; ++i) {
    r.most_positive = std::max(r.most_positive, theta[i].real());
    if (theta[i].real() < 0 && std::abs(theta[i]) > r.stable)
      r.stable = std::abs(theta[i]), best = i;
  }
  if (best >= 0) {
    r.y = es.eigenvectors().col(best);
    r.y /= r.y.norm();
    r.last = std::abs(r.y[j - 1]);
  }
  return r;
}

}  // namespace

StiffnessEstimate arnoldi_stiffness(const JacobianProduct& product, std::span<const double> start,
                                    int max_products, double tolerance) {
  const std::size_t n = start.size();
  StiffnessEstimate out;
  std::vector<std::vector<double>> V;
  V.emplace_back(start.begin(), start.end());
  double s = norm(V[0]);
  if (!(s > 0)) {  // no direction given: a fixed one, so that runs repeat
    for (std::size_t i = 0; i < n; ++i) V[0][i] = 1.0 + double(i % 3) - double(i % 2);
    s = norm(V[0]);
  }
  if (!(s > 0)) return out;
  for (double& x : V[0]) x /= s;

  const int m = std::max(1, max_products);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m + 1, m);
  RitzPair ritz, previous;
  int j = 0;  // columns of H filled
  std::vector<double> w(n);
  while (j < m) {
    if (!product(V[j], w)) break;
    ++out.products;
    // GMRES's Gram-Schmidt, twice: the basis stays orthogonal to round-off whatever the
    // products' noise.
    std::vector<double> column(j + 1, 0.0);
    const double beta = bem::orthogonalise(V, j, w, column);
    for (int i = 0; i <= j; ++i) H(i, j) = column[i];
    H(j + 1, j) = beta;
    ++j;
    previous = std::move(ritz);
    ritz = stable_ritz(H, j);
    const bool invariant = !(beta > 1e-12 * std::max(1.0, std::abs(H(j - 1, j - 1))));
    const bool settled = j >= 2 &&
                         std::abs(ritz.stable - previous.stable) <= tolerance * ritz.stable &&
                         beta * ritz.last <= tolerance * ritz.stable;
    if (invariant || settled || j == m) break;
    V.emplace_back(n);
    for (std::size_t k = 0; k < n; ++k) V[j][k] = w[k] / beta;
  }
  if (j == 0) return out;
  out.stable = ritz.stable;
  out.most_positive = ritz.most_positive;
  if (ritz.y.size() == j) {
    out.mode.assign(n, 0.0);
    for (int i = 0; i < j; ++i)
      for (std::size_t k = 0; k < n; ++k) out.mode[k] += ritz.y[i].real() * V[i][k];
    const double mn = norm(out.mode);
    if (mn > 0)
      for (double& x : out.mode) x /= mn;
    else
      out.mode.clear();
  }
  return out;
}

}  // namespace mrf::dynamics
