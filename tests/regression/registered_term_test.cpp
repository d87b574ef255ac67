// A term defined here, outside solver/, and registered (solver/terms/registry.hpp): with
// no other file edited it is read from its own deck table, built for the solves of a
// deck that has it, reported by `check` and `run`, counted in the balance by name, and
// carried through the error estimate's companion runs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/app/commands.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/problem/transport_problem.hpp"
#include "solver/terms/registry.hpp"
#include "tests/support/deck_runner.hpp"

namespace {

using namespace ordinate;

/// A uniform extra absorption, kappa psi: kappa is added to sigma_t in every cell, bin
/// and direction (implicit in the sweep), and it removes kappa sum_g sum_c G V photons.
class ExtraAbsorption : public Term {
 public:
  explicit ExtraAbsorption(double kappa) : kappa_(kappa) {}
  std::string name() const override { return "extra_absorption"; }
  std::string reason() const override {
    return "[extra_absorption] kappa = " + std::to_string(kappa_);
  }
  void add_removal(const PhaseShape&, bool, std::vector<double>& sigma_t) const override {
    for (double& s : sigma_t) s += kappa_;
  }
  double removed_photons(const PhaseShape&, const std::vector<double>& incident,
                         double cell_volume) const override {
    double sum = 0.0;
    for (double g : incident) sum += g;
    return kappa_ * sum * cell_volume;
  }

 private:
  double kappa_;
};

const RegisteredTerm kExtraAbsorption{
    {"extra_absorption", {"kappa"}, [](const TransportProblem&, const DeckTermTable& table) {
       const auto kappa = table.numbers.find("kappa");
       return std::make_unique<ExtraAbsorption>(kappa == table.numbers.end() ? 0.0 : kappa->second);
     }}};

// A scattering slab with a source: sigma_t = sigma_a + sigma_s + kappa.
std::string slab(double sigma_a, const std::string& extra) {
  return R"([problem]
name = "extra"
[grid]
cells = [64]
lower = [0.0]
upper = [2.0]
[angles]
n_mu = 8
n_phi = 2
polar_axis = "x"
[[region]]
sigma_a = )" +
         std::to_string(sigma_a) +
         R"(
sigma_s = 0.5
source = 1.0
[solver]
tolerance = 1e-12
[output]
vtk = false
probes = [[0.5], [1.0]]
)" + extra;
}

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RegisteredTerm, RemovesAsTheSameAbsorptionWouldAndTheBalanceNamesIt) {
  const auto with =
      ordinate::testing::run_deck_text(slab(0.25, "[extra_absorption]\nkappa = 0.25\n"));
  const auto plain = ordinate::testing::run_deck_text(slab(0.5, ""));
  ASSERT_TRUE(with.result.converged && plain.result.converged);
  ASSERT_EQ(with.moments.incident_radiation.size(), plain.moments.incident_radiation.size());
  for (std::size_t c = 0; c < plain.moments.incident_radiation.size(); ++c)
    EXPECT_NEAR(with.moments.incident_radiation[c], plain.moments.incident_radiation[c],
                1e-10 * plain.moments.incident_radiation[c]);
  // The plain deck's absorption splits in halves: sigma_a's and the registered term's.
  EXPECT_NEAR(with.balance.absorption, 0.5 * plain.balance.absorption,
              1e-9 * plain.balance.absorption);
  EXPECT_NEAR(with.balance.registered_loss[0], 0.5 * plain.balance.absorption,
              1e-9 * plain.balance.absorption);
  EXPECT_LT(std::abs(with.balance.relative_imbalance()), 1e-10);
  bool reported = false;
  for (const Effect& e : with.sim->effects())
    if (e.name == "extra_absorption")
      reported = e.on && e.reason == "[extra_absorption] kappa = 0.250000";
  EXPECT_TRUE(reported);
  bool off = false;
  for (const Effect& e : plain.sim->effects())
    if (e.name == "extra_absorption")
      off = !e.on && e.reason == "no [extra_absorption] table in the deck";
  EXPECT_TRUE(off);
}

TEST(RegisteredTerm, ABadKeyOfItsTableNamesTheLine) {
  const std::string path =
      ordinate::testing::write_temp_deck(slab(0.25, "[extra_absorption]\nkapa = 1\n"));
  try {
    io::read_deck(path);
    ADD_FAILURE() << "no error";
  } catch (const io::DeckError& e) {
    EXPECT_EQ(std::string(e.what()), path +
                                         ":21: key 'extra_absorption.kapa': unknown key; did you "
                                         "mean 'extra_absorption.kappa'?");
  }
  std::filesystem::remove(path);
}

TEST(RegisteredTerm, CheckAndRunWithErrorBarsCarryIt) {
  const std::string deck =
      ordinate::testing::write_temp_deck(slab(0.25, "[extra_absorption]\nkappa = 0.25\n"));
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("registered_term_" + std::to_string(::getpid()));
  app::RunArguments args;
  args.deck = deck;
  args.threads = 2;
  args.quiet = true;
  ::testing::internal::CaptureStdout();
  const int checked = app::check_command(args);
  const std::string report = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(checked, 0);
  EXPECT_NE(report.find("extra_absorption"), std::string::npos) << report;
  args.out_dir = out.string();
  args.estimate_error = true;
  ::testing::internal::CaptureStdout();
  const int ran = app::run_command(args);
  ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(ran, 0);
  const std::string summary = read(out / "summary.json");
  EXPECT_NE(summary.find("\"name\": \"extra_absorption\",\n      \"on\": true"), std::string::npos)
      << summary;
  EXPECT_NE(summary.find("\"registered_terms\": {\n      \"extra_absorption\": "),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("\"error_estimate\""), std::string::npos) << summary;
  std::filesystem::remove_all(out);
  std::filesystem::remove(deck);
}

}  // namespace
