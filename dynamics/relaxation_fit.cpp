#include "relaxation_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/NonLinearOptimization>
#include <vector>

namespace mrf::dynamics {

namespace {

constexpr int kParameters = 3;  // A, theta (t1 or n), C
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Each model of SPEC §5 is y = A g(x; theta) + C: linear in A and C, so for a fixed theta
// they follow from a linear least-squares problem, and only theta needs a search.
struct Model {
  double (*g)(double x, double theta);
  double (*dg)(double x, double theta);  // dg/dtheta
  bool positive_theta;                   // theta = t1 > 0: LM works on log theta
};

const Model saturation{[](double t, double t1) { return -std::expm1(-t / t1); },
                       [](double t, double t1) { return -std::exp(-t / t1) * t / (t1 * t1); },
                       true};
const Model decay{[](double t, double t1) { return std::exp(-t / t1); },
                  [](double t, double t1) { return std::exp(-t / t1) * t / (t1 * t1); }, true};
const Model power_law{[](double phi, double n) { return std::pow(phi, -n); },
                      [](double phi, double n) { return -std::pow(phi, -n) * std::log(phi); },
                      false};

// The data in units of their scales, so that the solver's tolerances and the conditioning
// of JᵀJ do not depend on whether t is in s or tau and E in J/m or R²/tau².
struct Data {
  std::vector<double> x, y;
  std::vector<double> weight;  // 1/sigma of each point in units of y_scale; 1 unweighted
  double x_scale = 1, y_scale = 1;
};

Data scaled(std::span<const double> x, std::span<const double> y, bool scale_x, const char* what) {
  if (x.size() != y.size())
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(x.size()) +
                                " abscissae but " + std::to_string(y.size()) + " values");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument(std::string(what) + ": point " + std::to_string(i) +
                                  " is not finite");
  std::vector<double> distinct(x.begin(), x.end());
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (distinct.size() < kParameters)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(distinct.size()) +
                                " distinct abscissae (of " + std::to_string(x.size()) +
                                " points); 3 parameters need at least 3");
  Data d;
  auto largest = [](std::span<const double> v) {
    double m = 0;
    for (double e : v) m = std::max(m, std::abs(e));
    return m > 0 ? m : 1.0;
  };
  if (scale_x) d.x_scale = largest(x);
  d.y_scale = largest(y);
  for (std::size_t i = 0; i < x.size(); ++i) {
    d.x.push_back(x[i] / d.x_scale);
    d.y.push_back(y[i] / d.y_scale);
    d.weight.push_back(1);
  }
  return d;
}

struct Linear {
  double A = 0, C = 0, rss = kInf;
};

// A and C minimising sum (A g_i + C − y_i)² for a fixed theta.
Linear solve_linear(const Model& m, const Data& d, double theta) {
  const std::size_t n = d.x.size();
  std::vector<double> g(n);
  double g_mean = 0, y_mean = 0;
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = m.g(d.x[i], theta);
    g_mean += g[i] / double(n);
    y_mean += d.y[i] / double(n);
  }
  double sgg = 0, sgy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sgg += (g[i] - g_mean) * (g[i] - g_mean);
    sgy += (g[i] - g_mean) * (d.y[i] - y_mean);
  }
  Linear l;
  l.A = sgg > 0 ? sgy / sgg : 0;
  l.C = y_mean - l.A * g_mean;
  double rss = 0;
  for (std::size_t i = 0; i < n; ++i) rss += std::pow(l.A * g[i] + l.C - d.y[i], 2);
  if (std::isfinite(rss)) l.rss = rss;
  return l;
}

// Slope of the least-squares line through (u, v).
double slope(const std::vector<double>& u, const std::vector<double>& v) {
  double um = 0, vm = 0;
  for (std::size_t i = 0; i < u.size(); ++i)
    um += u[i] / double(u.size()), vm += v[i] / double(u.size());
  double suu = 0, suv = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    suu += (u[i] - um) * (u[i] - um);
    suv += (u[i] - um) * (v[i] - vm);
  }
  return suu > 0 ? suv / suu : kNaN;
}

