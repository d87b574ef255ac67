#include "solver/core/effects.hpp"

#include <algorithm>

namespace ordinate {

std::vector<Effect> decide_effects(const Scene& scene, const MaterialFields& m, const BoundaryConditions& bc) {
  std::vector<Effect> e;
  const std::string dims = std::to_string(scene.dimension) + "D";
  e.push_back({"streaming", true, "always: upwind sweep on a " + dims + " grid"});
  e.push_back({"absorption", m.any_absorption(),
               !m.any_absorption()            ? "sigma_a = 0 everywhere"
               : m.sigma_a_angular.empty() ? "sigma_a > 0 in some cell"
                                              : "sigma_a > 0 and direction-dependent: extinction per ordinate"});
  e.push_back({"thermal_emission", m.thermal,
               m.thermal ? "temperature set in a region: sigma_a B_nu(T) integrated over each bin" : "no region temperature"});
  e.push_back({"emission", m.any_source(),
               !m.any_source() ? "no volume source"
               : m.angular_source.empty() ? "source != 0 in some cell (isotropic)"
                                          : "source != 0 in some cell, direction-dependent"});
  const bool scat = m.any_scattering();
  e.push_back({"scattering", scat, scat ? "sigma_s > 0 in some cell: source iteration" : "sigma_s = 0 everywhere: no iteration, no scattering source"});
  const bool aniso = scat && m.any_anisotropy();
  e.push_back({"anisotropic_scattering", aniso,
               aniso ? "Henyey-Greenstein phase in a scattering cell: P" + std::to_string(scene.scattering_order) + " expansion"
                     : "isotropic phase wherever sigma_s > 0"});
  e.push_back({"boundary_iteration", bc.lagged(),
               bc.lagged() ? std::string(bc.lag_reason()) + ": inflow lagged between passes"
                           : "every inflow is known or resolved within one pass"});
  if (m.graded_index()) {
    const auto [lo, hi] = std::minmax_element(m.eta.begin(), m.eta.end());
    const std::string range = "eta varies in space (" + std::to_string(*lo) + " to " + std::to_string(*hi) + ")";
    if (scene.refraction_forced_off)
      e.push_back({"refraction", false, "forced off by [effects] refraction = \"off\" although " + range});
    else
      e.push_back({"refraction", true, range + ": angular redistribution, well balanced in L / eta^2"});
  } else {
    e.push_back({"refraction", false, "eta is constant (" + std::to_string(m.eta.empty() ? 1.0 : m.eta[0]) +
                                          "): straight rays, no angular fluxes"});
  }
  const bool shifting = scene.time.transient && std::any_of(scene.regions.begin(), scene.regions.end(), [](const RegionSpec& r) {
                          return r.eta && r.eta->time_dependent;
                        });
  e.push_back({"frequency_shift", shifting,
               shifting ? "eta depends on t: nu-dot = -(nu v / c) d(eta)/dt, upwind fluxes across bin edges"
                        : "static index: no flux across bin edges"});
  if (m.dispersive())
    e.push_back({"dispersion", true, "eta depends on nu: group speed c / (eta + nu d eta/d nu) per bin"});
  else
    e.push_back({"dispersion", false, "index independent of frequency: group speed c / eta"});
  if (scene.time.transient)
    e.push_back({"time_dependence", true,
                 std::string("problem.mode = \"transient\": implicit ") +
                     (scene.time.scheme == TimeScheme::bdf2 ? "BDF2" : "backward Euler") + " steps"});
  else
    e.push_back({"time_dependence", false, "problem.mode = \"steady\""});
  if (!scene.redistribution.empty())
    e.push_back({"frequency_coupling", true, "frequency.redistribution: inelastic scattering moves photons between bins"});
  else
    e.push_back({"frequency_coupling", false,
                 std::to_string(scene.frequency_edges.size() - 1) + " bin(s), elastic scattering: bins are independent"});
  return e;
}

}  // namespace ordinate
