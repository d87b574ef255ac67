#pragma once
// The size of a problem and the memory its solve holds, from the scene alone or from
// what the evaluated fields decided. `check` and `run` compare it with the memory
// available before anything large is allocated.

#include <cstddef>

#include "mesh/grid.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

struct ProblemSize {
  std::size_t cells, ordinates, bins;
  std::size_t unknowns() const { return cells * ordinates * bins; }
  std::size_t memory_bytes;  // estimate of the solver's working set
};

/// What the working set depends on beyond the problem's dimensions and the scene's own
/// switches (transient, frequency shift, acceleration): decided by the evaluated fields.
struct MemoryDrivers {
  bool scattering = false;
  bool anisotropic = false;          // a Henyey–Greenstein phase: scattering_order's harmonics
  int directional_coefficients = 0;  // sigma_a(omega), sigma_s(omega): [bin][ordinate][cell] each
  bool angular_source = false;       // emission that depends on the direction
  bool refraction = false;
  bool lagged = false;  // faces whose inflow is lagged between passes
};

/// The working set of a solve with these drivers (every array, Krylov basis included).
ProblemSize estimate_size(const Scene& scene, const mesh::StructuredGrid& grid,
                          std::size_t ordinates, int threads, const MemoryDrivers& drivers);

/// Drivers that hold whatever the fields turn out to be (an upper bound from the deck:
/// sigma_s given anywhere counts as scattering, a non-constant index as refraction, any
/// reflective or periodic face as lagged), and those every field leaves in place (a
/// lower bound).
MemoryDrivers drivers_at_most(const Scene& scene);
MemoryDrivers drivers_at_least(const Scene& scene);

/// Bytes that evaluating the fields allocates (materials, directional coefficients, the
/// index field of refraction), at most: what building a Simulation costs before a solve.
std::size_t field_bytes_at_most(const Scene& scene, std::size_t cells, std::size_t ordinates);

}  // namespace ordinate