// A log-linear guess of t1 from the data's ends: with y_first and y_last standing for the
// values at t = 0 and t → ∞, u = (y − y_last)/(y_first − y_last) ≈ exp(−t/t1) for both
// relaxations, so ln u is a line of slope −1/t1 where u is well inside (0, 1).
double relaxation_guess(const Data& d) {
  const auto first = std::min_element(d.x.begin(), d.x.end()) - d.x.begin();
  const auto last = std::max_element(d.x.begin(), d.x.end()) - d.x.begin();
  const double span = d.y[first] - d.y[last];
  std::vector<double> t, log_u;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const double u = span != 0 ? (d.y[i] - d.y[last]) / span : 0;
    if (u > 0.05 && u < 0.95) t.push_back(d.x[i]), log_u.push_back(std::log(u));
  }
  const double s = t.size() >= 2 ? slope(t, log_u) : kNaN;
  return s < 0 ? -1 / s : kNaN;
}

// ln t1 = ln A − n ln phi where C is small: the guess of n.
double power_law_guess(const Data& d) {
  std::vector<double> log_phi, log_t1;
  for (std::size_t i = 0; i < d.x.size(); ++i)
    if (d.y[i] > 0) log_phi.push_back(std::log(d.x[i])), log_t1.push_back(std::log(d.y[i]));
  return log_phi.size() >= 2 ? -slope(log_phi, log_t1) : kNaN;
}

// The starting theta: the best of a scan (log-spaced t1 over five decades around the
// data's time span; n over [−2, 6]) and the log-linear guess, each with its optimal A, C.
double starting_theta(const Model& m, const Data& d) {
  std::vector<double> candidates;
  if (m.positive_theta) {
    for (int k = 0; k <= 50; ++k) candidates.push_back(std::pow(10.0, -3 + 0.1 * k));
    candidates.push_back(relaxation_guess(d));
  } else {
    for (int k = 0; k <= 64; ++k) candidates.push_back(-2 + 0.125 * k);
    candidates.push_back(power_law_guess(d));
  }
  double best = candidates.front(), best_rss = kInf;
  for (double theta : candidates) {
    if (!std::isfinite(theta) || (m.positive_theta && theta <= 0)) continue;
    const double rss = solve_linear(m, d, theta).rss;
    if (rss < best_rss) best = theta, best_rss = rss;
  }
  return best;
}

// d(A g + C)/d(A, q, C) at each point, where theta = theta(q) and chain = d theta / d q.
void jacobian(const Model& m, const Data& d, double A, double theta, double chain,
              Eigen::MatrixXd& J) {
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const auto row = Eigen::Index(i);
    J(row, 0) = d.weight[i] * m.g(d.x[i], theta);
    J(row, 1) = d.weight[i] * A * m.dg(d.x[i], theta) * chain;
    J(row, 2) = d.weight[i];
  }
}

// The residuals A g(x; theta) + C − y and their Jacobian for Eigen's LM, in the solver's
// parameters p = (A, ln theta or theta, C).
struct Residuals {
  const Model& m;
  const Data& d;

  double theta(const Eigen::VectorXd& p) const { return m.positive_theta ? std::exp(p[1]) : p[1]; }
  int inputs() const { return kParameters; }
  int values() const { return int(d.x.size()); }

  int operator()(const Eigen::VectorXd& p, Eigen::VectorXd& r) const {
    const double th = theta(p);
    for (std::size_t i = 0; i < d.x.size(); ++i)
      r[Eigen::Index(i)] = d.weight[i] * (p[0] * m.g(d.x[i], th) + p[2] - d.y[i]);
    return 0;
  }
  int df(const Eigen::VectorXd& p, Eigen::MatrixXd& J) const {
    const double th = theta(p);
    jacobian(m, d, p[0], th, m.positive_theta ? th : 1.0, J);  // d theta / d ln theta = theta
    return 0;
  }
};

const char* status_text(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall:
      return "converged: relative reduction of the RSS below ftol";
    case RelativeErrorTooSmall:
      return "converged: relative change of the parameters below xtol";
    case RelativeErrorAndReductionTooSmall:
      return "converged: RSS and parameters both settled";
    case CosinusTooSmall:
      return "converged: residuals orthogonal to the Jacobian";
    case TooManyFunctionEvaluation:
      return "not converged: too many evaluations";
    case FtolTooSmall:
      return "converged to machine precision (no further reduction of the RSS)";
    case XtolTooSmall:
      return "converged to machine precision (no further change of the parameters)";
    case GtolTooSmall:
      return "converged to machine precision (residuals orthogonal to the Jacobian)";
    default:
      return "not converged: improper input to the solver";
  }
}

