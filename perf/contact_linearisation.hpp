#pragma once
// The contacts' part of the projected dynamics' Jacobian, for the probes that linearise it
// (jacobian_probe, w_step_probe). Rows are separation rates: a pair k, l with the unit
// normal n from k to l gives n . (d_l - d_k), a particle and a wall -n_wall . d_k, so a
// contact holds while its row is >= its allowed approach (dynamics/contact_projection.hpp).
#include <Eigen/Dense>
#include <cmath>
#include <mrfluid/dynamics/forces.hpp>

namespace mrf::perf {

/// C^T (2M x rows): one column per contact, the pairs first, then the walls (left, right,
/// bottom, top: outward normals -x, +x, -y, +y).
inline Eigen::MatrixXd contact_normals(const bem::Problem& p, const dynamics::Contacts& contacts) {
  const Eigen::Index n = Eigen::Index(2 * p.particles.size());
  const std::size_t rows = contacts.pairs.size() + contacts.walls.size();
  Eigen::MatrixXd Ct = Eigen::MatrixXd::Zero(n, Eigen::Index(std::max<std::size_t>(rows, 1)));
  Eigen::Index r = 0;
  for (const auto& [k, l] : contacts.pairs) {
    const double dx = p.particles[l].x - p.particles[k].x, dy = p.particles[l].y - p.particles[k].y;
    const double d = std::hypot(dx, dy);
    Ct(Eigen::Index(2 * k), r) = -dx / d, Ct(Eigen::Index(2 * k + 1), r) = -dy / d;
    Ct(Eigen::Index(2 * l), r) = dx / d, Ct(Eigen::Index(2 * l + 1), r) = dy / d;
    ++r;
  }
  for (const auto& [k, w] : contacts.walls) {
    Ct(Eigen::Index(2 * k + (w < 2 ? 0 : 1)), r) = (w % 2 == 0) ? -1.0 : 1.0;
    ++r;
  }
  return Ct;
}

/// Adds to J the turning of the pairs' contact forces with their bonds: a pair's lambda n
/// on l and -lambda n on k, with dn = (I - n n^T)(d_l - d_k) / |x_l - x_k|. lambda holds
/// one multiplier per pair (contacts.pairs' order; entries past them, the walls', are not
/// read: a wall's normal does not turn). Without this term a central attraction would look
/// like a tangential stiffness F / d that rolling does not feel.
inline void add_contact_turning(const bem::Problem& p, const dynamics::Contacts& contacts,
                                const Eigen::VectorXd& lambda, Eigen::MatrixXd& J) {
  for (std::size_t r = 0; r < contacts.pairs.size(); ++r) {
    const auto [k, l] = contacts.pairs[r];
    const double dx = p.particles[l].x - p.particles[k].x, dy = p.particles[l].y - p.particles[k].y;
    const double d = std::hypot(dx, dy), nx = dx / d, ny = dy / d;
    const double P[2][2] = {{1 - nx * nx, -nx * ny}, {-nx * ny, 1 - ny * ny}};
    const double c = lambda[Eigen::Index(r)] / d;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        J(Eigen::Index(2 * l + a), Eigen::Index(2 * l + b)) += c * P[a][b];
        J(Eigen::Index(2 * l + a), Eigen::Index(2 * k + b)) -= c * P[a][b];
        J(Eigen::Index(2 * k + a), Eigen::Index(2 * k + b)) += c * P[a][b];
        J(Eigen::Index(2 * k + a), Eigen::Index(2 * l + b)) -= c * P[a][b];
      }
  }
}

}  // namespace mrf::perf
