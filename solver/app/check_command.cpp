#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/app/commands.hpp"
#include "solver/app/companions.hpp"
#include "solver/app/cost_estimate.hpp"
#include "solver/app/distributed.hpp"
#include "solver/app/progress.hpp"
#include "solver/app/run_support.hpp"
#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/reference_check.hpp"
#include "solver/core/simulation.hpp"
#include "solver/core/time_stepper.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/csv_writer.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/io/json_writer.hpp"
#include "solver/io/summary_writer.hpp"
#include "solver/io/vtk_writer.hpp"
#include "solver/linear/decomposition.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"

// `check`: a deck validated, sized and timed without running it; the memory guards
// that `run` applies too.

namespace ordinate::app {

void print_size_and_effects(const Simulation& sim) {
  const ProblemSize s = sim.size();
  std::printf(
      "problem %s: %dD, %zu cells x %zu ordinates x %zu bins = %zu unknowns, ~%.1f MiB, %d "
      "thread(s)\n",
      sim.scene().name.c_str(), sim.scene().dimension, s.cells, s.ordinates, s.bins, s.unknowns(),
      static_cast<double>(s.memory_bytes) / (1024.0 * 1024.0), sim.options().threads);
  for (const Effect& e : sim.effects())
    std::printf("  %-3s %-22s %s\n", e.on ? "on" : "off", e.name.c_str(), e.reason.c_str());
  for (const std::string& b : sim.beams()) std::printf("  %s\n", b.c_str());
  for (const std::string& w : sim.warnings())
    std::fprintf(stderr, "warning: %s: %s\n", sim.scene().deck_path.c_str(), w.c_str());
}

/// Under mpirun: the process grid and each rank's share of the cells and memory.
static void print_decomposition(const Simulation& sim, const linear::Decomposition& d) {
  const Scene& scene = sim.scene();
  std::string grid_text, shares;
  for (int a = 0; a < scene.dimension; ++a) {
    grid_text += (a ? " x " : "") + std::to_string(d.ranks[static_cast<std::size_t>(a)]);
    shares += std::string(a ? "; " : "") + "xyz"[a] + ":";
    for (std::size_t c : d.cells[static_cast<std::size_t>(a)]) shares += " " + std::to_string(c);
  }
  const std::array<std::size_t, 3> b = d.largest_block();
  std::array<double, 3> upper{};
  for (int a = 0; a < 3; ++a)
    upper[static_cast<std::size_t>(a)] =
        scene.lower[static_cast<std::size_t>(a)] +
        (scene.upper[static_cast<std::size_t>(a)] - scene.lower[static_cast<std::size_t>(a)]) *
            static_cast<double>(b[static_cast<std::size_t>(a)]) /
            static_cast<double>(scene.cells[static_cast<std::size_t>(a)]);
  const mesh::StructuredGrid block(scene.dimension, b, scene.lower, upper);
  const ProblemSize per_rank = sim.size_of_block(block);
  // Every rank also evaluates the whole scene's coefficient fields (RankBlock builds its
  // block from them): said, not hidden in the per-rank figure.
  const double whole_fields = static_cast<double>(
      field_bytes_at_most(scene, sim.grid().cell_count(), sim.quadrature().size()));
  std::printf(
      "decomposition: %d MPI ranks as a %s process grid (%s); cells per rank %s; largest block %zu "
      "cells, "
      "~%.1f MiB per rank (and up to %.1f MiB more: the whole scene's coefficient fields, which "
      "every rank "
      "evaluates)\n",
      linear::rank_count(), grid_text.c_str(),
      !d.chosen_by_petsc ? "parallel.ranks"
      : scene.dimension > 1 && d.ranks[static_cast<std::size_t>(scene.dimension - 1)] == 1
          ? "chosen by PETSc's DMDA, the last axis kept whole"
          : "chosen by PETSc's DMDA",
      shares.c_str(), block.cell_count(),
      static_cast<double>(per_rank.memory_bytes) / (1024.0 * 1024.0),
      whole_fields / (1024.0 * 1024.0));
  if (scene.write_vtk)
    std::printf("output: %s\n",
                writes_pieces(scene)
                    ? "each time level as NAME_NNNN.pvti, one .vti piece written by each rank"
                    : "each time level as one .vti, gathered on rank 0");
}

/// The time a run will take, from a pilot of the scene (cost_estimate.hpp), and what
/// the scattering order costs.
static void print_cost_estimate(const Simulation& sim) {
  const Scene& scene = sim.scene();
  const TimeStepper::Steps steps =
      scene.time.transient ? TimeStepper::steps_of(sim) : TimeStepper::Steps{1, 0.0};
  const CostEstimate e =
      estimate_cost(scene, sim.options().threads, sim.size().unknowns(), steps.count, steps.length);
  std::printf(
      "time estimate: ~%.3g s = %.3g ns x %zu unknowns x %.0f sweeps%s%s (whole-solve time per "
      "unknown and sweep, measured on a %zu-cell "
      "pilot of this scene: %s%s)\n",
      e.seconds, e.grind_ns, sim.size().unknowns(), e.sweeps,
      scene.time.transient ? " per step x " : "",
      scene.time.transient ? (std::to_string(e.solves) + " steps").c_str() : "", e.pilot_cells,
      e.method.c_str(), e.pilot_converged ? "" : ", not converged: the count is a lower bound");
  if (e.orders.size() > 1) {
    std::string line = "scattering order cost (time per unknown and sweep):";
    for (const OrderCost& o : e.orders) {
      char buf[96];
      std::snprintf(buf, sizeof buf, " %s %.3g ns%s",
                    o.order == 0 ? "isotropic" : ("P" + std::to_string(o.order)).c_str(),
                    o.grind_ns, &o == &e.orders.front() ? " (chosen)" : "");
      line += buf;
    }
    std::printf("%s; lower solver.scattering_order where the probes allow it\n", line.c_str());
  }
}

std::size_t available_memory() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::size_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return 0;
}
static double gib(std::size_t bytes) { return static_cast<double>(bytes) / (1 << 30); }

