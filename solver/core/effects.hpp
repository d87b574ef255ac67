#pragma once
// Which terms of the balance equation a scene needs, each with the reason.

#include <string>
#include <vector>

#include "solver/core/boundary_conditions.hpp"
#include "solver/core/materials.hpp"
#include "solver/core/scene.hpp"

namespace ordinate {

struct Effect {
  std::string name;
  bool on;
  std::string reason;
};

std::vector<Effect> decide_effects(const Scene& scene, const MaterialFields& materials, const BoundaryConditions& bc);

}  // namespace ordinate
