#pragma once
// Terms registered from outside the solver's own list: each brings a deck table of its own
// and is built for every solve whose deck has that table. Such a term is one file: its
// equation, its deck keys, its hooks (term.hpp) and the photons it removes for the
// balance (Term::removed_photons). Nothing else changes: the deck reader accepts its table
// and names the line of a bad key, the effects report says whether it is on and why, the
// balance and summary.json carry its removal by name, and `check`, the error estimate's
// companions and every other run build it from the deck like any term.
//
// Register one with a static object in the term's file:
//   const RegisteredTerm kMine{{"my_term", {"rate"}, [](const TransportProblem& p,
//                                const DeckTermTable& t) { return std::make_unique<Mine>(...); }}};

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "solver/problem/scene.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

struct TransportProblem;

struct TermRegistration {
  std::string section;            // the deck table [section]; also the term's name()
  std::vector<std::string> keys;  // the table's keys, each a number
  /// The term for one solve of a deck that has the table.
  std::function<std::unique_ptr<Term>(const TransportProblem&, const DeckTermTable&)> make;
};

/// Every registered term, in registration order (their index is their balance slot).
const std::vector<TermRegistration>& registered_terms();
/// Adds a term; refused (std::logic_error) past kMaxRegisteredTerms or for a section
/// already taken.
void register_term(TermRegistration registration);

struct RegisteredTerm {
  explicit RegisteredTerm(TermRegistration registration) { register_term(std::move(registration)); }
};

}  // namespace ordinate
