// Transient runs: exact decay in an infinite medium measures the order in time of
// backward Euler (1) and BDF2 (2); the photon balance closes with its storage term.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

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
    state.worst_imbalance = std::max(state.worst_imbalance, std::abs(r.balance.relative_imbalance()));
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
    const auto s = run_transient(kDecay, {std::string("time.scheme=") + GetParam().first, "time.step=" + std::to_string(dt)});
    EXPECT_EQ(s.steps, 10 << level);
    EXPECT_LT(s.worst_imbalance, 1e-11);
    errors[level] = std::abs(s.g - exact) / exact;
  }
  const double order = std::log2(errors[1] / errors[2]);
  std::printf("%s: errors %.3e %.3e %.3e, order %.3f\n", GetParam().first, errors[0], errors[1], errors[2], order);
  EXPECT_NEAR(order, GetParam().second, 0.15);
}

INSTANTIATE_TEST_SUITE_P(Schemes, DecayOrder,
                         ::testing::Values(std::make_pair("backward_euler", 1.0), std::make_pair("bdf2", 2.0)));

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
  EXPECT_NE(error("[time]\nend = 1.0\nstep = 0.1\n").find("only transient problems have a [time] table"), std::string::npos);
  EXPECT_NE(error("[problem]\nmode = \"transient\"\n").find("needs a [time] table"), std::string::npos);
  EXPECT_NE(error("[problem]\nmode = \"transient\"\n[time]\nend = 1.0\n").find("exactly one of 'step' and 'cfl'"),
            std::string::npos);
  EXPECT_NE(error("[problem]\nmode = \"transient\"\n[time]\nend = 1.0\nstep = 0.1\nscheme = \"rk4\"\n")
                .find("key 'time.scheme': \"rk4\" is not one of"),
            std::string::npos);
}

}  // namespace
