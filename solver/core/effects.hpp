#pragma once
// Which terms of the balance equation a scene needs, each with the reason.

#include <string>
#include <vector>

#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/terms/term_set.hpp"

namespace ordinate {

struct Effect {
  std::string name;
  bool on;
  std::string reason;
};

/// The report of every effect, on or off with the reason: the operator terms' own
/// (built for the scene's steady problem), and the scene-level choices beside them.
std::vector<Effect> decide_effects(const Scene& scene, const MaterialFields& materials,
                                   const BoundaryConditions& bc, const TermSet& terms);

}  // namespace ordinate
