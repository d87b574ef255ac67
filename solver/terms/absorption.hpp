#pragma once
// Absorption: the removal sigma_a psi, per direction where sigma_a depends on it.
//   Discretized: added to the cell's sigma_t (implicit in the sweep), [bin][cell] or
//   [bin][ordinate][cell] for sigma_a(omega). Its thermal emission sigma_a B is Emission's.
//   Test: tests/regression/analytic_test.cpp (beam decay), thermal_test.cpp (sigma_a(omega)).

#include <optional>

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class Absorption : public Term {
 public:
  explicit Absorption(const MaterialFields& materials) : m_(materials) {}
  static bool needed(const MaterialFields& m) { return m.any_absorption(); }
  bool directional() const { return !m_.sigma_a_angular.empty(); }

  std::string name() const override { return "absorption"; }
  std::string reason() const override;
  TermNeeds needs() const override;
  void add_removal(const PhaseShape& shape, bool per_ordinate,
                   std::vector<double>& sigma_t) const override;
  /// Photons absorbed, sum V w_d sigma_a(d) psi_d, where sigma_a depends on the direction
  /// (its balance needs psi itself); empty otherwise.
  std::optional<double> absorbed(const std::vector<double>& psi,
                                 const quadrature::ProductQuadrature& quadrature,
                                 double volume) const;

 private:
  const MaterialFields& m_;
};

}  // namespace ordinate
