#pragma once
// The implicit time derivative of one step, (1 / v) d psi / dt with v = c / n_g:
//   backward Euler or BDF2, a0 n_g psi^{n+1} / (c dt) - (h1 n_g psi^n + h2 n_g psi^{n-1}) / (c dt).
//   Discretized: a0 n_g / (c dt) is a removal added to sigma_t (implicit), the history a
//   per-ordinate inflow (an external source of the step). The TimeStepper builds the
//   coefficients of each step (solver/core/time_stepper.hpp).
//   Test: tests/regression/transient_test.cpp (decay orders 1 and 2, 100x Courant steps).

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class TimeDerivative : public Term {
 public:
  explicit TimeDerivative(const TimeTerm& step) : step_(step) {}

  std::string name() const override { return "time_dependence"; }
  std::string reason() const override {
    return "transient step: implicit removal a0 / (v dt) and the history source";
  }
  void add_removal(const PhaseShape& shape, bool per_ordinate,
                   std::vector<double>& sigma_t) const override;
  bool has_inflow() const override { return true; }
  void add_inflow(const PhaseShape& shape, std::vector<double>& inflow) const override;

 private:
  const TimeTerm& step_;
};

}  // namespace ordinate
