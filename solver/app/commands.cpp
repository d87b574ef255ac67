#include "solver/app/commands.hpp"

#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "solver/app/progress.hpp"
#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/simulation.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/io/summary_writer.hpp"
#include "solver/io/vtk_writer.hpp"

namespace ordinate::app {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int thread_count(int requested) { return requested > 0 ? requested : omp_get_max_threads(); }

void print_size_and_effects(const Simulation& sim) {
  const ProblemSize s = sim.size();
  std::printf("problem %s: %dD, %zu cells x %zu ordinates x %zu bins = %zu unknowns, ~%.1f MiB, %d thread(s)\n",
              sim.scene().name.c_str(), sim.scene().dimension, s.cells, s.ordinates, s.bins, s.unknowns(),
              static_cast<double>(s.memory_bytes) / (1024.0 * 1024.0), sim.options().threads);
  for (const Effect& e : sim.effects()) std::printf("  %-3s %-22s %s\n", e.on ? "on" : "off", e.name.c_str(), e.reason.c_str());
}

}  // namespace

int check_command(const RunArguments& args) {
  try {
    const Scene scene = io::read_deck(args.deck, args.overrides);
    const Simulation sim(scene, thread_count(args.threads));
    std::printf("%s: valid\n", args.deck.c_str());
    print_size_and_effects(sim);
    return 0;
  } catch (const io::DeckError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } catch (const MaterialError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
  }
  return 1;
}

int run_command(const RunArguments& args) {
  const auto t_setup = Clock::now();
  std::unique_ptr<Simulation> sim;
  try {
    const Scene scene = io::read_deck(args.deck, args.overrides);
    sim = std::make_unique<Simulation>(scene, thread_count(args.threads));
  } catch (const io::DeckError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const MaterialError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    return 1;
  }
  try {
    const Scene& scene = sim->scene();
    if (!args.quiet) print_size_and_effects(*sim);
    io::RunTimings timings;
    timings.setup_seconds = since(t_setup);

    const auto t_solve = Clock::now();
    SolveResult result;
    {
      ProgressLine progress(scene.tolerance, !args.quiet);
      result = sim->solve([&progress](const IterationReport& r) { progress(r); });
    }
    timings.solve_seconds = since(t_solve);

    const auto t_out = Clock::now();
    const std::filesystem::path dir = args.out_dir.empty() ? std::filesystem::path("runs") / scene.name : std::filesystem::path(args.out_dir);
    std::filesystem::create_directories(dir);
    const MomentFields moments = compute_moments(result.moments, sim->grid().cell_count(), sim->bins(),
                                                 PhysicalConstants::of(scene.units), scene.per_bin_moments);
    const Balance balance = compute_balance(result, sim->materials(), sim->grid(), sim->quadrature());
    if (scene.write_vtk) {
      const auto vti = io::write_vti(dir, scene.name, 0, 0.0, sim->grid(), moments, sim->materials(), sim->bins(), scene.units);
      io::write_pvd(dir, scene.name, {{0.0, vti.filename().string()}});
    }
    timings.output_seconds = since(t_out);
    io::write_summary(dir / "summary.json", *sim, result, moments, balance, timings);

    if (!args.quiet) {
      std::printf("iterations %d, sweeps %d, grind time %.2f ns/unknown/sweep, imbalance %.2e\n", result.iterations,
                  result.sweeps, io::grind_time_ns(result, sim->size()), balance.relative_imbalance());
      std::printf("output: %s\n", std::filesystem::absolute(dir).string().c_str());
    }
    if (!result.converged) {
      std::fprintf(stderr, "error: %s: %s (output written, labelled unconverged)\n", args.deck.c_str(),
                   result.diagnosis.c_str());
      return 2;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    return 3;
  }
}

}  // namespace ordinate::app
