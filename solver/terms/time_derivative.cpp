#include "solver/terms/time_derivative.hpp"

namespace ordinate {

void TimeDerivative::add_removal(const PhaseShape& shape, bool per_ordinate,
                                 std::vector<double>& sigma_t) const {
  add_coefficient(shape, per_ordinate, step_.removal, {}, sigma_t);
}

void TimeDerivative::add_inflow(const PhaseShape&, std::vector<double>& inflow) const {
  for (std::size_t i = 0; i < inflow.size(); ++i) inflow[i] += step_.source[i];
}

}  // namespace ordinate
