// Cameras (solver/rays/camera.hpp): pixels against exact answers. Uniform media: the
// straight chord's (q / kappa)(1 - e^(-kappa S)) and a wall's radiance. Graded media:
// eta_view^2 B (1 - e^(-kappa S)) along curved rays whose lengths S come from an
// independent integration of the ray equation (scripts/reference/camera_rays.py), and
// the straight chords' S would fail the same check. Scattering: the light a slab
// reflects, integrated over the cameras' angles, against the solver's own outflow.
#include "solver/rays/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "solver/io/deck_reader.hpp"
#include "tests/support/deck_runner.hpp"

namespace {

using ordinate::CameraSpec;
using ordinate::Simulation;
using ordinate::rays::CameraImage;
using ordinate::rays::CameraScene;

CameraImage render(const Simulation& sim, const CameraSpec& cam, const std::vector<double>& bin_G) {
  return ordinate::rays::render(
      cam,
      CameraScene{sim.scene(), sim.grid(), sim.materials(), sim.bins(), sim.boundaries(), bin_G},
      2);
}

/// The straight chord of the line from `o` along unit `d` through the box, 0 if it misses.
double chord(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi,
             int dims) {
  double t0 = 0.0, t1 = 1e300;
  for (int a = 0; a < dims; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return 0.0;
      continue;
    }
    double a0 = (lo[a] - o[a]) / d[a], a1 = (hi[a] - o[a]) / d[a];
    if (a0 > a1) std::swap(a0, a1);
    t0 = std::max(t0, a0);
    t1 = std::min(t1, a1);
  }
  return t1 > t0 ? t1 - t0 : 0.0;
}

/// A perspective pixel's direction, restated from the convention docs/decks.md gives.
glm::dvec3 perspective_direction(const CameraSpec& c, int column, int row) {
  const glm::dvec3 right = glm::cross(c.look, c.up);
  const double half = std::tan(0.5 * c.fov * std::numbers::pi / 180.0);
  const double u = (column + 0.5) / c.pixels[0] - 0.5, v = (row + 0.5) / c.pixels[1] - 0.5;
  return glm::normalize(c.look + 2.0 * u * half * right +
                        2.0 * v * half * c.pixels[1] / c.pixels[0] * c.up);
}

TEST(Camera, UniformCubeSeenObliquelyIsTheExactChordIntegral) {
  const std::string deck = R"(
[grid]
cells = [10, 10, 10]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 1.0, 1.0]
[angles]
n_mu = 2
n_phi = 4
[[region]]
sigma_a = 2.0
source = 1.0
[output]
vtk = false
[[output.camera]]
projection = "perspective"
position = [2.5, -1.5, 2.0]
look = [-2.0, 2.0, -1.5]
fov = 50
pixels = [40, 30]
)";
  const auto run = ordinate::testing::run_deck_text(deck);
  const CameraSpec& cam = run.sim->scene().cameras.at(0);
  const CameraImage image =
      render(*run.sim, cam, run.sim->moments(run.result.moments, true).bin_incident_radiation);
  double worst = 0.0;
  int inside = 0;
  for (int row = 0; row < cam.pixels[1]; ++row)
    for (int column = 0; column < cam.pixels[0]; ++column) {
      const double S = chord(cam.position, perspective_direction(cam, column, row), glm::dvec3(0.0),
                             glm::dvec3(1.0), 3);
      const double exact = 0.5 * (1.0 - std::exp(-2.0 * S));
      const double got = image.total[static_cast<std::size_t>(row * cam.pixels[0] + column)];
      worst = std::max(worst, std::abs(got - exact));
      inside += S > 0.0 ? 1 : 0;
    }
  EXPECT_GT(inside, 300);
  EXPECT_GT(image.missed, 100u);
  EXPECT_LT(worst, 1e-9);
}

TEST(Camera, OrthographicCameraSeesAnIsotropicWallThroughAVoidAndNothingBeside) {
  // A void with an isotropic xmax wall of radiance 3 and an index of 1.5 everywhere:
  // L / eta^2 crosses unchanged, so every pixel on the domain shows the wall's 3.
  const std::string deck = R"(
[grid]
cells = [6, 6, 6]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 1.0, 1.0]
[angles]
n_mu = 2
n_phi = 4
[[region]]
sigma_a = 0.0
eta = 1.5
[boundary]
xmax = { isotropic = 3.0 }
[output]
vtk = false
[[output.camera]]
position = [-1.0, 0.5, 0.5]
look = [1.0, 0.0, 0.0]
width = 2.0
pixels = [8, 8]
)";
  const auto run = ordinate::testing::run_deck_text(deck);
  const CameraSpec& cam = run.sim->scene().cameras.at(0);
  const CameraImage image =
      render(*run.sim, cam, run.sim->moments(run.result.moments, true).bin_incident_radiation);
  // The middle 4 x 4 pixels look at the domain (width 2 over a unit face), the rest beside it.
  for (int row = 0; row < 8; ++row)
    for (int column = 0; column < 8; ++column) {
      const bool on = row >= 2 && row < 6 && column >= 2 && column < 6;
      EXPECT_NEAR(image.total[static_cast<std::size_t>(row * 8 + column)], on ? 3.0 : 0.0, 1e-12)
          << "pixel " << column << ", " << row;
    }
  EXPECT_EQ(image.missed, 48u);
}

