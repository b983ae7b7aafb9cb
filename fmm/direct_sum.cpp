#include <oneapi/tbb/parallel_for.h>

#include <mrfluid/fmm/p2p.hpp>

namespace mrf::fmm {

// The reference evaluator: every formula of p2p.hpp written literally with
// std::complex, so that the fast kernels have an independent twin to be tested against.
void direct_sum(PointsView sources, StrengthsView strengths, PointsView targets,
                std::span<double> potential, std::span<complex> gradient) {
  const bool charges = !strengths.charge.empty(), dipoles = !strengths.dipole.empty();
  tbb::parallel_for(std::size_t{0}, targets.size(), [&](std::size_t i) {
    const complex z(targets.x[i], targets.y[i]);
    complex F = 0, dF = 0;
    for (std::size_t j = 0; j < sources.size(); ++j) {
      const complex dz = z - complex(sources.x[j], sources.y[j]);
      if (dz == complex(0, 0)) continue;  // coincident: no contribution
      const complex inv = 1.0 / dz;
      if (charges) {
        F += strengths.charge[j] * std::log(dz);
        dF += strengths.charge[j] * inv;
      }
      if (dipoles) {
        F += strengths.dipole[j] * inv;
        dF -= strengths.dipole[j] * inv * inv;
      }
    }
    if (!potential.empty()) potential[i] = F.real();
    if (!gradient.empty()) gradient[i] = std::conj(dF);
  });
}

}  // namespace mrf::fmm
