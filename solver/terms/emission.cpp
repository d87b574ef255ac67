#include "solver/terms/emission.hpp"

namespace ordinate {

std::string Emission::reason() const {
  return m_.angular_source.empty() ? "source != 0 in some cell (isotropic)"
                                   : "source != 0 in some cell, direction-dependent";
}

void Emission::add_inflow(const PhaseShape&, std::vector<double>& inflow) const {
  if (!has_inflow()) return;
  for (std::size_t i = 0; i < inflow.size(); ++i) inflow[i] += m_.angular_source[i];
}

void Emission::add_moment_source(const PhaseShape& shape, int source_terms, double isotropic_scale,
                                 std::vector<double>& source) const {
  const std::size_t S = static_cast<std::size_t>(source_terms);
  for (std::size_t gc = 0; gc < shape.bins * shape.cells; ++gc)
    source[gc * S] += isotropic_scale * m_.source[gc];
}

}  // namespace ordinate
