#pragma once
// The deck's own reference values (output.probe_references, [[output.average]]
// reference) against a solution's G: what a run reports on its last line and in
// summary.json.

#include <cstddef>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/moments.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

struct ReferenceComparison {
  std::size_t compared = 0;  // reference values the deck gives
  double worst = 0.0;        // largest relative error |G - ref| / |ref|
  std::string worst_at;      // "probe 3" or "average 'core'"
  std::size_t within = 0;    // how many lie within scene.reference_tolerance
};

/// G per cell (incident_radiation) against every reference value of the deck.
ReferenceComparison compare_with_references(const Scene& scene, const mesh::StructuredGrid& grid,
                                            const MomentFields& moments);

}  // namespace ordinate
