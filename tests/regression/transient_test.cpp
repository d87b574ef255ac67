// Transient runs: exact decay in an infinite medium measures the order in time of
// backward Euler (1) and BDF2 (2); the photon balance closes with its storage term.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "solver/core/time_stepper.hpp"
#include "solver/io/deck_reader.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;

namespace {

const char* kDecay = R"(
[problem]
mode = "transient"
[grid]
cells = [4]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
[[region]]
sigma_a = 1.0
sigma_s = 0.5
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 1.0
step = 0.1
initial = 1.0
[solver]
tolerance = 1e-13
)";

struct FinalState {
  double g;
  double worst_imbalance;
  int steps;
};

FinalState run_transient(const std::string& toml, const std::vector<std::string>& overrides) {
  const std::string path = ordinate::testing::write_temp_deck(toml);
  Simulation sim(io::read_deck(path, overrides), 2);
  TimeStepper stepper(sim);
  FinalState state{0.0, 0.0, 0};
  stepper.run([&](const StepReport& r) {
    EXPECT_TRUE(r.result.converged) << r.result.diagnosis;
    state.g = r.result.moments[kG];
    state.worst_imbalance =
        std::max(state.worst_imbalance, std::abs(r.balance.relative_imbalance()));
    state.steps = r.step;
  });
  return state;
}

class DecayOrder : public ::testing::TestWithParam<std::pair<const char*, double>> {};

TEST_P(DecayOrder, MatchesTheScheme) {
  // Uniform infinite medium: G(t) = 4 pi exp(-sigma_a c t); scattering only redistributes.
  const double exact = 4.0 * std::numbers::pi * std::exp(-1.0);
  double errors[3];
  for (int level = 0; level < 3; ++level) {
    const double dt = 0.1 / (1 << level);
    const auto s = run_transient(kDecay, {std::string("time.scheme=") + GetParam().first,
                                          "time.step=" + std::to_string(dt)});
    EXPECT_EQ(s.steps, 10 << level);
    EXPECT_LT(s.worst_imbalance, 1e-11);
    errors[level] = std::abs(s.g - exact) / exact;
  }
  const double order = std::log2(errors[1] / errors[2]);
  std::printf("%s: errors %.3e %.3e %.3e, order %.3f\n", GetParam().first, errors[0], errors[1],
              errors[2], order);
  EXPECT_NEAR(order, GetParam().second, 0.15);
}

INSTANTIATE_TEST_SUITE_P(Schemes, DecayOrder,
                         ::testing::Values(std::make_pair("backward_euler", 1.0),
                                           std::make_pair("bdf2", 2.0)));

TEST(Transient, StepsFarBeyondTheCourantLimitStayPositiveAndReachSteadyState) {
  // dt = 100 h / c: implicit steps stay positive and land on the steady answer.
  const auto s = run_transient(R"(
[problem]
mode = "transient"
[grid]
cells = [50]
lower = [0.0]
upper = [5.0]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 2.0
sigma_s = 1.0
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 100.0
cfl = 100.0
[solver]
tolerance = 1e-12
)",
                               {});
  EXPECT_EQ(s.steps, 10);
  EXPECT_GT(s.g, 0.0);
  EXPECT_NEAR(s.g, 4.0 * std::numbers::pi * 1.0 / 2.0, 1e-9);
  EXPECT_LT(s.worst_imbalance, 1e-10);
}

