#include <cmath>
#include <mrfluid/dynamics/rkc.hpp>
#include <stdexcept>
#include <string>

namespace mrf::dynamics {

// Coefficients from Chebyshev polynomials T_j at w0 > 1 (Sommeijer, Shampine & Verwer
// 1997, section 2): b_j = T_j''(w0) / T_j'(w0)^2 (b_0 = b_1 = b_2), a_j = 1 - b_j T_j(w0),
// w1 = T_s'(w0) / T_s''(w0). The stability polynomial is a_s + b_s T_s(w0 + w1 z), which
// stays within [-1, 1] while w0 + w1 z >= -1.
RkcScheme rkc2(int s, double damping) {
  if (s < 2) throw std::invalid_argument("rkc2: " + std::to_string(s) + " stages (at least 2)");
  if (!(damping > 0))
    throw std::invalid_argument("rkc2: damping " + std::to_string(damping) + " (must be > 0)");
  const double w0 = 1 + damping / (double(s) * s);
  std::vector<double> T(s + 1), dT(s + 1), d2T(s + 1);
  T[0] = 1, T[1] = w0, dT[0] = 0, dT[1] = 1, d2T[0] = 0, d2T[1] = 0;
  for (int j = 2; j <= s; ++j) {
    T[j] = 2 * w0 * T[j - 1] - T[j - 2];
    dT[j] = 2 * w0 * dT[j - 1] - dT[j - 2] + 2 * T[j - 1];
    d2T[j] = 2 * w0 * d2T[j - 1] - d2T[j - 2] + 4 * dT[j - 1];
  }
  const double w1 = dT[s] / d2T[s];
  std::vector<double> b(s + 1), a(s + 1);
  for (int j = 2; j <= s; ++j) b[j] = d2T[j] / (dT[j] * dT[j]);
  b[0] = b[1] = b[2];
  for (int j = 0; j <= s; ++j) a[j] = 1 - b[j] * T[j];

  RkcScheme r{.s = s, .beta = (1 + w0) / w1, .stages = std::vector<RkcStage>(s)};
  r.stages[0].mu_tilde = b[1] * w1;
  r.stages[0].c = r.stages[0].mu_tilde;
  double c_jm2 = 0, c_jm1 = r.stages[0].c;
  for (int j = 2; j <= s; ++j) {
    RkcStage& st = r.stages[j - 1];
    st.mu = 2 * w0 * b[j] / b[j - 1];
    st.nu = -b[j] / b[j - 2];
    st.mu_tilde = 2 * w1 * b[j] / b[j - 1];
    st.gamma_tilde = -a[j - 1] * st.mu_tilde;
    st.c = st.mu * c_jm1 + st.nu * c_jm2 + st.mu_tilde + st.gamma_tilde;
    c_jm2 = c_jm1, c_jm1 = st.c;
  }
  return r;
}

int rkc2_stages(double h_rho, double damping) {
  // beta(s) ~ 0.65 (s^2 - 1) at the standard damping (Verwer et al. 2004: s = 1 + sqrt(1 +
  // 1.54 h rho)), less with more; the exact interval from the coefficients decides.
  int s = std::max(2, int(std::ceil(std::sqrt(1 + 1.54 * std::max(h_rho, 0.0)))));
  while (rkc2(s, damping).beta < h_rho) ++s;
  while (s > 2 && rkc2(s - 1, damping).beta >= h_rho) --s;
  return s;
}

}  // namespace mrf::dynamics
