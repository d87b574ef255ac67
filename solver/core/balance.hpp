#pragma once
// Photon balance of a steady solution: emission + inflow = absorption + outflow.
// Scattering only moves photons between directions, so it appears on neither side.

#include <array>

#include "mesh/grid.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/problem/materials.hpp"

namespace ordinate {

struct Balance {
  double emission = 0.0;    // sum 4 pi Q V (+ sum_d w_d Q_d V for directional sources)
  double absorption = 0.0;  // sum sigma_a G V
  std::array<double, 6> inflow{}, outflow{};
  double storage = 0.0;  // rate of change of the photon content (transient steps)
  double frequency_gain = 0.0, frequency_loss = 0.0;  // frequency shift into and out of bins
  double frequency_leakage = 0.0;  // part of the loss shifted past the first or last edge
  /// Photons each registered term removes (negative: adds), by registration index.
  std::array<double, kMaxRegisteredTerms> registered_loss{};
  double storage_scale =
      0.0;  // |a0 content / dt|: the size of the storage terms, for the relative measure
  double total_inflow() const;
  double total_outflow() const;
  double total_registered_loss() const;
  /// (emission + inflow - absorption - registered terms - outflow - storage) over the larger side.
  double relative_imbalance() const;
};

Balance compute_balance(const SolveResult& result, const MaterialFields& materials,
                        const mesh::StructuredGrid& grid,
                        const quadrature::ProductQuadrature& quadrature);

}  // namespace ordinate
