#pragma once
// Scattering: out-scattering sigma_s psi as a removal, in-scattering as a moment source.
//   Henyey-Greenstein to order L: q_s(omega) = sigma_s sum_lm g^l Y_lm(omega) phi_lm, the
//   real harmonics the quadrature resolves (|m| < n_phi / 2, l < n_mu), each l >= 1
//   harmonic shifted by its discrete mean so that sum_d w_d Y_lm(d) = 0 and scattering
//   conserves photons exactly; isotropic: q_s = sigma_s G / 4 pi.
//   Inelastic (a redistribution matrix P): q_s,g = sum_g' (nu_g / nu_g') P[g'][g]
//   sigma_s,g' G_g' / 4 pi, photons conserved, energy per the matrix.
//   Direction-dependent sigma_s(omega) (isotropic, elastic phase): out-scattering per
//   ordinate and in-scattering (1 / 4 pi) sum_d' w sigma_s(d') psi_d'.
//   Tests: regression (balance with HG, slab R/T against an independent reference),
//   transient_test.cpp (inelastic, sigma_s(omega)).

#include <string>
#include <vector>

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class Scattering : public Term {
 public:
  Scattering(const TransportProblem& problem, const SolverOptions& options);
  static bool needed(const MaterialFields& m) {
    return m.any_scattering() || m.scattering_elsewhere;
  }

  std::string name() const override { return "scattering"; }
  std::string reason() const override;
  TermNeeds needs() const override;
  void add_removal(const PhaseShape& shape, bool per_ordinate,
                   std::vector<double>& sigma_t) const override;

  /// Legendre order of the expansion, 0 for an isotropic phase.
  int order() const { return order_; }
  /// "isotropic" or "P<L> Henyey-Greenstein".
  std::string kernel() const;
  /// Harmonics kept, and their values per ordinate [ordinate][term] (1 when isotropic).
  int harmonic_count() const { return static_cast<int>(kept_.size()); }
  const std::vector<double>& harmonics() const { return harmonics_; }
  /// source[bin][cell][term] = the in-scatter of the scattering moments phi [bin][cell][term].
  void in_scatter(const double* phi, std::vector<double>& source) const;
  /// With sigma_s(omega): replaces G in moments[bin][cell] by sum_d w sigma_s(d) psi_d /
  /// mean sigma_s, so that in_scatter's sigma_s G / 4 pi is the in-scatter exactly.
  void correct_moments(const std::vector<double>& psi, std::vector<double>& moments) const;
  bool directional() const { return !m_.sigma_s_angular.empty(); }

 private:
  static constexpr int kMaxOrder = 32;
  // What it keeps refers to the problem's parts, not to the TransportProblem (often a temporary).
  const FrequencyBins& bins_;
  const quadrature::ProductQuadrature& quadrature_;
  const MaterialFields& m_;
  int order_ = 0;
  std::vector<int> kept_, degrees_;     // harmonic indices l*l + l + m and their l
  std::vector<double> harmonics_;       // [ordinate][term]
  std::vector<double> redistribution_;  // [from bin][to bin], empty: elastic
};

}  // namespace ordinate
