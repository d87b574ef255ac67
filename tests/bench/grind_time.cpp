// ordinate-bench: what a sweep costs and how many a solve takes. Each case reports the
// minimum over three solves (the machines are shared and noisy):
//  - GrindTime: tests/bench/grind_3d.toml, 32^3 cells x 288 ordinates x 8 bins = 75.5 M
//    unknowns, isotropic scattering, diamond with fixup or step, 1 and 2 threads.
//    grind_ns = sweep time / (unknowns x sweeps); solve_ns = the whole solve likewise.
//    Reference: SNAP measured about 5 ns per unknown at 2 threads on this problem size.
//  - GrindSize: the same deck at 16^3, 32^3 and 64^3 cells (2 threads).
//  - ConstantIndex: a constant eta = 1.5 must cost nothing (the straight-ray kernel runs).
//  - Scattering: Henyey-Greenstein P8 against isotropic scattering, 16^3 x 288 x 8.
//  - RefractionSweeps: sweeps to 1e-9 with a graded index and no scattering, at two
//    angular resolutions: 1D slab, 2D Gaussian bump, Luneburg lens, 3D Gaussian bump;
//    with the reconstructed (second-order) angular values and with upwind ones.
//  - RefractionCost: the graded-index sweep (second order in angle, and upwind) against
//    the straight-ray sweep on the same grid and ordinates, measured side by side: the
//    3D bump deck at 32^3 cells x 12 x 24 ordinates.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "solver/core/simulation.hpp"
#include "solver/io/deck_reader.hpp"

namespace {

std::string deck_path(const std::string& relative) {
  return std::string(ORDINATE_SOURCE_DIR) + "/" + relative;
}

struct Measured {
  double grind_ns = 1e300, solve_ns = 1e300;
  int sweeps = 0, iterations = 0;
  std::string method;
  double unknowns = 0.0;
};

/// Minimum over `repeats` solves of the sweep grind and the whole-solve grind.
Measured measure(const ordinate::Scene& scene, int threads, int repeats = 3) {
  ordinate::Simulation sim(scene, threads);
  Measured m;
  m.unknowns = static_cast<double>(sim.size().unknowns());
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const ordinate::SolveResult result = sim.solve();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double per = 1e9 / (static_cast<double>(result.sweeps) * m.unknowns);
    m.grind_ns = std::min(m.grind_ns, result.sweep_seconds * per);
    m.solve_ns = std::min(m.solve_ns, wall * per);
    m.sweeps = result.sweeps;
    m.iterations = result.iterations;
    m.method = result.method;
    benchmark::DoNotOptimize(result.moments.data());
  }
  return m;
}

void report(benchmark::State& state, const Measured& m, int threads) {
  state.counters["grind_ns"] = m.grind_ns;
  state.counters["solve_ns"] = m.solve_ns;
  state.counters["sweeps"] = m.sweeps;
  state.counters["unknowns"] = m.unknowns;
  state.counters["threads"] = threads;
  state.SetLabel(m.method);
}

ordinate::Scene grind_deck(const std::string& scheme, int cells) {
  const std::string n = std::to_string(cells), upper = std::to_string(0.1 * cells);
  return ordinate::io::read_deck(
      deck_path("tests/bench/grind_3d.toml"),
      {"solver.scheme=" + scheme, "grid.cells=[" + n + "," + n + "," + n + "]",
       "grid.upper=[" + upper + "," + upper + "," + upper + "]"});
}

void GrindTime(benchmark::State& state, const char* scheme) {
  const int threads = static_cast<int>(state.range(0));
  const ordinate::Scene scene = grind_deck(scheme, 32);
  for (auto _ : state) report(state, measure(scene, threads), threads);
}

void GrindSize(benchmark::State& state) {
  const int cells = static_cast<int>(state.range(0));
  const ordinate::Scene scene = grind_deck("diamond", cells);
  for (auto _ : state) report(state, measure(scene, 2), 2);
}

void ConstantIndex(benchmark::State& state) {
  ordinate::Scene scene = grind_deck("diamond", 32);
  ordinate::FieldSpec index;
  index.constant = 1.5;
  index.origin = "ordinate-bench";
  scene.regions[0].eta = index;
  for (auto _ : state) report(state, measure(scene, 2), 2);
}

void Scattering(benchmark::State& state, bool henyey_greenstein) {
  ordinate::Scene scene = grind_deck("diamond", 16);
  if (henyey_greenstein) scene.regions[0].henyey_greenstein_g = 0.5;
  for (auto _ : state) report(state, measure(scene, 2), 2);
}

