// ordinate-bench: grind time (ns per phase-space unknown per sweep) of the source
// iteration on tests/bench/grind_3d.toml: 32^3 cells x 288 ordinates x 8 bins =
// 75.5 M unknowns, isotropic scattering, diamond with fixup, at 1 and 2 threads.
// Reference: SNAP measured about 5 ns per unknown at 2 threads on this problem size.
// The constant-eta case proves that an index without gradient costs nothing.
#include <benchmark/benchmark.h>

#include <string>

#include "solver/core/simulation.hpp"
#include "solver/io/deck_reader.hpp"

namespace {

/// `eta`: a constant index for the whole box (0: the deck's, none). A constant index
/// must cost nothing: the straight-ray kernel runs and the grind time is unchanged.
void GrindTime(benchmark::State& state, const char* scheme, double eta) {
  const int threads = static_cast<int>(state.range(0));
  ordinate::Scene scene = ordinate::io::read_deck(std::string(ORDINATE_SOURCE_DIR) + "/tests/bench/grind_3d.toml",
                                                  {std::string("solver.scheme=") + scheme});
  if (eta > 0.0) {
    ordinate::FieldSpec index;
    index.constant = eta;
    index.origin = "ordinate-bench";
    scene.regions[0].eta = index;
  }
  ordinate::Simulation sim(scene, threads);
  double sweep_seconds = 0.0;
  long long sweeps = 0;
  for (auto _ : state) {
    const ordinate::SolveResult r = sim.solve();
    sweep_seconds += r.sweep_seconds;
    sweeps += r.sweeps;
    benchmark::DoNotOptimize(r.moments.data());
  }
  const double unknowns = static_cast<double>(sim.size().unknowns());
  state.counters["grind_ns"] = 1e9 * sweep_seconds / (static_cast<double>(sweeps) * unknowns);
  state.counters["unknowns"] = unknowns;
  state.counters["threads"] = threads;
  state.counters["sweeps"] = static_cast<double>(sweeps);
  state.counters["refraction_kernel"] = sim.refraction() ? 1.0 : 0.0;
}

BENCHMARK_CAPTURE(GrindTime, diamond, "diamond", 0.0)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(GrindTime, step, "step", 0.0)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(GrindTime, diamond_constant_eta_1_5, "diamond", 1.5)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
