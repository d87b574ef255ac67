#pragma once
// The terms one solve is built from, chosen from the problem it is given: the only
// place where the solver decides which effects exist. The solver composes them through
// the Term hooks; what it asks of them (stored psi, coupling, iteration) is their needs.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/absorption.hpp"
#include "solver/terms/refraction.hpp"
#include "solver/terms/scattering.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class TermSet {
 public:
  TermSet(const TransportProblem& problem, const SolverOptions& options);

  /// Every term built, in the order their hooks run.
  const std::vector<const Term*>& terms() const { return terms_; }
  /// What the built terms need together.
  TermNeeds needs() const;
  const Scattering* scattering() const { return scattering_.get(); }
  const Absorption* absorption() const { return absorption_.get(); }
  const Refraction* refraction() const { return refraction_; }
  /// The registered terms built (registry.hpp), each with its registration index.
  const std::vector<std::pair<std::size_t, const Term*>>& registered() const { return registered_; }
  /// "name: reason" of every built term, for the run's report.
  std::vector<std::string> describe() const;

  /// Whether a term gives ordinates an external inflow (emission, a step's history).
  bool has_inflow() const;
  /// The order the bins are swept in: -1 down, +1 up (the coupling terms agree), 0 any.
  int bin_direction() const;
  void add_removal(const PhaseShape& shape, bool per_ordinate, std::vector<double>& sigma_t) const;
  /// The external inflow, which does not change during a solve.
  void add_external_inflow(const PhaseShape& shape, std::vector<double>& inflow) const;
  /// The inflow of the terms that couple bins into bin `bin`, from the current psi.
  void add_coupled_inflow(const PhaseShape& shape, const std::vector<double>& psi, std::size_t bin,
                          std::vector<double>& inflow) const;
  void add_moment_source(const PhaseShape& shape, int source_terms, double isotropic_scale,
                         std::vector<double>& source) const;

 private:
  std::unique_ptr<Absorption> absorption_;
  std::unique_ptr<Scattering> scattering_;
  std::vector<std::unique_ptr<Term>> owned_;  // the others
  const Refraction* refraction_ = nullptr;    // owned by the Simulation (its setup is costly)
  std::vector<const Term*> terms_;
  std::vector<std::pair<std::size_t, const Term*>> registered_;
};

}  // namespace ordinate