std::string memory_refusal(const Simulation& sim) {
  const std::size_t needed = sim.size().memory_bytes, available = available_memory();
  if (available == 0 || needed <= available) return "";
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "needs about %.2f GiB (the estimate printed by check, Krylov basis included) but "
                "%.2f GiB are "
                "available: coarsen the grid, angles or bins, or lower solver.krylov_restart",
                gib(needed), gib(available));
  return sim.scene().deck_path + ": " + buf;
}

/// A run whose working set would not fit in memory is refused before it allocates it.
void check_memory(const Simulation& sim) {
  if (const std::string why = memory_refusal(sim); !why.empty()) throw MaterialError(why);
}

MemoryBounds memory_bounds(const Scene& scene, int threads) {
  const mesh::StructuredGrid grid(scene.dimension, scene.cells, scene.lower, scene.upper);
  const std::size_t ordinates =
      static_cast<std::size_t>(scene.n_mu) * static_cast<std::size_t>(scene.n_phi);
  return {estimate_size(scene, grid, ordinates, threads, drivers_at_least(scene)),
          estimate_size(scene, grid, ordinates, threads, drivers_at_most(scene)),
          field_bytes_at_most(scene, grid.cell_count(), ordinates)};
}

/// Refused before the fields are evaluated: even the arrays every solve holds exceed the memory.
void check_least_memory(const Scene& scene, const MemoryBounds& b) {
  const std::size_t available = available_memory();
  if (available == 0 || b.least.memory_bytes <= available) return;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "needs at least %.2f GiB (%zu unknowns; the arrays every solve of this size holds) "
                "but %.2f GiB "
                "are available: coarsen the grid, angles or bins",
                gib(b.least.memory_bytes), b.least.unknowns(), gib(available));
  throw MaterialError(scene.deck_path + ": " + buf);
}

/// The most field memory check evaluates and keeps to report exact effects and memory;
/// beyond it, it validates the fields slab by slab and reports bounds.
static std::size_t check_field_limit(const RunArguments& args) {
  if (args.field_memory_mib > 0) return args.field_memory_mib << 20;
  const std::size_t available = available_memory();
  return std::min<std::size_t>(std::size_t{1} << 30,
                               available ? available / 4 : std::size_t{1} << 30);
}