TEST(Transient, DeckRulesForTime) {
  const std::string base = "[grid]\ncells = [4]\nlower = [0.0]\nupper = [1.0]\n";
  auto error = [&](const std::string& extra) {
    try {
      io::read_deck(ordinate::testing::write_temp_deck(base + extra));
    } catch (const io::DeckError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(
      error("[time]\nend = 1.0\nstep = 0.1\n").find("only transient problems have a [time] table"),
      std::string::npos);
  EXPECT_NE(error("[problem]\nmode = \"transient\"\n").find("needs a [time] table"),
            std::string::npos);
  EXPECT_NE(error("[problem]\nmode = \"transient\"\n[time]\nend = 1.0\n")
                .find("exactly one of 'step' and 'cfl'"),
            std::string::npos);
  EXPECT_NE(
      error("[problem]\nmode = \"transient\"\n[time]\nend = 1.0\nstep = 0.1\nscheme = \"rk4\"\n")
          .find("key 'time.scheme': \"rk4\" is not one of"),
      std::string::npos);
}

}  // namespace

namespace {

TEST(Transient, InelasticScatteringConservesPhotonsAndMovesEnergyAsTheMatrixSays) {
  // Closed reflective box, no absorption, photons start in bin 0 (nu = 1) and scatter
  // into bin 1 (nu = 3) with probability 0.3. Backward Euler on the uniform photon
  // densities n: (n1 - n0)/dt = -s n1 + s P^T n1 (c = 1, s = sigma_s).
  const std::string deck = R"(
[problem]
mode = "transient"
[grid]
cells = [3]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 4
n_phi = 4
[frequency]
edges = [0.5, 1.5, 2.5, 3.5]
redistribution = [[0.7, 0.0, 0.3], [0.0, 1.0, 0.0], [0.2, 0.0, 0.8]]
[[region]]
sigma_s = 2.0
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 0.25
step = 0.25
initial = "nu < 1.5 ? 1 : 0"
[solver]
tolerance = 1e-13
)";
  const std::string path = ordinate::testing::write_temp_deck(deck);
  Simulation sim(io::read_deck(path), 2);
  const double n0 = 4.0 * std::numbers::pi * 1.0 / 1.0;  // G / nu of bin 0 at t = 0
  // Solve [(1 + s dt) I - s dt P^T] n1 = n0 for bins 0 and 2 (bin 1 stays empty).
  const double s = 2.0, dt = 0.25, a = 1 + s * dt;
  const double m00 = a - s * dt * 0.7, m02 = -s * dt * 0.2, m20 = -s * dt * 0.3,
               m22 = a - s * dt * 0.8;
  const double det = m00 * m22 - m02 * m20;
  const double x0 = m22 * n0 / det, x2 = -m20 * n0 / det;
  TimeStepper stepper(sim);
  stepper.run([&](const StepReport& r) {
    ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
    const MomentFields m = sim.moments(r.result.moments);
    for (std::size_t c = 0; c < m.cells; ++c) {
      EXPECT_NEAR(m.photon_density[c], n0, 1e-11 * n0);  // photons conserved (h = c = 1)
      EXPECT_NEAR(m.energy_density[c], x0 * 1.0 + x2 * 3.0, 1e-10 * n0);  // energy moved up
    }
  });
}

}  // namespace

namespace {

TEST(Transient, DispersivePulseBinsTravelAtTheirGroupSpeedsExactly) {
  Simulation sim(
      io::read_deck(ordinate::testing::source_path("examples/benchmarks/dispersive_pulse.toml")),
      2);
  const auto& m = sim.materials();
  ASSERT_TRUE(m.dispersive());
  const auto& quad = sim.quadrature();
  double w = 0.0, wmu = 0.0;  // the lit directions: mu > 0.5
  for (const auto& o : quad.ordinates())
    if (o.mu > 0.5) w += o.weight, wmu += o.weight * o.mu;
  const auto& grid = sim.grid();
  const std::size_t nc = grid.cell_count(), nb = sim.bins().count();
  auto centroids = [&](const std::vector<double>& raw) {
    std::vector<double> x(nb);
    for (std::size_t g = 0; g < nb; ++g) {
      double sum = 0.0, first = 0.0;
      for (std::size_t c = 0; c < nc; ++c) {
        const double gval = raw[(g * nc + c) * kOutputMoments + kG];
        sum += gval;
        first += gval * grid.cell_center(c, 0, 0).x;
      }
      x[g] = first / sum;
    }
    return x;
  };
  TimeStepper stepper(sim);
  const std::vector<double> x0 = centroids(stepper.initial_moments());
  double t_end = 0.0;
  std::vector<double> x1;
  stepper.run([&](const StepReport& r) {
    t_end = r.time;
    x1 = centroids(r.result.moments);
  });
  for (std::size_t g = 0; g < nb; ++g) {
    const double nu = sim.bins().center(g), n_group = 1.0 + 0.2 * nu;
    EXPECT_NEAR(m.group_index[g * nc], n_group, 1e-8);
    const double expected = x0[g] + t_end / n_group * wmu / w;
    std::printf("bin %zu: n_g %.4f, centroid %.12f, expected %.12f\n", g, m.group_index[g * nc],
                x1[g], expected);
    EXPECT_NEAR(x1[g], x0[g] + t_end / m.group_index[g * nc] * wmu / w, 1e-10);
    EXPECT_NEAR(x1[g], expected, 1e-6);  // the numerical group index is a central difference
  }
}

}  // namespace

