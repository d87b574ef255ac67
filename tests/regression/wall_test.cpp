// Walls: the exact flux an isotropic or thermal wall sends in (pi L on any quadrature),
// grey walls that emit e B and reflect (1 - e) J diffusely, and the closed forms they
// must reproduce.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "solver/core/wall_fluxes.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/problem/planck.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;
using ordinate::testing::run_deck_text;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kStefanBoltzmann = 5.670374419e-8;  // W m^-2 K^-4 (CODATA 2018)

std::string plates(double t1, const std::string& e1, double t2, const std::string& e2) {
  return R"(
[problem]
units = "si"
[grid]
cells = [10]
lower = [0.0]
upper = [1.0]
[angles]
n_phi = 4
polar_axis = "x"
[frequency]
min = 1e11
max = 1e15
bins = 60
spacing = "log"
[[region]]
sigma_a = 0.0
[boundary]
xmin = { temperature = )" +
         std::to_string(t1) + ", emissivity = " + e1 +
         " }\nxmax = { temperature = " + std::to_string(t2) + ", emissivity = " + e2 +
         " }\n[solver]\ntolerance = 1e-11\n";
}

/// The net flux from xmin to xmax of a run: what xmin sends in less what comes back.
double net_flux(const ordinate::testing::DeckRun& run) {
  return run.balance.inflow[0] - run.balance.outflow[0];
}

TEST(Walls, GreyPlatesExchangeTheClosedFormOnAnyQuadrature) {
  // Two grey plates across a void: q = sigma (T1^4 - T2^4) / (1/e1 + 1/e2 - 1). The
  // 1e11-1e15 Hz bins hold all but ~1e-6 of both plates' emission; without the exact
  // wall flux the answer is off by the quadrature's pi / Q - 1 (1.2 % at n_mu = 8).
  const double t1 = 1000.0, t2 = 500.0, e1 = 0.8, e2 = 0.3;
  const double exact =
      kStefanBoltzmann * (std::pow(t1, 4) - std::pow(t2, 4)) / (1 / e1 + 1 / e2 - 1);
  for (int n_mu : {2, 8, 16}) {
    const auto run =
        run_deck_text(plates(t1, "0.8", t2, "0.3"), {"angles.n_mu=" + std::to_string(n_mu)});
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    EXPECT_NEAR(net_flux(run) / exact, 1.0, 2e-5) << "n_mu = " << n_mu;
    // What one plate loses the other gains.
    EXPECT_NEAR(run.balance.outflow[1] - run.balance.inflow[1], net_flux(run), 1e-9 * exact);
  }
  const auto quadrature =
      run_deck_text(plates(t1, "0.8", t2, "0.3"), {"angles.inflow_flux=quadrature"});
  EXPECT_GT(std::abs(net_flux(quadrature) / exact - 1.0), 5e-3);  // the error the scaling removes
}

TEST(Walls, PerBinEmissivityExchangesBinByBin) {
  // A spectrally selective plate: e per bin, each bin exchanging pi (B1 - B2) / (1/e1 +
  // 1/e2 - 1) on its own (elastic, no medium).
  std::string e1 = "[", e2 = "[";
  for (int g = 0; g < 60; ++g) {
    e1 += std::string(g ? ", " : "") + std::to_string(0.2 + 0.01 * g);
    e2 += std::string(g ? ", " : "") + std::to_string(g < 30 ? 0.9 : 0.1);
  }
  const auto run = run_deck_text(plates(1200.0, e1 + "]", 300.0, e2 + "]"));
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const auto& bins = run.sim->bins();
  double exact = 0.0;
  for (std::size_t g = 0; g < bins.count(); ++g) {
    const double a = 0.2 + 0.01 * static_cast<double>(g), b = g < 30 ? 0.9 : 0.1;
    exact += kPi *
             (planck_bin(bins.edges[g], bins.edges[g + 1], 1200.0, Units::si) -
              planck_bin(bins.edges[g], bins.edges[g + 1], 300.0, Units::si)) /
             (1 / a + 1 / b - 1);
  }
  EXPECT_NEAR(net_flux(run) / exact, 1.0, 1e-9);
}

