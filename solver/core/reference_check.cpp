#include "solver/core/reference_check.hpp"

#include <cmath>

#include "solver/core/probes.hpp"

namespace ordinate {

ReferenceComparison compare_with_references(const Scene& scene, const mesh::StructuredGrid& grid,
                                            const MomentFields& m) {
  const std::vector<double>& g = m.incident_radiation;
  ReferenceComparison r;
  auto add = [&](double value, double reference, const std::string& where) {
    const double error =
        reference != 0.0 ? std::abs(value - reference) / std::abs(reference) : std::abs(value);
    ++r.compared;
    r.within += error <= scene.reference_tolerance;
    if (r.worst_at.empty() || error > r.worst) r.worst = error, r.worst_at = where;
  };
  for (std::size_t p = 0; p < scene.probe_references.size() && p < scene.probes.size(); ++p)
    add(sample_probe(grid, m, scene.probes[p]).incident_radiation[0], scene.probe_references[p],
        "probe " + std::to_string(p + 1));
  for (const AverageSpec& a : scene.averages)
    if (a.reference)
      add(box_average(grid, g, a.lower, a.upper, nullptr), *a.reference,
          "average '" + a.name + "'");
  return r;
}

}  // namespace ordinate