namespace {

TEST(Transient, TimeRefractionConservesPhotonsAndScalesEnergyAsOneOverEta) {
  Simulation sim(
      io::read_deck(ordinate::testing::source_path("examples/benchmarks/time_refraction.toml")), 2);
  TimeStepper stepper(sim);
  const auto photons = [&](const std::vector<double>& raw) {
    return sim.moments(raw).photon_density[0];
  };
  const auto energy = [&](const std::vector<double>& raw) {
    return sim.moments(raw).energy_density[0];
  };
  const auto mean_nu = [&](const std::vector<double>& raw) {
    const MomentFields m = sim.moments(raw);
    return m.energy_density[0] / m.photon_density[0];  // h = 1
  };
  const std::vector<double> initial = stepper.initial_moments();
  const double n0 = photons(initial), e0 = energy(initial), nu0 = mean_nu(initial);
  double n_previous = n0, leaked = 0.0, t_last = 0.0;
  std::vector<double> last;
  stepper.run([&](const StepReport& r) {
    ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
    EXPECT_LT(std::abs(r.balance.relative_imbalance()), 1e-10);
    // Photons: only what shifts past the lowest edge (bin 0's photons, h nu_0) leaves.
    const double n = photons(r.result.moments);
    const double leak = stepper.step_length() * r.balance.frequency_leakage / sim.bins().center(0);
    EXPECT_NEAR(n, n_previous - leak, 1e-11 * n0);
    leaked += leak;
    n_previous = n;
    last = r.result.moments;
    t_last = r.time;
  });
  const double eta = 1.0 + t_last;
  std::printf(
      "photons %.15g -> %.15g (leaked %.3e), energy ratio %.5f, mean nu ratio %.5f, 1/eta %.5f\n",
      n0, photons(last), leaked, energy(last) / e0, mean_nu(last) / nu0, 1.0 / eta);
  EXPECT_LT(leaked, 1e-3 * n0);
  // Backward Euler's first-order time error on nu' = -nu d ln(eta)/dt, 40 steps: ~1%.
  EXPECT_NEAR(energy(last) / e0, 1.0 / eta, 0.02 / eta);
  EXPECT_NEAR(mean_nu(last) / nu0, 1.0 / eta, 0.02 / eta);
  // The spectrum stays Planck at T0 / eta: the spectral radiance peaks at 2.821 T0 / eta
  // (the initial peak at 2.821 T0 moves down by the factor eta), within a bin.
  const MomentFields m = sim.moments(last);
  const auto& bins = sim.bins();
  std::size_t peak = 0;
  for (std::size_t g = 0; g < bins.count(); ++g)
    if (m.bin_incident_radiation[g] / bins.width(g) >
        m.bin_incident_radiation[peak] / bins.width(peak))
      peak = g;
  const double ratio = bins.edges[1] / bins.edges[0];
  EXPECT_GT(bins.edges[peak + 1] * ratio, 2.821 / eta);
  EXPECT_LT(bins.edges[peak] / ratio, 2.821 / eta);
}

TEST(Transient, TimeRefractionEnergyErrorHasTheTimeSchemesOrder) {
  // The energy at t = 1 for steps 0.05 ... 0.00625: the differences between successive
  // steps remove the step-independent frequency error, and their ratios give the order of
  // the time error: 1 for backward Euler, 2 for BDF2.
  for (const auto& [scheme, expected] :
       {std::pair{"backward_euler", 1.0}, std::pair{"bdf2", 2.0}}) {
    std::vector<double> energies;
    for (double step : {0.05, 0.025, 0.0125, 0.00625}) {
      Simulation sim(
          io::read_deck(ordinate::testing::source_path("examples/benchmarks/time_refraction.toml"),
                        {"time.step=" + std::to_string(step), std::string("time.scheme=") + scheme,
                         "frequency.bins=24", "output.vtk=false"}),
          2);
      TimeStepper stepper(sim);
      std::vector<double> last;
      stepper.run([&](const StepReport& r) {
        ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
        last = r.result.moments;
      });
      energies.push_back(sim.moments(last).energy_density[0]);
    }
    for (std::size_t k = 2; k < energies.size(); ++k) {
      const double order =
          std::log2((energies[k - 2] - energies[k - 1]) / (energies[k - 1] - energies[k]));
      std::printf("%s: energy %.10g, observed order in the time step %.3f\n", scheme, energies[k],
                  order);
      EXPECT_NEAR(order, expected, 0.1) << scheme;
    }
  }
}

TEST(Transient, BinsSweptInTurnGiveTheSameShiftAsLaggedBins) {
  // An infinite medium two ways: one cell (bins small enough to sweep together, the
  // shift's inflow from the last sweep) and a 2D reflective box of 64^2 cells (bins swept
  // from the top down, each taking this sweep's psi of the bin above). Same spectrum,
  // fewer sweeps in turn. The tolerance is relative to the largest G and the smallest
  // bins are 2e-4 of it: 1e-13 converges each bin to 1e-9 of itself.
  const std::vector<std::string> common = {"time.end=0.25", "frequency.bins=24",
                                           "solver.tolerance=1e-13"};
  auto last_step = [&](std::vector<std::string> set) {
    set.insert(set.end(), common.begin(), common.end());
    Simulation sim(
        io::read_deck(ordinate::testing::source_path("examples/benchmarks/time_refraction.toml"),
                      set),
        2);
    TimeStepper stepper(sim);
    std::vector<double> spectrum;
    int sweeps = 0;
    stepper.run([&](const StepReport& r) {
      EXPECT_TRUE(r.result.converged) << r.result.diagnosis;
      EXPECT_LT(std::abs(r.balance.relative_imbalance()), 1e-10);
      const std::vector<double> g =
          sim.moments(r.result.moments).bin_incident_radiation;  // [bin][cell]
      const std::size_t nc = sim.grid().cell_count();
      spectrum.clear();
      for (std::size_t bin = 0; bin < sim.bins().count(); ++bin) spectrum.push_back(g[bin * nc]);
      sweeps = r.result.sweeps;
    });
    return std::pair{spectrum, sweeps};
  };
  const auto [lagged, lagged_sweeps] = last_step({});
  const auto [in_turn, turn_sweeps] = last_step(
      {"grid.cells=[64,64]", "grid.lower=[0,0]", "grid.upper=[1,1]", "boundary.ymin=\"reflective\"",
       "boundary.ymax=\"reflective\"", "output.probes=[[0.5,0.5]]", "output.vtk=false"});
  for (std::size_t g = 0; g < lagged.size(); ++g)
    EXPECT_NEAR(in_turn[g], lagged[g], 1e-9 * lagged[g] + 1e-300);
  std::printf("sweeps in the last step: lagged bins %d, bins in turn %d\n", lagged_sweeps,
              turn_sweeps);
  EXPECT_LT(turn_sweeps, lagged_sweeps);
}

}  // namespace

