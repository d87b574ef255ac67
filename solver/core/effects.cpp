#include "solver/core/effects.hpp"

#include <algorithm>
#include <cstdio>

#include "solver/terms/frequency_shift.hpp"
#include "solver/terms/registry.hpp"

namespace ordinate {

namespace {

/// The built term's own report, or `off` with the reason it was not built.
Effect from_terms(const TermSet& terms, const std::string& name, const std::string& off_reason) {
  for (const Term* t : terms.terms())
    if (t->name() == name) return {name, true, t->reason()};
  return {name, false, off_reason};
}

/// Whether isotropic and thermal walls send in their exact half-range flux (pi L) or
/// the quadrature's (BoundaryConditions' class comment).
Effect wall_flux_effect(const Scene& scene, const BoundaryConditions& bc) {
  std::string scales, grey;
  for (int f = 0; f < 2 * scene.dimension; ++f) {
    if (bc.kind(f) != FaceKind::isotropic) continue;
    char buf[48];
    std::snprintf(buf, sizeof buf, "%s%s x %.6f", scales.empty() ? "" : ", ", kFaceNames[f],
                  scene.exact_inflow_flux ? bc.inflow_scale(f) : 1.0);
    scales += buf;
    if (bc.grey(f)) grey += std::string(grey.empty() ? "" : ", ") + kFaceNames[f];
  }
  if (scales.empty()) return {"exact_wall_flux", false, "no isotropic or thermal wall"};
  const std::string reflect =
      grey.empty() ? ""
                   : "; grey walls (" + grey + ") reflect (1 - e) J diffusely, J / Q per ordinate";
  if (!scene.exact_inflow_flux)
    return {"exact_wall_flux", false,
            "angles.inflow_flux = \"quadrature\": walls send in sum w |w.n| L, an exact "
            "discrete equilibrium" +
                reflect};
  return {"exact_wall_flux", true,
          "isotropic and thermal inflow scaled by pi / Q (" + scales +
              ") so that each wall sends in exactly pi L" + reflect};
}

}  // namespace

std::vector<Effect> decide_effects(const Scene& scene, const MaterialFields& m,
                                   const BoundaryConditions& bc, const TermSet& terms) {
  std::vector<Effect> e;
  const std::string dims = std::to_string(scene.dimension) + "D";
  e.push_back({"streaming", true, "always: upwind sweep on a " + dims + " grid"});
  e.push_back(from_terms(terms, "absorption", "sigma_a = 0 everywhere"));
  e.push_back({"thermal_emission", m.thermal,
               m.thermal ? "temperature set in a region: sigma_a B_nu(T) integrated over each bin"
                         : "no region temperature"});
  if (const Effect traced = from_terms(terms, "first_collision_source", ""); traced.on)
    e.push_back(
        {"emission", true,
         "source != 0 in some cell (isotropic), traced as uncollided flux: see first_collision"});
  else
    e.push_back(from_terms(terms, "emission", "no volume source"));
  e.push_back(from_terms(terms, "scattering",
                         "sigma_s = 0 everywhere: no iteration, no scattering source"));
  const Scattering* scattering = terms.scattering();
  const bool aniso = scattering && scattering->order() > 0;
  e.push_back(
      {"anisotropic_scattering", aniso,
       aniso ? "Henyey-Greenstein phase in a scattering cell: P" +
                   std::to_string(scattering->order()) + " expansion" +
                   (scene.scattering_order_note.empty() ? ""
                                                        : " (" + scene.scattering_order_note + ")")
             : "isotropic phase wherever sigma_s > 0"});
  e.push_back({"boundary_iteration", bc.lagged(),
               bc.lagged() ? std::string(bc.lag_reason()) + ": inflow lagged between passes"
                           : "every inflow is known or resolved within one pass"});
  e.push_back(wall_flux_effect(scene, bc));
  if (m.graded_index() && scene.refraction_forced_off) {
    const auto [lo, hi] = std::minmax_element(m.eta.begin(), m.eta.end());
    e.push_back({"refraction", false,
                 "forced off by [effects] refraction = \"off\" although eta varies in space (" +
                     std::to_string(*lo) + " to " + std::to_string(*hi) + ")"});
  } else {
    e.push_back(from_terms(terms, "refraction",
                           "eta is constant (" + std::to_string(m.eta.empty() ? 1.0 : m.eta[0]) +
                               "): straight rays, no angular fluxes"));
  }
  // Built per time step (its rates follow the index), decided here once for the run.
  const bool shifting = FrequencyShift::needed(scene);
  e.push_back(
      {"frequency_shift", shifting,
       shifting ? "eta depends on t: nu-dot = -(nu v / c) d(eta)/dt, upwind fluxes across bin edges"
                : "static index: no flux across bin edges"});
  if (m.dispersive())
    e.push_back(
        {"dispersion", true, "eta depends on nu: group speed c / (eta + nu d eta/d nu) per bin"});
  else
    e.push_back({"dispersion", false, "index independent of frequency: group speed c / eta"});
  if (scene.time.transient)
    e.push_back({"time_dependence", true,
                 std::string("problem.mode = \"transient\": implicit ") +
                     (scene.time.scheme == TimeScheme::bdf2 ? "BDF2" : "backward Euler") +
                     " steps"});
  else
    e.push_back({"time_dependence", false, "problem.mode = \"steady\""});
  for (const TermRegistration& r : registered_terms())
    e.push_back(from_terms(terms, r.section, "no [" + r.section + "] table in the deck"));
  if (!scene.redistribution.empty())
    e.push_back({"frequency_coupling", true,
                 "frequency.redistribution: inelastic scattering moves photons between bins"});
  else
    e.push_back({"frequency_coupling", false,
                 std::to_string(scene.frequency_edges.size() - 1) +
                     " bin(s), elastic scattering: bins are independent"});
  return e;
}

}  // namespace ordinate
