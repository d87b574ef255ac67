#pragma once
// First-collision source: with the uncollided flux G_u of the volume sources traced
// exactly (solver/core/first_collision.hpp), discrete ordinates solve only for the
// collided radiance, whose source is the photons' first scattering instead of the
// emission itself:
//   q_fc = sigma_s G_u / 4 pi      (isotropic; inelastic: the redistribution of sigma_s G_u),
// the in-scatter of the Scattering term applied to G_u, computed once. Without
// scattering it is zero: the uncollided flux is the whole answer.
//   Tests: benchmark_kobayashi1_i / _ii (all 30 points; the collided balance to 1e-8 in
//   tests/examples/check_example.py), tests/unit/uncollided_test.cpp (the uncollided integral).

#include <vector>

#include "solver/terms/scattering.hpp"
#include "solver/terms/term.hpp"

namespace ordinate {

class FirstCollisionSource : public Term {
 public:
  /// uncollided_G [bin][cell]; scattering may be null (no scattering anywhere).
  FirstCollisionSource(const std::vector<double>& uncollided_G, const Scattering* scattering);

  std::string name() const override { return "first_collision_source"; }
  std::string reason() const override;
  void add_moment_source(const PhaseShape& shape, int source_terms, double isotropic_scale,
                         std::vector<double>& source) const override;

 private:
  std::vector<double> source_;  // [bin][cell][term] the in-scatter of G_u
};

}  // namespace ordinate
