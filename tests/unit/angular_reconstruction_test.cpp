// Refraction's second-order face values (solver/terms/angular_reconstruction.hpp) alone,
// on the faces of a real graded-index scene: what the scheme promises face by face.
#include "solver/terms/angular_reconstruction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <glm/glm.hpp>
#include <random>
#include <vector>

#include "tests/support/deck_runner.hpp"

using namespace ordinate;

namespace {

/// The faces of a 2D bump's refraction term, its gradient, and mu per [face][cell]
/// (both orientation slots of a face share one value, as the solver's do).
struct Faces {
  ordinate::testing::DeckRun run;
  std::vector<AngularReconstruction::FaceFlux> fluxes;
  std::size_t cells, ordinates;
  std::vector<double> mu;
  AngularReconstruction::RatioTargets targets;
  explicit Faces(int n_mu, int n_phi)
      : run(ordinate::testing::run_deck_text(
            R"deck(
[grid]
cells = [6, 5]
lower = [0, 0]
upper = [1, 1]
[[region]]
sigma_a = 1
eta = "1 + 0.5 * exp(-((x - 0.4)^2 + (y - 0.6)^2) / 0.05)"
[solver]
angular_scheme = "upwind"
)deck",
            {"angles.n_mu=" + std::to_string(n_mu), "angles.n_phi=" + std::to_string(n_phi)})),
        fluxes(run.sim->refraction()->face_fluxes()),
        cells(run.sim->grid().cell_count()),
        ordinates(run.sim->quadrature().size()),
        mu(fluxes.size() * 2 * cells, -1.0) {
    for (std::size_t f = 0; f < fluxes.size(); ++f) {
      targets.forward.push_back(mu.data() + 2 * f * cells);
      targets.backward.push_back(mu.data() + (2 * f + 1) * cells);
      targets.forward_stride.push_back(1);
      targets.backward_stride.push_back(1);
    }
  }
  /// Whether face f flows from `from` to `to` in cell c.
  bool forward(std::size_t f, std::size_t c) const {
    const double* g = run.sim->refraction()->gradient(0) + 3 * c;
    const auto& k = fluxes[f].k;
    return k[0] * g[0] + k[1] * g[1] + k[2] * g[2] > 0.0;
  }
};

TEST(AngularReconstruction, UniformRadianceCarriesItselfExactly) {
  Faces faces(8, 16);
  const AngularReconstruction r(faces.run.sim->quadrature(), faces.fluxes);
  const std::vector<double> psi(faces.ordinates * faces.cells, 3.7);
  r.ratios(psi.data(), faces.run.sim->refraction()->gradient(0), faces.cells, faces.targets, 1);
  for (double m : faces.mu) EXPECT_EQ(m, 1.0);  // mu = 1 to the bit: L = eta^2 B stays exact
}

TEST(AngularReconstruction, FaceValuesStayBetweenTheirTwoCellsAndNonNegative) {
  Faces faces(8, 16);
  const AngularReconstruction r(faces.run.sim->quadrature(), faces.fluxes);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> value(0.0, 1.0);
  std::vector<double> psi(faces.ordinates * faces.cells);
  for (double& v : psi) v = value(random) * value(random);  // rough in angle: the limiter works
  r.ratios(psi.data(), faces.run.sim->refraction()->gradient(0), faces.cells, faces.targets, 2);
  std::size_t sloped = 0;
  for (std::size_t f = 0; f < faces.fluxes.size(); ++f)
    for (std::size_t c = 0; c < faces.cells; ++c) {
      const bool forward = faces.forward(f, c);
      const double m = faces.mu[2 * f * faces.cells + c];
      EXPECT_EQ(m, faces.mu[(2 * f + 1) * faces.cells + c]);
      const std::size_t up = forward ? faces.fluxes[f].from : faces.fluxes[f].to;
      const std::size_t across = forward ? faces.fluxes[f].to : faces.fluxes[f].from;
      const double L_up = psi[up * faces.cells + c], L_across = psi[across * faces.cells + c];
      const double face = m * L_up;
      EXPECT_GE(m, 0.0);
      EXPECT_LE(m, 3.0);
      EXPECT_GE(face, std::min(L_up, L_across) * (1.0 - 1e-14)) << f << " " << c;
      EXPECT_LE(face, std::max(L_up, L_across) * (1.0 + 1e-14)) << f << " " << c;
      sloped += m != 1.0;
    }
  EXPECT_GT(sloped, faces.fluxes.size() * faces.cells / 4);  // the reconstruction did something
}

TEST(AngularReconstruction, SmoothRadianceGetsSecondOrderFaceValues) {
  // L = exp(a . w): the face value mu L_up against L at the face's midpoint direction, on
  // two angular meshes; the first-order (upwind) value's error halves, this one's quarters.
  double error[2], upwind[2];
  for (int level = 0; level < 2; ++level) {
    Faces faces(8 << level, 16 << level);
    const auto& quad = faces.run.sim->quadrature();
    const AngularReconstruction r(quad, faces.fluxes);
    const glm::dvec3 a(0.8, 0.4, 0.3);
    std::vector<double> psi(faces.ordinates * faces.cells);
    for (std::size_t d = 0; d < faces.ordinates; ++d)
      for (std::size_t c = 0; c < faces.cells; ++c)
        psi[d * faces.cells + c] = std::exp(glm::dot(a, quad[d].omega));
    r.ratios(psi.data(), faces.run.sim->refraction()->gradient(0), faces.cells, faces.targets, 1);
    double e = 0.0, e1 = 0.0;
    const std::size_t c = 7;
    for (std::size_t f = 0; f < faces.fluxes.size(); ++f) {
      const auto& from = quad[faces.fluxes[f].from];
      const auto& to = quad[faces.fluxes[f].to];
      if (std::abs(from.mu) > 0.8) continue;  // the caps' faces: latitude there is coarse
      // The face's midpoint direction: on a phi face at phi_hi of `from`, on a mu face at mu_hi.
      const bool phi_face = from.mu == to.mu;
      const double mu = phi_face ? from.mu : from.mu_hi, phi = phi_face ? from.phi_hi : from.phi;
      const double s = std::sqrt(1.0 - mu * mu);
      const double exact = std::exp(a.x * s * std::cos(phi) + a.y * s * std::sin(phi) + a.z * mu);
      const bool forward = faces.forward(f, c);
      const double L_up =
          psi[(forward ? faces.fluxes[f].from : faces.fluxes[f].to) * faces.cells + c];
      e = std::max(e, std::abs(faces.mu[2 * f * faces.cells + c] * L_up / exact - 1.0));
      e1 = std::max(e1, std::abs(L_up / exact - 1.0));
    }
    error[level] = e;
    upwind[level] = e1;
  }
  std::printf("face values: reconstructed %.3e -> %.3e, upwind %.3e -> %.3e\n", error[0], error[1],
              upwind[0], upwind[1]);
  EXPECT_LT(error[1], 0.35 * error[0]);
  EXPECT_GT(upwind[1], 0.4 * upwind[0]);
  EXPECT_LT(error[1], 0.2 * upwind[1]);
}

}  // namespace
