#include "solver/terms/term_set.hpp"

#include <algorithm>

#include "solver/terms/emission.hpp"
#include "solver/terms/first_collision_source.hpp"
#include "solver/terms/frequency_shift.hpp"
#include "solver/terms/registry.hpp"
#include "solver/terms/time_derivative.hpp"

namespace ordinate {

TermSet::TermSet(const TransportProblem& problem, const SolverOptions& options) {
  const MaterialFields& m = problem.materials;
  if (Absorption::needed(m)) absorption_ = std::make_unique<Absorption>(m);
  if (Scattering::needed(m)) scattering_ = std::make_unique<Scattering>(problem, options);
  // With the uncollided flux traced, the emission enters as its first collisions.
  if (problem.uncollided)
    owned_.push_back(
        std::make_unique<FirstCollisionSource>(*problem.uncollided, scattering_.get()));
  else if (Emission::needed(m))
    owned_.push_back(std::make_unique<Emission>(m));
  if (problem.time) {
    owned_.push_back(std::make_unique<TimeDerivative>(*problem.time));
    if (problem.time->shifts()) owned_.push_back(std::make_unique<FrequencyShift>(*problem.time));
  }
  // Registered terms: built where the deck has their table.
  const auto& registrations = registered_terms();
  for (std::size_t i = 0; problem.deck_terms && i < registrations.size(); ++i)
    for (const DeckTermTable& table : *problem.deck_terms)
      if (table.section == registrations[i].section)
        if (std::unique_ptr<Term> term = registrations[i].make(problem, table)) {
          registered_.emplace_back(i, term.get());
          owned_.push_back(std::move(term));
        }
  refraction_ = problem.refraction;
  if (absorption_) terms_.push_back(absorption_.get());
  if (scattering_) terms_.push_back(scattering_.get());
  for (const auto& t : owned_) terms_.push_back(t.get());
  if (refraction_) terms_.push_back(refraction_);
}

TermNeeds TermSet::needs() const {
  TermNeeds all;
  for (const Term* t : terms_) {
    const TermNeeds n = t->needs();
    all.stores_flux = all.stores_flux || n.stores_flux;
    all.couples_ordinates = all.couples_ordinates || n.couples_ordinates;
    all.couples_bins = all.couples_bins || n.couples_bins;
    all.iterates = all.iterates || n.iterates;
    all.removal_per_ordinate = all.removal_per_ordinate || n.removal_per_ordinate;
  }
  return all;
}

std::vector<std::string> TermSet::describe() const {
  std::vector<std::string> out;
  for (const Term* t : terms_) out.push_back(t->name() + ": " + t->reason());
  return out;
}

bool TermSet::has_inflow() const {
  return std::any_of(terms_.begin(), terms_.end(), [](const Term* t) { return t->has_inflow(); });
}

int TermSet::bin_direction() const {
  int direction = 0;
  bool first = true;
  for (const Term* t : terms_) {
    if (!t->needs().couples_bins) continue;
    const int d = t->bin_direction();
    if (!first && d != direction) return 0;
    direction = d, first = false;
  }
  return direction;
}

void TermSet::add_removal(const PhaseShape& shape, bool per_ordinate,
                          std::vector<double>& sigma_t) const {
  for (const Term* t : terms_) t->add_removal(shape, per_ordinate, sigma_t);
}

void TermSet::add_external_inflow(const PhaseShape& shape, std::vector<double>& inflow) const {
  for (const Term* t : terms_) t->add_inflow(shape, inflow);
}

void TermSet::add_coupled_inflow(const PhaseShape& shape, const std::vector<double>& psi,
                                 std::size_t bin, std::vector<double>& inflow) const {
  for (const Term* t : terms_) t->add_coupled_inflow(shape, psi, bin, inflow);
}

void TermSet::add_moment_source(const PhaseShape& shape, int source_terms, double isotropic_scale,
                                std::vector<double>& source) const {
  for (const Term* t : terms_) t->add_moment_source(shape, source_terms, isotropic_scale, source);
}

}  // namespace ordinate
