#include "solver/app/commands.hpp"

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

namespace ordinate::app {

/// --threads N, at most the hardware threads this process may run on (its affinity
/// mask): more would only oversubscribe the cores (and make every OpenMP barrier slow),
/// so it is clamped with a warning. mpirun binds each rank to one core by default.
int thread_count(int requested) {
  const int hardware = omp_get_num_procs();
  if (requested > hardware) {
    std::fprintf(stderr, "warning: --threads %d exceeds the %d hardware threads; using %d%s\n",
                 requested, hardware, hardware,
                 linear::launched_by_mpi()
                     ? " (mpirun binds each rank to a core: mpirun --bind-to none gives it the "
                       "machine's)"
                     : "");
    return hardware;
  }
  return requested > 0 ? requested : omp_get_max_threads();
}

Scene read_scene(const RunArguments& args) {
  return args.deck_text.empty() ? io::read_deck(args.deck, args.overrides)
                                : io::read_deck_text(args.deck_text, args.deck, args.overrides);
}

void report_failure(const RunArguments& args, const std::string& message) {
  if (args.failure)
    *args.failure = message;
  else
    std::fprintf(stderr, "error: %s\n", message.c_str());
}

namespace {

int run_steady(const RunArguments& args, Simulation& sim, io::RunTimings timings) {
  const Scene& scene = sim.scene();
  // Across ranks rank 0 alone writes: it checks the output directory before the solve,
  // and the others learn whether to go on.
  const bool distributed = linear::rank_count() > 1;
  RanksRecord ranks;
  const std::optional<std::filesystem::path> dir_or_refused = output_dir_on_root(args, scene);
  if (!dir_or_refused) return 1;
  const std::filesystem::path dir = *dir_or_refused;
  const auto t_solve = Clock::now();
  SolveResult result;
  std::string pieces_file;  // the .pvti the ranks wrote, if they wrote pieces
  double pieces_seconds = 0.0;
  {
    ProgressLine progress(scene.tolerance, !args.quiet);
    const IterationObserver observer = [&progress](const IterationReport& r) { progress(r); };
    // Pieces: each rank writes its block's as the solve ends (rank 0 the .pvti); their
    // seconds count as output, not as solve.
    std::string level;
    const BlockMoments write_piece = [&](const RankBlock& block,
                                         const std::vector<double>& moments) {
      const auto t_pieces = Clock::now();
      if (scene.write_vtk) level = block.write_pieces(dir, 0, 0.0, moments);
      pieces_seconds = since(t_pieces);
    };
    result = distributed ? solve_distributed(sim, sim.options().threads, observer, ranks,
                                             writes_pieces(scene) ? write_piece : BlockMoments{})
                         : sim.solve(observer);
    pieces_file = level;
  }
  timings.solve_seconds = since(t_solve) - pieces_seconds;
  if (distributed && linear::rank() != 0) return result.converged ? 0 : 2;
  const auto record = summary_records(args, distributed ? &ranks : nullptr, scene.dimension);
  const auto t_out = Clock::now();
  const MomentFields moments = moments_of(sim, result.moments);
  const Balance balance = compute_balance(result, sim.materials(), sim.grid(), sim.quadrature());
  const std::optional<ErrorEstimate> estimate = error_estimate(
      args, sim, result, moments, balance, timings.setup_seconds + timings.solve_seconds);
  std::vector<std::string> files;
  if (scene.write_vtk) {
    const std::string level =
        !pieces_file.empty()
            ? pieces_file
            : io::write_vti(dir, scene.name, 0, 0.0, sim.grid(), moments, sim.materials(),
                            sim.bins(), scene.units, error_arrays(estimate, scene.units))
                  .filename()
                  .string();
    io::write_pvd(dir, scene.name, {{0.0, level}});
    files = {scene.name + ".pvd"};
    for (const std::string& f : levels_listed(dir, scene.name, {level})) files.push_back(f);
  }
  write_csv_files(dir, sim, result.moments, nullptr, files);
  write_cameras(dir, sim, result.moments, args.quiet, files);
  const std::vector<WallMap> walls =
      wall_maps(result, sim.grid(), sim.boundaries(), sim.bins().count());
  for (const WallMap& m : walls) {
    files.push_back(io::wall_map_file(scene.name, m.face));
    io::write_wall_map(dir / files.back(), m);
  }
  timings.output_seconds = since(t_out) + pieces_seconds;
  io::write_summary(dir / "summary.json", sim, result, moments, balance, timings, nullptr, files,
                    estimate ? &*estimate : nullptr, [&](io::JsonWriter& j) {
                      record(j);
                      io::write_wall_totals(j, walls);
                    });
  return finish(args, sim, result, balance, dir, moments, timings, nullptr);
}

/// What a transient run has written and measured so far (a checkpoint keeps it).
struct TransientState {
  io::TransientRecord record;
  std::vector<std::pair<double, std::string>> pvd;  // the time levels written
  std::vector<io::ProbeSample> series;              // the probes at every time level
  std::vector<double> last_moments;
  Balance last_balance;

