#pragma once
// What an operator term of the discrete balance equation is to the solver.
//
// The sweep inverts streaming plus removal, cell by cell:
//   omega . grad psi + sigma_t psi = q,
// and every other effect enters as a term: a removal added to sigma_t, a per-ordinate
// inflow added to q (from the previous sweep's psi where it couples ordinates or bins),
// or a moment source. A scene builds only the terms it has (term_set.hpp); a term that
// is not built allocates nothing and runs nothing, and the sweep kernel never knows
// which terms exist. Adding one (say a Doppler shift): write a class here with its
// equation, declare its needs, implement the hooks it uses, and build it in
// term_set.cpp when the scene calls for it.

#include <cstddef>
#include <string>
#include <vector>

#include "solver/problem/phase_space.hpp"

namespace ordinate {

/// What a term asks of the solver.
struct TermNeeds {
  bool stores_flux = false;           // psi of every ordinate is kept between sweeps
  bool couples_ordinates = false;     // its inflow reads other directions' psi
  bool couples_bins = false;          // its inflow reads other bins' psi
  bool iterates = false;              // the solve must iterate (one sweep is not exact)
  bool removal_per_ordinate = false;  // its removal depends on the direction
};

/// sigma_t += a coefficient given per [bin][cell] (`mean`) or, when `directional` is not
/// empty, per [bin][ordinate][cell], into sigma_t's own layout (per ordinate or not).
inline void add_coefficient(const PhaseShape& shape, bool per_ordinate,
                            const std::vector<double>& mean, const std::vector<double>& directional,
                            std::vector<double>& sigma_t) {
  const std::size_t nc = shape.cells, nd = shape.ordinates;
  if (!per_ordinate) {
    for (std::size_t i = 0; i < sigma_t.size(); ++i) sigma_t[i] += mean[i];
    return;
  }
  for (std::size_t i = 0; i < sigma_t.size(); ++i)
    sigma_t[i] +=
        directional.empty() ? mean[shape.scalar_index(i / (nd * nc), i % nc)] : directional[i];
}

class Term {
 public:
  virtual ~Term() = default;
  /// The effect's name in the report ("scattering", "refraction", ...).
  virtual std::string name() const = 0;
  /// Why it is on, in words a user can check against the deck.
  virtual std::string reason() const = 0;
  virtual TermNeeds needs() const { return {}; }
  /// sigma_t += this term's removal: [bin][cell], or [bin][ordinate][cell] when per_ordinate.
  virtual void add_removal(const PhaseShape&, bool /*per_ordinate*/,
                           std::vector<double>& /*sigma_t*/) const {}
  /// inflow[bin][ordinate][cell] += this term's external source of each ordinate (fixed
  /// during a solve; absent from the homogeneous error equations of the iterations).
  virtual void add_inflow(const PhaseShape&, std::vector<double>& /*inflow*/) const {}
  /// Whether add_inflow writes anything.
  virtual bool has_inflow() const { return false; }
  /// A coupling term's inflow into every ordinate of bin `bin` from the current angular
  /// flux psi [bin][ordinate][cell] (of this sweep where already swept, else the last).
  virtual void add_coupled_inflow(const PhaseShape&, const std::vector<double>& /*psi*/,
                                  std::size_t /*bin*/, std::vector<double>& /*inflow*/) const {}
  /// The order in which a term that couples bins wants them swept: -1 from the highest
  /// bin down (photons move down in frequency), +1 up, 0 none (lagged both ways).
  virtual int bin_direction() const { return 0; }
  /// source[bin][cell][source_terms] += this term's moment source (isotropic part in
  /// term 0, scaled by `isotropic_scale`); external sources only, skipped when homogeneous.
  virtual void add_moment_source(const PhaseShape&, int /*source_terms*/,
                                 double /*isotropic_scale*/,
                                 std::vector<double>& /*source*/) const {}
  /// For a registered term (registry.hpp): the photons it removes per unit time (negative:
  /// adds) from the solution's incident radiation G [bin][cell], cells of `cell_volume`.
  /// The built-in terms' shares are the balance's named fields instead.
  virtual double removed_photons(const PhaseShape&, const std::vector<double>& /*incident*/,
                                 double /*cell_volume*/) const {
    return 0.0;
  }
};

}  // namespace ordinate
