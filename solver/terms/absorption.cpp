#include "solver/terms/absorption.hpp"

namespace ordinate {

std::string Absorption::reason() const {
  return directional() ? "sigma_a > 0 and direction-dependent: extinction per ordinate"
                       : "sigma_a > 0 in some cell";
}

TermNeeds Absorption::needs() const {
  TermNeeds n;
  n.removal_per_ordinate = n.stores_flux = directional();
  return n;
}

void Absorption::add_removal(const PhaseShape& shape, bool per_ordinate,
                             std::vector<double>& sigma_t) const {
  add_coefficient(shape, per_ordinate, m_.sigma_a, m_.sigma_a_angular, sigma_t);
}

std::optional<double> Absorption::absorbed(const std::vector<double>& psi,
                                           const quadrature::ProductQuadrature& quadrature,
                                           double volume) const {
  if (!directional()) return std::nullopt;
  const std::size_t nc = m_.cells;
  double total = 0.0;
  for (std::size_t i = 0; i < psi.size(); ++i)
    total += quadrature[(i / nc) % quadrature.size()].weight * m_.sigma_a_angular[i] * psi[i];
  return total * volume;
}

}  // namespace ordinate
