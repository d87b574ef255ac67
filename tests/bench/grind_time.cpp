// ordinate-bench: grind time (ns per phase-space unknown per sweep) of the source
// iteration on tests/bench/grind_3d.toml: 32^3 cells x 288 ordinates x 8 bins =
// 75.5 M unknowns, isotropic scattering, diamond with fixup, at 1 and 2 threads.
// Reference: SNAP measured about 5 ns per unknown at 2 threads on this problem size.
#include <benchmark/benchmark.h>

#include <string>

#include "solver/core/simulation.hpp"
#include "solver/io/deck_reader.hpp"

namespace {

void GrindTime(benchmark::State& state, const char* scheme) {
  const int threads = static_cast<int>(state.range(0));
  const ordinate::Scene scene = ordinate::io::read_deck(std::string(ORDINATE_SOURCE_DIR) + "/tests/bench/grind_3d.toml",
                                                        {std::string("solver.scheme=") + scheme});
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
}

BENCHMARK_CAPTURE(GrindTime, diamond, "diamond")->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(GrindTime, step, "step")->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
