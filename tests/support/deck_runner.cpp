#include "tests/support/deck_runner.hpp"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "solver/io/deck_reader.hpp"

namespace ordinate::testing {

glm::dvec3 beam_ordinate(const quadrature::ProductQuadrature& quadrature,
                         const glm::dvec3& direction) {
  double best = -2.0;
  glm::dvec3 chosen(0.0);
  for (const auto& o : quadrature.ordinates()) {
    const double dot = o.omega.x * direction.x + o.omega.y * direction.y + o.omega.z * direction.z;
    if (o.omega.x > 0 && dot > best) best = dot, chosen = o.omega;
  }
  return chosen;
}

glm::dvec3 beam_carrier(const DeckRun& run, int face) {
  return run.sim->quadrature()[run.sim->boundaries().beam_ordinates(face).front()].omega;
}

std::string source_path(const std::string& relative) {
  return std::string(ORDINATE_SOURCE_DIR) + "/" + relative;
}

std::string write_temp_deck(const std::string& toml) {
  static std::atomic<int> counter{0};
  const auto path =
      std::filesystem::temp_directory_path() /
      ("ordinate_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".toml");
  std::ofstream(path) << toml;
  return path.string();
}

DeckRun run_deck(const std::string& path, const std::vector<std::string>& overrides, int threads) {
  DeckRun run;
  run.sim = std::make_unique<Simulation>(io::read_deck(path, overrides), threads);
  run.result = run.sim->solve();
  const Scene& s = run.sim->scene();
  run.moments = run.sim->moments(run.result.moments);
  run.balance =
      compute_balance(run.result, run.sim->materials(), run.sim->grid(), run.sim->quadrature());
  return run;
}

DeckRun run_deck_text(const std::string& toml, const std::vector<std::string>& overrides,
                      int threads) {
  const std::string path = write_temp_deck(toml);
  DeckRun run = run_deck(path, overrides, threads);
  std::filesystem::remove(path);
  return run;
}

}  // namespace ordinate::testing
