#pragma once
// Emission: the volume source Q (external and thermal sigma_a B, bin-integrated).
//   Isotropic Q: term 0 of each cell's moment source (Q, or sqrt(4 pi) Q when the source
//   is expanded in real harmonics Y_00 = 1 / sqrt(4 pi)).
//   Direction-dependent Q(omega), including the thermal emission sigma_a(omega) eta^2 B
//   of a direction-dependent absorber: each ordinate's own inflow.
//   External: absent from the homogeneous (error) equations of the iterations.
//   Test: tests/regression/analytic_test.cpp (infinite medium q / sigma_a), thermal_test.cpp.

#include "solver/problem/transport_problem.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class Emission : public Term {
 public:
  explicit Emission(const MaterialFields& materials) : m_(materials) {}
  static bool needed(const MaterialFields& m) { return m.any_source(); }

  std::string name() const override { return "emission"; }
  std::string reason() const override;
  bool has_inflow() const override { return !m_.angular_source.empty(); }
  void add_inflow(const PhaseShape& shape, std::vector<double>& inflow) const override;
  void add_moment_source(const PhaseShape& shape, int source_terms, double isotropic_scale,
                         std::vector<double>& source) const override;

 private:
  const MaterialFields& m_;
};

}  // namespace ordinate