TEST(Camera, CurvedRaysMatchTheIndependentlyTracedPathLengths) {
  const auto reference = nlohmann::json::parse(std::ifstream(
      ordinate::testing::source_path("tests/regression/decks/camera_rays_reference.json")));
  for (const auto& [key, c] : reference["cases"].items()) {
    const std::string deck = c["deck"].get<std::string>();
    // Emission only: the cameras need the materials, not a solve.
    const ordinate::Scene scene = ordinate::io::read_deck(ordinate::testing::source_path(deck));
    const Simulation sim(scene, 2);
    const CameraSpec* cam = nullptr;
    for (const CameraSpec& k : scene.cameras)
      if (k.name == c["camera"].get<std::string>()) cam = &k;
    ASSERT_NE(cam, nullptr) << key;
    const std::vector<double> no_scattering(sim.grid().cell_count(), 0.0);
    const CameraImage image = render(sim, *cam, no_scattering);
    const auto& m = sim.materials();
    const double kappa = m.sigma_a[0], B = m.source[0] / (kappa * m.eta[0] * m.eta[0]);
    const auto& pixels = c["pixels"];
    ASSERT_EQ(pixels.size(), image.total.size()) << key;
    double worst = 0.0, worst_straight = 0.0;
    for (std::size_t p = 0; p < pixels.size(); ++p) {
      if (pixels[p].is_null()) {
        EXPECT_EQ(image.total[p], 0.0) << key << " pixel " << p;
        continue;
      }
      const double S = pixels[p]["S"].get<double>(), eta = pixels[p]["eta_view"].get<double>();
      const double exact = eta * eta * B * (1.0 - std::exp(-kappa * S));
      worst = std::max(worst, std::abs(image.total[p] / exact - 1.0));
      // The same pixel along a straight chord: what a camera without refraction shows.
      const int column = static_cast<int>(p) % cam->pixels[0],
                row = static_cast<int>(p) / cam->pixels[0];
      glm::dvec3 origin = cam->position, d = cam->look;
      if (cam->perspective) {
        d = perspective_direction(*cam, column, row);
      } else {
        const glm::dvec3 right = glm::cross(cam->look, cam->up);
        const double u = (column + 0.5) / cam->pixels[0] - 0.5,
                     v = (row + 0.5) / cam->pixels[1] - 0.5;
        origin +=
            u * cam->width * right + v * cam->width * cam->pixels[1] / cam->pixels[0] * cam->up;
      }
      glm::dvec3 lo, hi;
      for (int a = 0; a < 3; ++a) lo[a] = scene.lower[a], hi[a] = scene.upper[a];
      const double straight = chord(origin, d, lo, hi, scene.dimension);
      worst_straight = std::max(
          worst_straight,
          std::abs((1.0 - std::exp(-kappa * straight)) / (1.0 - std::exp(-kappa * S)) - 1.0));
    }
    std::printf("%s: %zu pixels, worst relative error %.2e (straight chords: %.2e)\n", key.c_str(),
                pixels.size(), worst, worst_straight);
    EXPECT_LT(worst, 1e-4) << key;
    EXPECT_GT(worst_straight, 1e-2) << key << ": the check would not tell straight rays apart";
  }
}

TEST(Camera, ASlabsReflectionIntegratedOverTheCamerasAnglesIsTheSolversOutflow) {
  // A pure scatterer of unit optical thickness lit by an isotropic xmin wall: all the
  // light leaving through xmin is in-scattered, so a camera without the in-scatter would
  // see nothing. Cameras of one pixel outside xmin at 16 Gauss-Legendre angles give the
  // reflected current 2 pi int_0^1 L(mu) mu dmu, which must be the solver's outflow.
  const std::string deck = R"(
[grid]
cells = [200]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 16
n_phi = 4
polar_axis = "x"
[[region]]
sigma_s = 1.0
[boundary]
xmin = { isotropic = 1.0 }
[solver]
scheme = "diamond"
tolerance = 1e-10
[output]
vtk = false
)";
  const auto run = ordinate::testing::run_deck_text(deck);
  const std::vector<double> G = run.sim->moments(run.result.moments, true).bin_incident_radiation;
  // Gauss-Legendre on (0, 1), 16 points, from the three-term recurrence and Newton.
  const int n = 16;
  double current = 0.0;
  for (int i = 1; i <= n; ++i) {
    double x = std::cos(std::numbers::pi * (i - 0.25) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1, p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-15) break;
    }
    const double mu = 0.5 * (x + 1.0), weight = 1.0 / ((1.0 - x * x) * dp * dp);  // on (0, 1)
    CameraSpec cam;
    cam.name = "angle";
    cam.position = {-0.5, 0.0, 0.0};
    cam.look = {mu, std::sqrt(1.0 - mu * mu), 0.0};
    cam.up = {0.0, 0.0, 1.0};
    cam.width = 1e-3;
    cam.pixels = {1, 1};
    const CameraImage image = render(*run.sim, cam, G);
    current += 2.0 * std::numbers::pi * weight * image.total[0] * mu;
  }
  const double outflow = run.balance.outflow[0];
  std::printf("reflected current: cameras %.6f, solver's outflow %.6f\n", current, outflow);
  EXPECT_GT(outflow, 0.5);  // about 0.57 of the pi that comes in
  EXPECT_NEAR(current / outflow, 1.0, 0.01);
}

}  // namespace
