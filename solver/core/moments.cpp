#include "solver/core/moments.hpp"

#include <numbers>

namespace ordinate {

MomentFields compute_moments(const std::vector<double>& raw, const std::vector<double>& group_index,
                             const FrequencyBins& bins, const PhysicalConstants& constants,
                             bool per_bin) {
  const std::size_t cells = group_index.size() / bins.count();
  MomentFields m;
  m.cells = cells;
  m.incident_radiation.assign(cells, 0.0);
  m.energy_density.assign(cells, 0.0);
  m.photon_density.assign(cells, 0.0);
  m.irradiance.assign(3 * cells, 0.0);
  m.pressure.assign(9 * cells, 0.0);
  if (per_bin) {
    m.bin_incident_radiation.assign(bins.count() * cells, 0.0);
    m.bin_energy_density.assign(bins.count() * cells, 0.0);
  }
  const double inv_c_base = 1.0 / constants.c;
  // Symmetric storage order of the raw moments -> row-major 3x3.
  constexpr int kTensor[9] = {kPxx, kPxy, kPxz, kPxy, kPyy, kPyz, kPxz, kPyz, kPzz};
  for (std::size_t g = 0; g < bins.count(); ++g) {
    const double photon = 1.0 / (constants.h * bins.center(g) * constants.c);
    for (std::size_t c = 0; c < cells; ++c) {
      const double ng = group_index[g * cells + c];
      const double inv_c = inv_c_base * ng;  // 1 / v
      const double* r = raw.data() + (g * cells + c) * kOutputMoments;
      m.incident_radiation[c] += r[kG];
      m.energy_density[c] += r[kG] * inv_c;
      m.photon_density[c] += r[kG] * photon * ng;
      for (int a = 0; a < 3; ++a) m.irradiance[3 * c + a] += r[kFx + a];
      for (int t = 0; t < 9; ++t) m.pressure[9 * c + t] += r[kTensor[t]] * inv_c;
      if (per_bin) {
        m.bin_incident_radiation[g * cells + c] = r[kG];
        m.bin_energy_density[g * cells + c] = r[kG] * inv_c;
      }
    }
  }
  return m;
}

void add_radiative_source(MomentFields& m, const std::vector<double>& raw,
                          const MaterialFields& materials) {
  if (!materials.sigma_a_angular.empty() || !materials.angular_source.empty()) return;
  const std::size_t cells = materials.cells, bins = materials.bins;
  const bool per_bin = !m.bin_incident_radiation.empty();
  m.radiative_source.assign(cells, 0.0);
  if (per_bin) m.bin_radiative_source.assign(bins * cells, 0.0);
  const double four_pi = 4.0 * std::numbers::pi;
  for (std::size_t g = 0; g < bins; ++g)
    for (std::size_t c = 0; c < cells; ++c) {
      const std::size_t gc = g * cells + c;
      const double q =
          materials.sigma_a[gc] * raw[gc * kOutputMoments + kG] - four_pi * materials.source[gc];
      m.radiative_source[c] += q;
      if (per_bin) m.bin_radiative_source[gc] = q;
    }
}

}  // namespace ordinate