  /// A completed step: its line of the history, its cost added to the run's, and its
  /// moments and balance as the last ones.
  void add_step(const StepReport& r, const Balance& balance, std::vector<double> raw) {
    record.history.push_back({r.time, r.result.iterations, r.result.converged,
                              balance.relative_imbalance(), balance.storage});
    record.sweeps += r.result.sweeps;
    record.dsa_seconds += r.result.dsa_seconds;
    record.sweep_seconds += r.result.sweep_seconds;
    last_moments = std::move(raw);
    last_balance = balance;
  }
};

/// A transient run's record before its first step, and its initial moments (the whole
/// grid's, gathered from the blocks of a distributed run).
TransientState start_of(const Scene& scene, TimeStepper& stepper, RankBlock* block) {
  TransientState st;
  st.last_moments =
      block ? block->gather(stepper.initial_moments(), static_cast<std::size_t>(kOutputMoments))
            : stepper.initial_moments();
  st.record = {scene.time.scheme == TimeScheme::bdf2 ? "bdf2" : "backward_euler",
               stepper.step_length(),
               scene.time.start,
               scene.time.end,
               stepper.step_count(),
               {},
               {},
               0.0,
               0,
               0};
  return st;
}

/// How the ranks shared a distributed transient (gathered on rank 0).
RanksRecord ranks_record(RankBlock& block, double own_sweep_seconds, double solve_seconds) {
  RanksRecord ranks;
  ranks.ranks = linear::rank_count();
  ranks.process_grid = block.decomposition().ranks;
  ranks.cells =
      linear::gather_on_root({static_cast<double>(block.simulation().grid().cell_count())});
  ranks.sweep_seconds = linear::gather_on_root({own_sweep_seconds});
  ranks.solve_seconds = linear::gather_on_root({solve_seconds});
  return ranks;
}

/// Continues where a checkpoint left off: the stepper's state (each rank's block of it),
/// the record, time levels, probe series and last moments; returns the time levels to keep.
std::vector<std::string> resume_transient(const RunArguments& args, const Simulation& sim,
                                          const std::string& fingerprint, RankBlock* block,
                                          TimeStepper& stepper, TransientState& st) {
  const Scene& scene = sim.scene();
  const bool distributed = block != nullptr;
  std::vector<std::string> keep;
  if (!args.out_dir.empty() &&
      std::filesystem::path(args.out_dir) != std::filesystem::path(args.restart_dir))
    throw RestartRefused("--restart writes into the checkpoint's directory " + args.restart_dir +
                         "; drop --out");
  io::Checkpoint c;
  try {
    c = io::read_checkpoint(std::filesystem::path(args.restart_dir) / (scene.name + ".checkpoint"));
  } catch (const std::runtime_error& e) {
    throw RestartRefused(e.what());
  }
  if (c.fingerprint != fingerprint)
    throw RestartRefused("the checkpoint in " + args.restart_dir + " is of another run (" +
                         c.fingerprint + "; this one: " + fingerprint +
                         "): restart with the same deck, its input files, --set options, "
                         "--threads and build");
  try {
    io::validate_checkpoint(c, scene.name, stepper.step_count(), sim.size().unknowns(),
                            sim.bins().count() * sim.grid().cell_count() * kOutputMoments,
                            scene.probes.size(), scene.time.start, scene.time.end);
  } catch (const std::runtime_error& e) {
    throw RestartRefused(args.restart_dir + ": " + e.what());
  }
  // The levels written before the checkpoint stay listed in the .pvd: each must still be
  // there, or the continued run's .pvd would point at nothing.
  for (const auto& level : c.pvd)
    if (std::error_code ec; !std::filesystem::is_regular_file(
            std::filesystem::path(args.restart_dir) / level.second, ec))
      throw RestartRefused(args.restart_dir + ": the checkpoint lists the time level " +
                           level.second +
                           ", which is no longer there; restore it, or run afresh without "
                           "--restart");
  const int from = c.state.step;
  if (distributed) {  // each rank continues its block
    c.state.psi = block->block_of(c.state.psi, 1);
    c.state.psi_previous = block->block_of(c.state.psi_previous, 1);
  }
  try {
    stepper.resume(std::move(c.state));
  } catch (const std::invalid_argument& e) {
    throw RestartRefused(args.restart_dir + ": " + e.what());
  }
  st.record.output_times = std::move(c.record.output_times);
  st.record.history = std::move(c.record.history);
  st.record.sweeps = st.record.restored_sweeps = c.record.sweeps;
  st.record.sweep_seconds = st.record.restored_sweep_seconds = c.record.sweep_seconds;
  st.record.dsa_seconds = st.record.restored_dsa_seconds = c.record.dsa_seconds;
  st.record.restarted_from = from;
  st.pvd = std::move(c.pvd);
  st.series = std::move(c.series);
  st.last_moments = std::move(c.last_moments);
  st.last_balance = c.last_balance;
  for (const auto& level : st.pvd) keep.push_back(level.second);
  if (!args.quiet)
    std::printf("restart: from step %d of %d (t = %.6g)\n", from, stepper.step_count(),
                st.record.history.back().time);
  return keep;
}

/// A transient run's end on rank 0: the files it wrote, CSV line-outs and probe series,
/// the error bars of the final time level where asked, summary.json and the last line.
int end_transient(const RunArguments& args, const Simulation& sim, const std::filesystem::path& dir,
                  TransientState& st, const SolveResult& result, io::RunTimings timings,
                  const RanksRecord* ranks, double output_seconds, Clock::time_point t_solve,
                  int step_count) {
  const Scene& scene = sim.scene();
  std::vector<std::string> files;
  if (scene.write_vtk) {
    files.push_back(scene.name + ".pvd");
    for (const auto& level : st.pvd)
      for (const std::string& f : levels_listed(dir, scene.name, {level.second}))
        files.push_back(f);
  }
  if (std::filesystem::exists(dir / (scene.name + ".checkpoint")))
    files.push_back(scene.name + ".checkpoint");
  const auto t_csv = Clock::now();
  write_csv_files(dir, sim, st.last_moments, &st.series, files);
  output_seconds += since(t_csv);
  timings.solve_seconds = since(t_solve) - output_seconds;
  timings.output_seconds = output_seconds;
  const MomentFields final_moments = moments_of(sim, st.last_moments);
  const bool completed = static_cast<int>(st.record.history.size()) == step_count;
  const std::optional<ErrorEstimate> estimate =
      completed ? error_estimate(args, sim, result, final_moments, st.last_balance,
                                 timings.setup_seconds + timings.solve_seconds)
                : std::nullopt;
  if (estimate && !estimate->cell_error.empty() &&
      scene.write_vtk)  // the final time level again, now with its error (this run wrote it)
    io::write_vti(dir, scene.name, static_cast<int>(st.pvd.size()) - 1, st.pvd.back().first,
                  sim.grid(), final_moments, sim.materials(), sim.bins(), scene.units,
                  error_arrays(estimate, scene.units));
  io::write_summary(dir / "summary.json", sim, result, final_moments, st.last_balance, timings,
                    &st.record, files, estimate ? &*estimate : nullptr,
                    summary_records(args, ranks, scene.dimension));
  return finish(args, sim, result, st.last_balance, dir, final_moments, timings, &st.record);
}

int run_transient(const RunArguments& args, Simulation& sim, io::RunTimings timings) {
  const Scene& scene = sim.scene();
  // Across ranks each steps its block (solver/app/distributed.hpp); rank 0 gathers every
  // time level and writes it with the whole scene.
  const bool distributed = linear::rank_count() > 1, root = linear::rank() == 0;
  std::unique_ptr<RankBlock> block;
  if (distributed) block = std::make_unique<RankBlock>(sim, sim.options().threads);
  TimeStepper stepper(distributed ? block->simulation() : sim);
  TransientState st = start_of(scene, stepper, block.get());
  const std::string fingerprint =
      io::run_fingerprint(scene, args.overrides, sim.size().unknowns(), stepper.step_count(),
                          stepper.step_length(), sim.options().threads);
  std::vector<std::string> keep;
  if (!args.restart_dir.empty())
    keep = resume_transient(args, sim, fingerprint, block.get(), stepper, st);
  const std::optional<std::filesystem::path> dir_or_refused = output_dir_on_root(args, scene, keep);
  if (!dir_or_refused) return 1;
  const std::filesystem::path dir = *dir_or_refused;
  if (root) std::filesystem::create_directories(dir);
  double output_seconds = 0.0;
  // A time level: the whole grid's moments on rank 0 (gathered), or, as pieces, every
  // rank's block's written by that rank (every rank calls it then).
  const bool pieces = distributed && writes_pieces(scene);
  auto write = [&](double t, const std::vector<double>& raw, const std::vector<double>& block_raw) {
    if (!root && !pieces) return;
    const auto t0 = Clock::now();
    if (root) st.record.output_times.push_back(t);
    if (scene.write_vtk) {
      const int level = static_cast<int>(st.pvd.size());
      st.pvd.push_back(
          {t, pieces ? block->write_pieces(dir, level, t, block_raw)
                     : io::write_vti(dir, scene.name, level, t, sim.grid(), moments_of(sim, raw),
                                     sim.materials(), sim.bins(), scene.units)
                           .filename()
                           .string()});
      if (root) io::write_pvd(dir, scene.name, st.pvd);
    }
    output_seconds += since(t0);
  };
  if (args.restart_dir.empty()) {
    write(scene.time.start, st.last_moments, stepper.initial_moments());
    if (root && !scene.probes.empty())
      st.series.push_back(io::sample_probes(scene.time.start, scene.probes, sim.grid(),
                                            moments_of(sim, st.last_moments)));
  }
  const int every = scene.time.checkpoint_every;
  auto checkpoint = [&](TimeStepper::State state) {
    const auto t0 = Clock::now();
    io::write_checkpoint(dir / (scene.name + ".checkpoint"),
                         {fingerprint, std::move(state), st.record, st.pvd, st.series,
                          st.last_moments, st.last_balance});
    output_seconds += since(t0);
  };
  const auto t_solve = Clock::now();
  double own_sweep_seconds = 0.0;
  SolveResult result = stepper.run([&](const StepReport& r) {
    own_sweep_seconds += r.result.sweep_seconds;
    const Balance balance = distributed ? sum_over_ranks(r.balance) : r.balance;
    std::vector<double> raw =
        distributed ? block->gather(r.result.moments, static_cast<std::size_t>(kOutputMoments))
                    : r.result.moments;
    // After the step's output, so that a restart neither repeats nor misses a time level.
    const bool checkpoint_now =
        every > 0 && r.result.converged && r.step % every == 0 && r.step < stepper.step_count();
    TimeStepper::State state;
    if (checkpoint_now) state = stepper.state(r.step);
    if (checkpoint_now &&
        distributed)  // in the whole grid's layout: any rank count can continue it
      state = {r.step, block->gather(state.psi, 1), block->gather(state.psi_previous, 1)};
    const bool output_now = r.step % scene.time.output_every == 0 ||
                            r.step == stepper.step_count() || !r.result.converged;
    if (!root) {
      if (output_now) write(r.time, {}, r.result.moments);
      return;
    }
    st.add_step(r, balance, std::move(raw));
    if (!scene.probes.empty())
      st.series.push_back(
          io::sample_probes(r.time, scene.probes, sim.grid(), moments_of(sim, st.last_moments)));
    if (!args.quiet && isatty(fileno(stderr)))
      std::fprintf(stderr, "\r  step %d/%d  t = %.6g  iterations %d      ", r.step,
                   stepper.step_count(), r.time, r.result.iterations);
    if (output_now) write(r.time, st.last_moments, r.result.moments);
    if (checkpoint_now) checkpoint(std::move(state));
  });
  if (!args.quiet && isatty(fileno(stderr))) std::fputc('\n', stderr);
  RanksRecord ranks;
  if (distributed) {
    sum_faces_over_ranks(result);
    ranks = ranks_record(*block, own_sweep_seconds, since(t_solve));
    if (!root) return result.converged ? 0 : 2;
  }
  return end_transient(args, sim, dir, st, result, timings, distributed ? &ranks : nullptr,
                       output_seconds, t_solve, stepper.step_count());
}

}  // namespace

int run_command(const RunArguments& args) {
  const OutputLockScope lock;
  const auto t_setup = Clock::now();
  std::unique_ptr<Simulation> sim;
  try {
    Scene scene = read_scene(args);
    const int threads = thread_count(args.threads);
    check_least_memory(scene, memory_bounds(scene, threads));
    apply_order_choice(scene, threads);
    sim = std::make_unique<Simulation>(scene, threads);
    sim->check_fields_over_time(kTimeSamples);
    check_memory(*sim);
  } catch (const io::DeckError& e) {
    report_failure(args, e.what());
    return 1;
  } catch (const MaterialError& e) {
    report_failure(args, e.what());
    return 1;
  } catch (const std::exception& e) {
    report_failure(args, args.deck + ": " + e.what());
    return 1;
  }
  try {
    if (!args.quiet) print_size_and_effects(*sim);
    io::RunTimings timings;
    timings.setup_seconds = since(t_setup);
    if (!args.restart_dir.empty() && !sim->scene().time.transient)
      throw RestartRefused("--restart continues transient runs; " + args.deck + " is steady");
    if (linear::rank_count() > 1) {
      if (args.estimate_error)
        throw DistributedRefused(
            "--estimate-error is not yet distributed across ranks: run it as one process");
      // A process grid that does not fit, or that the scene cannot run on, is refused
      // here, before anything is written.
      const Scene& scene = sim->scene();
      std::optional<linear::Decomposition> decomposition;
      try {
        decomposition = linear::decompose(scene.dimension, scene.cells, scene.process_grid,
                                          scene.process_grid_where);
      } catch (const std::invalid_argument& e) {
        report_failure(args, e.what());
        return 1;
      }
      check_distributable(*sim, *decomposition);
    }
    return sim->scene().time.transient ? run_transient(args, *sim, timings)
                                       : run_steady(args, *sim, timings);
  } catch (const OutputRefused& e) {
    report_failure(args, e.what());
    return 1;
  } catch (const RestartRefused& e) {
    report_failure(args, e.what());
    return 1;
  } catch (const DistributedRefused& e) {
    report_failure(args, args.deck + ": " + e.what());
    return 1;
  } catch (const std::exception& e) {
    report_failure(args, args.deck + ": " + e.what());
    // One rank's failure mid-run would leave the others waiting on it.
    if (linear::rank_count() > 1) linear::abort_all_ranks(3);
    return 3;
  }
}

}  // namespace ordinate::app