TEST(Walls, IsotropicInflowIsExactlyPiOnEveryFace) {
  // Unit isotropic radiance into a void box from every face: each face brings exactly pi
  // per unit area, in 1D (also with the polar axis along z, where Q is 11 % off at
  // n_phi = 4), 2D and 3D.
  struct Case {
    const char* grid;
    const char* walls;
    const char* angles;
  } cases[] = {
      {"cells = [4]\nlower = [0]\nupper = [1]",
       "xmin = { isotropic = 1 }\nxmax = { isotropic = 1 }", "n_mu = 8\nn_phi = 4"},
      {"cells = [4]\nlower = [0]\nupper = [1]",
       "xmin = { isotropic = 1 }\nxmax = { isotropic = 1 }",
       "n_mu = 6\nn_phi = 8\npolar_axis = \"x\""},
      {"cells = [4, 3]\nlower = [0, 0]\nupper = [1, 1]",
       "xmin = { isotropic = 1 }\nxmax = { isotropic = 1 }\nymin = { isotropic = 1 }\nymax = { "
       "isotropic = 1 }",
       "n_mu = 4\nn_phi = 12"},
      {"cells = [3, 3, 3]\nlower = [0, 0, 0]\nupper = [1, 1, 1]",
       "xmin = { isotropic = 1 }\nxmax = { isotropic = 1 }\nymin = { isotropic = 1 }\nymax = { "
       "isotropic = 1 }\nzmin = { isotropic = 1 }\nzmax = { isotropic = 1 }",
       "n_mu = 8\nn_phi = 8"},
  };
  for (const Case& c : cases) {
    const auto run = run_deck_text(std::string("[grid]\n") + c.grid + "\n[angles]\n" + c.angles +
                                   "\n[[region]]\nsigma_a = 0.5\n[boundary]\n" + c.walls +
                                   "\n[solver]\nfirst_collision = \"off\"\n");
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    for (int f = 0; f < 2 * run.sim->grid().dimension(); ++f)
      EXPECT_NEAR(run.balance.inflow[f], kPi, 1e-12) << c.grid << " face " << f;
  }
}

TEST(Walls, GreyEnclosureAtTheMediumsTemperatureStaysInEquilibrium) {
  // Grey walls at the medium's temperature, with the quadrature's own wall flux: emission
  // e Q B plus the reflection (1 - e) J with J = Q B is Q B again, so L = B holds to
  // round-off; a reflection that lost or made photons would show.
  const auto run = run_deck_text(R"(
[grid]
cells = [6, 5]
lower = [0, 0]
upper = [1, 2]
[angles]
inflow_flux = "quadrature"
n_mu = 4
n_phi = 8
[[region]]
sigma_a = "0.2 + x"
sigma_s = 0.5
temperature = 1.5
[boundary]
xmin = { temperature = 1.5, emissivity = 0.3 }
xmax = { temperature = 1.5, emissivity = 0.0 }
ymin = { temperature = 1.5, emissivity = 0.7 }
ymax = { temperature = 1.5 }
[solver]
tolerance = 1e-13
max_iterations = 400
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const double b = planck_bin(0.5, 1.5, 1.5, Units::natural);
  for (double g : run.moments.incident_radiation) EXPECT_NEAR(g / (4 * kPi * b), 1.0, 1e-10);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-10);
}

