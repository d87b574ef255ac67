#include "solver/core/balance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ordinate {

double Balance::total_inflow() const {
  double s = 0.0;
  for (double v : inflow) s += v;
  return s;
}
double Balance::total_outflow() const {
  double s = 0.0;
  for (double v : outflow) s += v;
  return s;
}
double Balance::total_registered_loss() const {
  double s = 0.0;
  for (double v : registered_loss) s += v;
  return s;
}
double Balance::relative_imbalance() const {
  const double gain = emission + total_inflow() + frequency_gain;
  const double loss =
      absorption + total_registered_loss() + total_outflow() + storage + frequency_loss;
  // A transient step without sources or leaks has both sides ~0: measure against the
  // size of the storage terms instead.
  const double scale = std::max({std::abs(gain), std::abs(loss), storage_scale});
  return scale > 0.0 ? (gain - loss) / scale : 0.0;
}

Balance compute_balance(const SolveResult& result, const MaterialFields& materials,
                        const mesh::StructuredGrid& grid,
                        const quadrature::ProductQuadrature& quadrature) {
  std::vector<double> weights;
  for (const auto& o : quadrature.ordinates()) weights.push_back(o.weight);
  Balance b;
  const double volume = grid.cell_volume();
  for (std::size_t g = 0; g < materials.bins; ++g)
    for (std::size_t c = 0; c < materials.cells; ++c) {
      const std::size_t gc = g * materials.cells + c;
      b.emission += 4.0 * std::numbers::pi * materials.source[gc] * volume;
      b.absorption += materials.sigma_a[gc] * result.moments[gc * kOutputMoments + kG] * volume;
    }
  for (std::size_t gd = 0;
       !materials.angular_source.empty() && gd < materials.bins * materials.ordinates; ++gd) {
    const double w = weights[gd % materials.ordinates];
    for (std::size_t c = 0; c < materials.cells; ++c)
      b.emission += w * materials.angular_source[gd * materials.cells + c] * volume;
  }
  if (result.absorption) b.absorption = *result.absorption;
  b.registered_loss = result.registered_loss;
  for (int f = 0; f < 6; ++f) {
    for (double v : result.faces[f].inflow) b.inflow[f] += v;
    for (double v : result.faces[f].outflow) b.outflow[f] += v;
  }
  return b;
}

}  // namespace ordinate