namespace {

TEST(Transient, TimeDependentSourceFollowsTheBackwardEulerRecurrence) {
  // Infinite medium, sigma_a = 1, source t: G^{n+1} (1 + dt) = G^n + 4 pi dt t_{n+1}.
  const std::string path = ordinate::testing::write_temp_deck(R"(
[problem]
mode = "transient"
[grid]
cells = [2]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 2
n_phi = 4
[[region]]
sigma_a = 1.0
source = "t"
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 1.0
step = 0.1
[solver]
tolerance = 1e-14
)");
  Simulation sim(io::read_deck(path), 1);
  TimeStepper stepper(sim);
  double g = 0.0;
  stepper.run([&](const StepReport& r) {
    g = (g + 4.0 * std::numbers::pi * 0.1 * r.time) / 1.1;
    EXPECT_NEAR(r.result.moments[kG], g, 1e-12 * g) << "t = " << r.time;
  });
}

}  // namespace

namespace {

TEST(Transient, DirectionDependentScatteringConservesPhotonsInAClosedBox) {
  // sigma_s(omega) = 1 + 0.8 ox^2, no absorption, reflective walls: photons only change
  // direction, so the count stays fixed while the radiance turns anisotropic.
  const std::string path = ordinate::testing::write_temp_deck(R"(
[problem]
mode = "transient"
[grid]
cells = [3, 3]
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_s = "1 + 0.8 * ox^2"
[boundary]
xmin = "reflective"
xmax = "reflective"
ymin = "reflective"
ymax = "reflective"
[time]
end = 1.0
step = 0.1
initial = "1 + 0.5 * oy"
[solver]
tolerance = 1e-13
)");
  Simulation sim(io::read_deck(path), 2);
  ASSERT_FALSE(sim.materials().sigma_s_angular.empty());
  TimeStepper stepper(sim);
  // The initial net flux in +y moves photons toward ymax: only the total is conserved.
  auto total = [&](const std::vector<double>& raw) {
    double sum = 0.0;
    for (double n : sim.moments(raw).photon_density) sum += n;
    return sum;
  };
  const double n0 = total(stepper.initial_moments());
  stepper.run([&](const StepReport& r) {
    ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
    EXPECT_NEAR(total(r.result.moments), n0, 1e-11 * n0);
    EXPECT_LT(std::abs(r.balance.relative_imbalance()), 1e-10);
  });
}

TEST(Transient, DirectionDependentScatteringIsRefusedWithAnAnisotropicPhase) {
  const std::string path = ordinate::testing::write_temp_deck(R"(
[grid]
cells = [3]
lower = [0.0]
upper = [1.0]
[[region]]
sigma_s = "1 + ox"
phase = { henyey_greenstein = 0.3 }
)");
  try {
    io::read_deck(path);
    FAIL() << "accepted";
  } catch (const io::DeckError& e) {
    EXPECT_NE(std::string(e.what()).find("isotropic, elastic phase only"), std::string::npos)
        << e.what();
  }
}

}  // namespace
