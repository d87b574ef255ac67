#include "solver/terms/frequency_shift.hpp"

#include <algorithm>

namespace ordinate {

bool FrequencyShift::needed(const Scene& scene) {
  return scene.time.transient &&
         std::any_of(scene.regions.begin(), scene.regions.end(),
                     [](const RegionSpec& r) { return r.eta && r.eta->time_dependent; });
}

TermNeeds FrequencyShift::needs() const {
  TermNeeds n;
  n.stores_flux = n.couples_bins = n.iterates = true;
  return n;
}

void FrequencyShift::add_coupled_inflow(const PhaseShape& shape, const std::vector<double>& psi,
                                        std::size_t g, std::vector<double>& inflow) const {
  const std::size_t nb = shape.bins, nd = shape.ordinates, nc = shape.cells;
  const auto& above = step_.gain_from_above;
  const auto& below = step_.gain_from_below;
  const auto rows = static_cast<std::ptrdiff_t>(nd);
#pragma omp parallel for schedule(static) if (nd * nc >= 32768)
  for (std::ptrdiff_t d = 0; d < rows; ++d) {
    const auto od = static_cast<std::size_t>(d);
    double* out = inflow.data() + shape.row(g, od);
    if (g + 1 < nb) {
      const double* from = psi.data() + shape.row(g + 1, od);
      for (std::size_t c = 0; c < nc; ++c) out[c] += above[g * nc + c] * from[c];
    }
    if (g > 0) {
      const double* from = psi.data() + shape.row(g - 1, od);
      for (std::size_t c = 0; c < nc; ++c) out[c] += below[g * nc + c] * from[c];
    }
  }
}

int FrequencyShift::bin_direction() const {
  const auto nonzero = [](const std::vector<double>& v) {
    return std::any_of(v.begin(), v.end(), [](double x) { return x != 0.0; });
  };
  const bool down = nonzero(step_.gain_from_above), up = nonzero(step_.gain_from_below);
  return down && !up ? -1 : up && !down ? 1 : 0;
}

}  // namespace ordinate
