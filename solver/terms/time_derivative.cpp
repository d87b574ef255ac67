#include "solver/terms/time_derivative.hpp"

namespace ordinate {

void TimeDerivative::add_removal(const PhaseShape& shape, bool per_ordinate,
                                 std::vector<double>& sigma_t) const {
  const std::size_t nc = shape.cells, nd = shape.ordinates;
  for (std::size_t i = 0; i < sigma_t.size(); ++i)
    sigma_t[i] += step_.removal[per_ordinate ? (i / (nd * nc)) * nc + i % nc : i];
}

void TimeDerivative::add_inflow(const PhaseShape&, std::vector<double>& inflow) const {
  for (std::size_t i = 0; i < inflow.size(); ++i) inflow[i] += step_.source[i];
}

}  // namespace ordinate