bool converged(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  return s == RelativeReductionTooSmall || s == RelativeErrorTooSmall ||
         s == RelativeErrorAndReductionTooSmall || s == CosinusTooSmall || s == FtolTooSmall ||
         s == XtolTooSmall || s == GtolTooSmall;
}

struct Solution {
  std::array<FitParameter, kParameters> p;
  FitStatistics stats;
};

// `sigma`: the standard error of each y, or empty for an unweighted fit.
Solution fit(const Model& m, std::span<const double> x, std::span<const double> y,
             std::span<const double> sigma, const char* what) {
  Data d = scaled(x, y, m.positive_theta, what);
  if (!sigma.empty()) {
    if (sigma.size() != y.size())
      throw std::invalid_argument(std::string(what) + ": " + std::to_string(sigma.size()) +
                                  " standard errors for " + std::to_string(y.size()) + " values");
    for (std::size_t i = 0; i < sigma.size(); ++i) {
      if (!(sigma[i] > 0) || !std::isfinite(sigma[i]))
        throw std::invalid_argument(std::string(what) + ": standard error " + std::to_string(i) +
                                    " = " + std::to_string(sigma[i]) + " is not a number > 0");
      d.weight[i] = d.y_scale / sigma[i];
    }
  }
  const double theta0 = starting_theta(m, d);
  const Linear start = solve_linear(m, d, theta0);
  Eigen::VectorXd p(kParameters);
  p << start.A, m.positive_theta ? std::log(theta0) : theta0, start.C;

  Residuals residuals{m, d};
  Eigen::LevenbergMarquardt<Residuals> lm(residuals);
  lm.parameters.maxfev = 2000;
  lm.parameters.ftol = 1e-14;
  lm.parameters.xtol = 1e-12;
  const auto status = lm.minimize(p);

  Solution s;
  s.stats.points = x.size();
  s.stats.evaluations = int(lm.nfev);
  s.stats.status = status_text(status);
  s.stats.converged = converged(status) && p.allFinite();

  // The covariance s² (JᵀJ)⁻¹ in the model's own parameters (A, theta, C), from the
  // Jacobian at the optimum; from the SVD J = U Σ Vᵀ, (JᵀJ)⁻¹ = V Σ⁻² Vᵀ.
  const double theta = residuals.theta(p);
  Eigen::VectorXd r(d.x.size());
  residuals(p, r);
  Eigen::MatrixXd J(d.x.size(), kParameters);
  jacobian(m, d, p[0], theta, 1.0, J);
  const double rss = r.squaredNorm();
  const std::size_t dof = d.x.size() - kParameters;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const auto& singular_values = svd.singularValues();
  const bool singular =
      !J.allFinite() || !(singular_values[kParameters - 1] > 1e-12 * singular_values[0]);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Constant(singular ? kInf : kNaN);
  if (!singular && dof > 0)
    cov = svd.matrixV() * singular_values.cwiseInverse().cwiseAbs2().asDiagonal() *
          svd.matrixV().transpose() * (rss / double(dof));
  if (singular) {
    s.stats.converged = false;
    s.stats.status = "not determined: the data fix fewer than 3 parameters (singular Jacobian)";
  }

  // Back from the scaled data: A and C scale with y, t1 with t (n is a pure number).
  const std::array<double, kParameters> unit = {d.y_scale, m.positive_theta ? d.x_scale : 1.0,
                                                d.y_scale};
  const std::array<double, kParameters> value = {p[0], theta, p[2]};
  for (int i = 0; i < kParameters; ++i) {
    s.p[i] = {value[i] * unit[i], std::sqrt(cov(i, i)) * unit[i]};
    for (int j = 0; j < kParameters; ++j) s.stats.covariance[i][j] = cov(i, j) * unit[i] * unit[j];
  }
  // Weighted, the sum is chi² (a pure number); unweighted, in y's unit squared.
  s.stats.rss = sigma.empty() ? rss * d.y_scale * d.y_scale : rss;
  return s;
}

