#pragma once
// Frequency shift by a time-dependent index (time refraction): nu-dot = -(nu v / c) d eta/dt.
//   Upwind fluxes across bin edges: bin a loses nu_a |d eta_a/dt| / (c |nu_a - nu_b|) psi_a
//   to its downwind neighbour b (a removal, part of the step's removal), and b gains
//   nu_b / nu_a of it: photons are conserved. The gain is each ordinate's inflow from the
//   neighbouring bins' psi of the previous sweep. The TimeStepper builds the rates.
//   Test: tests/regression/transient_test.cpp (photons conserved, energy halved), the
//   manufactured solution of the shift (first order in bins).

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class FrequencyShift : public Term {
 public:
  explicit FrequencyShift(const TimeTerm& step) : step_(step) {}
  /// The one decision: a transient scene whose index depends on t shifts frequencies.
  static bool needed(const Scene& scene);

  std::string name() const override { return "frequency_shift"; }
  std::string reason() const override {
    return "eta depends on t: nu-dot = -(nu v / c) d(eta)/dt, upwind fluxes across bin edges";
  }
  TermNeeds needs() const override;
  void add_coupled_inflow(const PhaseShape& shape, const std::vector<double>& psi, std::size_t bin,
                          std::vector<double>& inflow) const override;
  /// Photons move down in frequency where the index rises, up where it falls: where it
  /// moves one way only, sweeping the bins that way makes the shift upwind (-1 or +1).
  int bin_direction() const override;

 private:
  const TimeTerm& step_;
};

}  // namespace ordinate