/// check for a scene whose fields are too large to hold: every field is evaluated (and
/// refused where invalid) one slab at a time; memory is reported as the deck's bounds.
static int check_in_slabs(const RunArguments& args, const Scene& scene, const MemoryBounds& b,
                          int threads) {
  validate_fields(scene, kTimeSamples);
  std::printf("%s: valid\n", args.deck.c_str());
  std::printf(
      "problem %s: %dD, %zu cells x %zu ordinates x %zu bins = %zu unknowns, ~%.1f to ~%.1f MiB, "
      "%d thread(s)\n",
      scene.name.c_str(), scene.dimension, b.most.cells, b.most.ordinates, b.most.bins,
      b.most.unknowns(), static_cast<double>(b.least.memory_bytes) / (1 << 20),
      static_cast<double>(b.most.memory_bytes) / (1 << 20), threads);
  std::printf(
      "  the fields alone take up to %.1f MiB, more than check keeps (%.1f MiB): they were "
      "evaluated and\n"
      "  checked slab by slab without being kept, so the memory above is the range the deck allows "
      "and the\n"
      "  effects are decided (and reported) by the run\n",
      static_cast<double>(b.fields) / (1 << 20),
      static_cast<double>(check_field_limit(args)) / (1 << 20));
  const std::size_t available = available_memory();
  if (available && b.most.memory_bytes > available)
    std::fprintf(stderr, "warning: %s: may need up to %.2f GiB but %.2f GiB are available\n",
                 args.deck.c_str(), gib(b.most.memory_bytes), gib(available));
  return 0;
}

CheckedPlan plan_of(const RunArguments& args) {
  Scene scene = read_scene(args);
  const int threads = thread_count(args.threads);
  check_least_memory(scene, memory_bounds(scene, threads));
  apply_order_choice(scene, threads);
  const Simulation sim(scene, threads);
  sim.check_fields_over_time(kTimeSamples);
  CheckedPlan plan;
  plan.name = sim.scene().name;
  plan.dimension = sim.scene().dimension;
  plan.threads = sim.options().threads;
  plan.size = sim.size();
  plan.effects = sim.effects();
  plan.beams = sim.beams();
  plan.warnings = sim.warnings();
  plan.refusal = memory_refusal(sim);
  if (plan.refusal.empty()) {
    const TimeStepper::Steps steps =
        scene.time.transient ? TimeStepper::steps_of(sim) : TimeStepper::Steps{1, 0.0};
    const CostEstimate e =
        estimate_cost(sim.scene(), plan.threads, plan.size.unknowns(), steps.count, steps.length);
    plan.estimated_seconds = e.seconds;
    plan.grind_ns = e.grind_ns;
    plan.sweeps = e.sweeps;
    plan.solves = e.solves;
    plan.pilot_converged = e.pilot_converged;
  }
  return plan;
}

int check_command(const RunArguments& args) {
  try {
    Scene scene = read_scene(args);
    const int threads = thread_count(args.threads);
    const MemoryBounds bounds = memory_bounds(scene, threads);
    check_least_memory(scene, bounds);
    if (bounds.fields > check_field_limit(args))
      return check_in_slabs(args, scene, bounds, threads);
    apply_order_choice(scene, threads);
    const Simulation sim(scene, threads);
    sim.check_fields_over_time(kTimeSamples);
    std::optional<linear::Decomposition> decomposition;
    if (linear::rank_count() > 1)
      decomposition = linear::decompose(scene.dimension, scene.cells, scene.process_grid,
                                        scene.process_grid_where);
    // A deck whose run would not fit is not valid: its size is reported, then the error
    // (never "valid" and an error together).
    const std::string too_large = memory_refusal(sim);
    if (too_large.empty()) std::printf("%s: valid\n", args.deck.c_str());
    print_size_and_effects(sim);
    if (decomposition) print_decomposition(sim, *decomposition);
    if (!too_large.empty()) throw MaterialError(too_large);
    print_cost_estimate(sim);
    return 0;
  } catch (const io::DeckError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } catch (const MaterialError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } catch (const std::invalid_argument&
               e) {  // the decomposition: names the deck's line where it has one
    const std::string message = e.what();
    if (message.rfind(args.deck, 0) == 0)
      std::fprintf(stderr, "error: %s\n", message.c_str());
    else
      std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), message.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
  }
  return 1;
}

}  // namespace ordinate::app
