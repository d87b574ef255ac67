#pragma once
// Cell-centred diffusion operator used as the low-order correction of DSA:
//   -div(D grad e) + sigma_a e = r,   D = 1 / (3 (sigma_t - g sigma_s)),
// seven-point finite volumes with harmonic-mean face coefficients; vacuum faces use the
// Marshak condition (partial current e/2 out), reflective faces carry no current and
// periodic faces connect to the opposite side. Bins are independent.

#include <cstddef>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/materials.hpp"
#include "solver/core/scene.hpp"

namespace ordinate {

class DiffusionOperator {
 public:
  /// `extra_removal` ([bin][cell], may be null) adds to sigma_a, e.g. the 1/(v dt) of a
  /// time step.
  DiffusionOperator(const mesh::StructuredGrid& grid, const MaterialFields& materials,
                    const std::array<BoundarySpec, 6>& boundaries, const std::vector<double>* extra_removal = nullptr);

  /// Solves the system of bin `bin` for e: directly in 1D, else by Jacobi-preconditioned
  /// conjugate gradients to `tolerance` (relative residual); rhs and e are per cell.
  /// Returns the iterations used (1 for the direct solve).
  int solve(std::size_t bin, const double* rhs, double* e, double tolerance) const;

 private:
  void apply(std::size_t bin, const double* x, double* y) const;

  const mesh::StructuredGrid& grid_;
  std::size_t cells_;
  // Per bin and cell: the coupling to the + neighbour along each axis (x, y, z) and the
  // diagonal (removal + all face couplings, Marshak terms included).
  std::vector<double> coupling_[3];
  std::vector<double> diagonal_;
  std::array<bool, 3> periodic_{};
};

}  // namespace ordinate