TEST(Walls, WhiteDiffuseReflectorReturnsTheTransmittedFluxDiffusely) {
  // Isotropic L = 1 onto an absorbing slab (tau = 1) backed by a white diffuse wall
  // (T = 0, e = 0): the slab passes pi t, the wall returns all of it isotropically, and the
  // slab passes the fraction t of that back out: outflow(xmin) = pi t^2, with t the
  // discrete transmission sum w mu e^(-tau/mu) / sum w mu over mu > 0 (-> 2 E_3(1)).
  const auto run = run_deck_text(R"(
[grid]
cells = [400]
lower = [0]
upper = [1]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
[boundary]
xmin = { isotropic = 1.0 }
xmax = { temperature = 0.0, emissivity = 0.0 }
[solver]
scheme = "diamond"
tolerance = 1e-12
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  double in = 0.0, out = 0.0;
  for (const auto& o : run.sim->quadrature().ordinates())
    if (o.omega.x > 0)
      in += o.weight * o.omega.x, out += o.weight * o.omega.x * std::exp(-1 / o.omega.x);
  const double t = out / in;
  EXPECT_NEAR(run.balance.inflow[0], kPi, 1e-12);
  EXPECT_NEAR(run.balance.outflow[0] / (kPi * t * t), 1.0, 1e-5);
  EXPECT_NEAR(run.balance.inflow[1], run.balance.outflow[1], 1e-12);  // white: all returned
  EXPECT_NEAR(run.balance.outflow[0] / kPi, std::pow(2 * 0.1096919672, 2),
              2e-3);  // 2 E_3(1), scipy expn
}

TEST(Walls, EmissivityBelongsToAThermalWallInRange) {
  const std::string base = "[grid]\ncells = [4]\nlower = [0]\nupper = [1]\n[boundary]\n";
  auto message = [&](const std::string& wall) {
    try {
      io::read_deck(ordinate::testing::write_temp_deck(base + "xmin = " + wall + "\n"));
    } catch (const io::DeckError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(
      message("{ isotropic = 1, emissivity = 0.5 }").find("belongs to a wall with a temperature"),
      std::string::npos);
  EXPECT_NE(message("{ temperature = 1, emissivity = 1.5 }").find("must lie in [0, 1]"),
            std::string::npos);
  EXPECT_NE(message("{ temperature = 1, emissivity = [0.5, 0.5] }").find("one per frequency bin"),
            std::string::npos);
  EXPECT_NE(message("{ temperature = 1, emissivity = 0.5 }").find("accepted"), std::string::npos);
}

TEST(Walls, WallMapsCarryTheGreyPlatesExchangeInEveryFaceCell) {
  // The grey plates in 2D, laterally infinite by reflective y faces: every face cell of
  // the plates' maps carries the closed-form net flux and emits e sigma T^4; the maps'
  // totals are the balance's.
  std::string deck = plates(1000.0, "0.8", 500.0, "0.3");
  deck.replace(deck.find("cells = [10]"), 12, "cells = [6, 4]");
  deck.replace(deck.find("lower = [0.0]"), 13, "lower = [0.0, 0.0]");
  deck.replace(deck.find("upper = [1.0]"), 13, "upper = [1.0, 2.0]");
  deck.replace(
      deck.find("[solver]"), 8,
      "ymin = \"reflective\"\nymax = \"reflective\"\n[output]\nwall_maps = true\n[solver]");
  deck.replace(deck.find("n_phi = 4\npolar_axis = \"x\""), 26, "n_mu = 4\nn_phi = 8");
  const auto run = run_deck_text(deck);
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const auto maps = wall_maps(run.result, run.sim->grid(), run.sim->boundaries(), 60);
  ASSERT_EQ(maps.size(), 4u);
  const double q =
      kStefanBoltzmann * (std::pow(1000.0, 4) - std::pow(500.0, 4)) / (1 / 0.8 + 1 / 0.3 - 1);
  for (const WallMap& m : maps) {
    ASSERT_EQ(m.incident.size(), 4u * (m.face < 2) + 6u * (m.face >= 2));
    for (std::size_t i = 0; i < m.incident.size(); ++i) {
      if (m.face == 0) {
        EXPECT_NEAR(m.net(i) / -q, 1.0, 2e-5);
        EXPECT_NEAR(m.emitted[i] / (0.8 * kStefanBoltzmann * 1e12), 1.0, 2e-5);
        EXPECT_NEAR(m.centres[i].x, 0.0, 0.0);
        EXPECT_NEAR(m.centres[i].y, 0.25 + 0.5 * static_cast<double>(i), 1e-12);
      } else if (m.face == 1) {
        EXPECT_NEAR(m.net(i) / q, 1.0, 2e-5);
        EXPECT_NEAR(m.emitted[i] / (0.3 * kStefanBoltzmann * 625e8), 1.0, 2e-5);
      } else {  // a mirror absorbs nothing and emits nothing
        EXPECT_NEAR(m.net(i), 0.0, 1e-9 * q);
        EXPECT_NEAR(m.emitted[i], 0.0, 1e-9 * q);
      }
    }
    EXPECT_NEAR(m.total(m.incident), run.balance.outflow[static_cast<std::size_t>(m.face)],
                1e-9 * q);
    EXPECT_NEAR(m.total(m.leaving), run.balance.inflow[static_cast<std::size_t>(m.face)], 1e-9 * q);
  }
}

TEST(Walls, ValuesAlongAFaceBringTheirIntegral) {
  // Expressions along a face, evaluated at its face cells' centres: a linear radiance and
  // a linear beam flux bring their exact integrals (the midpoint rule is exact for them),
  // pi int (1 + x) dx = 1.5 pi and int 2 y dy = 4; a temperature along a face brings the
  // sum of pi B(T) over its face cells, each B over each bin.
  const auto run = run_deck_text(R"(
[grid]
cells = [8, 6]
lower = [0, 0]
upper = [1, 2]
[frequency]
min = 0.2
max = 30
bins = 5
spacing = "log"
[[region]]
sigma_a = 0.0
[boundary]
ymin = { isotropic = "1 + x" }
ymax = { temperature = "1 + x * x" }
xmin = { beam = { direction = [1, 0, 0], flux = "2 * y" } }
[solver]
first_collision = "off"
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const auto& bins = run.sim->bins();
  double width = 0.0;
  for (std::size_t g = 0; g < bins.count(); ++g) width += bins.width(g);
  EXPECT_NEAR(run.balance.inflow[2], 1.5 * kPi * width, 1e-12);
  EXPECT_NEAR(run.balance.inflow[0], 4.0 * width, 1e-12);
  double thermal = 0.0;
  for (int i = 0; i < 8; ++i) {
    const double x = (i + 0.5) / 8, t = 1 + x * x;
    for (std::size_t g = 0; g < bins.count(); ++g)
      thermal += kPi * planck_bin(bins.edges[g], bins.edges[g + 1], t, Units::natural) / 8;
  }
  EXPECT_NEAR(run.balance.inflow[3] / thermal, 1.0, 1e-12);
}

TEST(Walls, ValuesAlongAFaceAreCheckedWhereTheyAreUsed) {
  const std::string base =
      "[grid]\ncells = [4, 4]\nlower = [0, 0]\nupper = [1, 1]\n[[region]]\nsigma_a = 1.0\n"
      "[boundary]\n";
  auto message = [&](const std::string& wall) {
    try {
      run_deck_text(base + "ymin = " + wall + "\n");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("{ isotropic = \"1 - 2 * x\" }").find("must be finite and >= 0"),
            std::string::npos);
  EXPECT_NE(message("{ temperature = \"nu\" }").find("may not depend on nu"), std::string::npos);
  EXPECT_NE(message("{ isotropic = \"1 + ox\" }"), "accepted");
  EXPECT_EQ(message("{ isotropic = \"1 + x\" }"), "accepted");
}

}  // namespace