void RefractionSweeps(benchmark::State& state, const char* deck, int n_mu, int n_phi,
                      const char* angular) {
  const ordinate::Scene scene = ordinate::io::read_deck(
      deck_path(deck), {"angles.n_mu=" + std::to_string(n_mu),
                        "angles.n_phi=" + std::to_string(n_phi), "solver.tolerance=1e-9",
                        "output.vtk=false", std::string("solver.angular_scheme=") + angular});
  for (auto _ : state) report(state, measure(scene, 2, 1), 2);
}

void RefractionCost(benchmark::State& state) {
  const std::vector<std::string> size{"grid.cells=[32,32,32]", "angles.n_mu=12", "angles.n_phi=24"};
  const ordinate::Scene graded =
      ordinate::io::read_deck(deck_path("tests/bench/refraction_bump_3d.toml"), size);
  std::vector<std::string> first_order = size;
  first_order.push_back("solver.angular_scheme=upwind");
  const ordinate::Scene upwind =
      ordinate::io::read_deck(deck_path("tests/bench/refraction_bump_3d.toml"), first_order);
  ordinate::Scene straight = graded;
  ordinate::FieldSpec index;
  index.constant = 1.5;
  index.origin = "ordinate-bench";
  straight.regions[0].eta = index;
  for (auto _ : state) {
    const Measured g = measure(graded, 2, 1), u = measure(upwind, 2, 1), s = measure(straight, 2);
    report(state, g, 2);
    state.counters["upwind_grind_ns"] = u.grind_ns;
    state.counters["straight_grind_ns"] = s.grind_ns;
    state.counters["ratio"] = g.grind_ns / s.grind_ns;
    state.counters["upwind_ratio"] = u.grind_ns / s.grind_ns;
  }
}

constexpr auto kUnit = benchmark::kSecond;
BENCHMARK_CAPTURE(GrindTime, diamond, "diamond")->Arg(1)->Arg(2)->Unit(kUnit)->Iterations(1);
BENCHMARK_CAPTURE(GrindTime, step, "step")->Arg(1)->Arg(2)->Unit(kUnit)->Iterations(1);
BENCHMARK(GrindSize)->Arg(16)->Arg(32)->Arg(64)->Unit(kUnit)->Iterations(1);
BENCHMARK(ConstantIndex)->Unit(kUnit)->Iterations(1);
BENCHMARK_CAPTURE(Scattering, isotropic, false)->Unit(kUnit)->Iterations(1);
BENCHMARK_CAPTURE(Scattering, henyey_greenstein_p8, true)->Unit(kUnit)->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, slab_1d_16x8, "tests/bench/refraction_slab_1d.toml", 16, 8,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, slab_1d_16x8_upwind, "tests/bench/refraction_slab_1d.toml", 16,
                  8, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, slab_1d_32x16, "tests/bench/refraction_slab_1d.toml", 32, 16,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, slab_1d_32x16_upwind, "tests/bench/refraction_slab_1d.toml", 32,
                  16, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_2d_16x32, "tests/bench/refraction_bump_2d.toml", 16, 32,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_2d_16x32_upwind, "tests/bench/refraction_bump_2d.toml", 16,
                  32, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_2d_32x64, "tests/bench/refraction_bump_2d.toml", 32, 64,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_2d_32x64_upwind, "tests/bench/refraction_bump_2d.toml", 32,
                  64, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, luneburg_8x32, "examples/benchmarks/luneburg_lens.toml", 8, 32,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, luneburg_8x32_upwind, "examples/benchmarks/luneburg_lens.toml",
                  8, 32, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, luneburg_16x64, "examples/benchmarks/luneburg_lens.toml", 16,
                  64, "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, luneburg_16x64_upwind, "examples/benchmarks/luneburg_lens.toml",
                  16, 64, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_3d_8x16, "tests/bench/refraction_bump_3d.toml", 8, 16,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_3d_8x16_upwind, "tests/bench/refraction_bump_3d.toml", 8,
                  16, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_3d_16x32, "tests/bench/refraction_bump_3d.toml", 16, 32,
                  "second_order")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK_CAPTURE(RefractionSweeps, bump_3d_16x32_upwind, "tests/bench/refraction_bump_3d.toml", 16,
                  32, "upwind")
    ->Unit(kUnit)
    ->Iterations(1);
BENCHMARK(RefractionCost)->Unit(kUnit)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
