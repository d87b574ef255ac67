#pragma once
// What a run will cost, measured before it runs: `check` solves a pilot of the scene (the
// same domain, directions, bins, materials and solver on a grid of at most 4096 cells:
// 4096 in 1D, 64^2 in 2D, 16^3 in 3D) and scales its whole-solve time per unknown per
// sweep and its sweep count to the deck's size. Where the scene
// scatters anisotropically it also times the pilot at lower scattering orders, so that a
// user sees what the order costs.

#include <optional>
#include <string>
#include <vector>

#include "solver/problem/scene.hpp"

namespace ordinate::app {

struct OrderCost {
  int order;  // 0: isotropic
  double grind_ns;
};

struct CostEstimate {
  std::size_t pilot_cells = 0;
  double grind_ns = 0.0;  // whole-solve seconds per unknown per sweep (ns), at pilot size
  double sweeps = 0.0;    // per solve (steady) or per step (transient), as the pilot needed
  int solves = 1;         // 1, or the number of time steps
  double seconds = 0.0;   // grind x unknowns x sweeps x solves
  std::string method;     // what the pilot ran
  bool pilot_converged = false;
  std::vector<OrderCost>
      orders;  // chosen order first, then lower ones (anisotropic scattering only)
};

/// The Henyey–Greenstein order a deck that does not set solver.scattering_order runs
/// with, chosen by the accuracy it asks for: on a pilot of the scene, the lowest of
/// P1, P2, P4, P8 whose G differs from the highest order the quadrature resolves (at most
/// P16) by less than a quarter of output.reference_tolerance (relative to the largest G),
/// so the order's truncation stays well inside what the deck calls accurate.
struct OrderChoice {
  int order;
  std::string reason;
};
/// Only for scenes with a Henyey–Greenstein phase and no solver.scattering_order.
std::optional<OrderChoice> choose_scattering_order(const Scene& scene, int threads,
                                                   double step_length);

/// Sets scene.scattering_order (and the note the effects report shows) where
/// choose_scattering_order applies; run, check and study call it before building.
void apply_order_choice(Scene& scene, int threads);

/// `unknowns` and `steps`, `step_length` are the full run's.
CostEstimate estimate_cost(const Scene& scene, int threads, std::size_t unknowns, int steps,
                           double step_length);

}  // namespace ordinate::app
