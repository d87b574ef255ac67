#include "solver/terms/registry.hpp"

#include <stdexcept>

namespace ordinate {

namespace {

// A function-local list: registrations run during static initialization, in any order
// of translation units, so the list must exist before the first of them.
std::vector<TermRegistration>& registry() {
  static std::vector<TermRegistration> terms;
  return terms;
}

}  // namespace

const std::vector<TermRegistration>& registered_terms() { return registry(); }

void register_term(TermRegistration registration) {
  auto& terms = registry();
  if (terms.size() == kMaxRegisteredTerms)
    throw std::logic_error("more than " + std::to_string(kMaxRegisteredTerms) +
                           " registered terms");
  for (const TermRegistration& t : terms)
    if (t.section == registration.section)
      throw std::logic_error("term [" + registration.section + "] registered twice");
  terms.push_back(std::move(registration));
}

}  // namespace ordinate