RelaxationFit relaxation(const Solution& s) {
  return {s.p[0], s.p[1], s.p[2], s.stats};
}

}  // namespace

RelaxationFit fit_saturation(std::span<const double> t, std::span<const double> y) {
  return relaxation(fit(saturation, t, y, {}, "fit of A (1 - exp(-t/t1)) + C"));
}

RelaxationFit fit_decay(std::span<const double> t, std::span<const double> y) {
  return relaxation(fit(decay, t, y, {}, "fit of A exp(-t/t1) + C"));
}

PowerLawFit fit_power_law(std::span<const double> phi, std::span<const double> t1,
                          std::span<const double> t1_std_error) {
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!(phi[i] > 0))
      throw std::invalid_argument("fit of A phi^-n + C: area fraction " + std::to_string(i) +
                                  " = " + std::to_string(phi[i]) + " is not > 0");
  const Solution s = fit(power_law, phi, t1, t1_std_error, "fit of A phi^-n + C");
  return {s.p[0], s.p[1], s.p[2], s.stats};
}

PowerLawFit fit_power_law_without_offset(std::span<const double> phi, std::span<const double> t1,
                                         std::span<const double> t1_std_error) {
  const char* what = "fit of A phi^-n";
  if (phi.size() != t1.size())
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(phi.size()) +
                                " area fractions but " + std::to_string(t1.size()) + " values");
  if (!t1_std_error.empty() && t1_std_error.size() != t1.size())
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(t1_std_error.size()) +
                                " standard errors for " + std::to_string(t1.size()) + " values");
  const std::size_t m = phi.size();
  Eigen::MatrixXd X(m, 2);
  Eigen::VectorXd y(m);
  std::vector<double> distinct;
  for (std::size_t i = 0; i < m; ++i) {
    if (!(phi[i] > 0) || !std::isfinite(phi[i]))
      throw std::invalid_argument(std::string(what) + ": area fraction " + std::to_string(i) +
                                  " = " + std::to_string(phi[i]) + " is not a number > 0");
    if (!(t1[i] > 0) || !std::isfinite(t1[i]))
      throw std::invalid_argument(std::string(what) + ": t1 " + std::to_string(i) + " = " +
                                  std::to_string(t1[i]) + " is not a number > 0");
    double w = 1;
    if (!t1_std_error.empty()) {
      if (!(t1_std_error[i] > 0) || !std::isfinite(t1_std_error[i]))
        throw std::invalid_argument(std::string(what) + ": standard error " + std::to_string(i) +
                                    " = " + std::to_string(t1_std_error[i]) +
                                    " is not a number > 0");
      w = t1[i] / t1_std_error[i];  // sigma of log t1 = sigma / t1
    }
    const auto row = Eigen::Index(i);
    X(row, 0) = w, X(row, 1) = -w * std::log(phi[i]);  // (log A, n)
    y[row] = w * std::log(t1[i]);
    distinct.push_back(phi[i]);
  }
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (distinct.size() < 2)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(distinct.size()) +
                                " distinct area fractions (of " + std::to_string(m) +
                                " points); 2 parameters need at least 2");
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  const Eigen::Vector2d p = qr.solve(y);
  const double rss = (X * p - y).squaredNorm();
  const Eigen::Matrix2d inverse = (X.transpose() * X).inverse();
  const Eigen::Matrix2d cov =
      m > 2 ? Eigen::Matrix2d(inverse * (rss / double(m - 2))) : Eigen::Matrix2d::Constant(kNaN);
  // From (log A, n) to (A, n): d A = A d log A.
  const double A = std::exp(p[0]);
  const std::array<double, 2> unit = {A, 1.0};
  PowerLawFit f;
  f.A = {A, A * std::sqrt(cov(0, 0))};
  f.n = {p[1], std::sqrt(cov(1, 1))};
  f.C = {0, 0};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) f.stats.covariance[i][j] = cov(i, j) * unit[i] * unit[j];
  f.stats.points = m;
  f.stats.rss = rss;
  f.stats.evaluations = 1;
  f.stats.converged = true;
  f.stats.status = "linear least squares in log-log";
  return f;
}

}  // namespace mrf::dynamics
