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

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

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
void print_decomposition(const Simulation& sim, const linear::Decomposition& d) {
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
void print_cost_estimate(const Simulation& sim) {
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

/// Times at which fields that depend on t are checked before a transient run starts.
constexpr int kTimeSamples = 64;

/// MemAvailable of /proc/meminfo in bytes (0 where it cannot be read).
std::size_t available_memory() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::size_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") return kib * 1024;
  return 0;
}

double gib(std::size_t bytes) { return static_cast<double>(bytes) / (1 << 30); }

/// A run whose working set would not fit in memory is refused before it allocates it.
void check_memory(const Simulation& sim) {
  const std::size_t needed = sim.size().memory_bytes, available = available_memory();
  if (available == 0 || needed <= available) return;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "needs about %.2f GiB (the estimate printed by check, Krylov basis included) but "
                "%.2f GiB are "
                "available: coarsen the grid, angles or bins, or lower solver.krylov_restart",
                gib(needed), gib(available));
  throw MaterialError(sim.scene().deck_path + ": " + buf);
}

/// The memory a scene needs at least and at most, from the deck alone, and what
/// evaluating its fields would allocate: known before anything large exists.
struct MemoryBounds {
  ProblemSize least, most;
  std::size_t fields;
};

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
std::size_t check_field_limit(const RunArguments& args) {
  if (args.field_memory_mib > 0) return args.field_memory_mib << 20;
  const std::size_t available = available_memory();
  return std::min<std::size_t>(std::size_t{1} << 30,
                               available ? available / 4 : std::size_t{1} << 30);
}

/// check for a scene whose fields are too large to hold: every field is evaluated (and
/// refused where invalid) one slab at a time; memory is reported as the deck's bounds.
int check_in_slabs(const RunArguments& args, const Scene& scene, const MemoryBounds& b,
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

}  // namespace

int check_command(const RunArguments& args) {
  try {
    Scene scene = io::read_deck(args.deck, args.overrides);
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
    std::printf("%s: valid\n", args.deck.c_str());
    print_size_and_effects(sim);
    if (decomposition) print_decomposition(sim, *decomposition);
    check_memory(sim);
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

namespace {

/// A run that would write over files it did not create: refused before it starts.
class OutputRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A restart whose checkpoint is missing or belongs to another run: refused, nothing written.
class RestartRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// NAME_NNNN.vti, NAME_NNNN.pvti and its pieces NAME_NNNN_pRRRR.vti: the only file names
/// a run writes for its time levels.
bool is_time_level(const std::string& file, const std::string& name) {
  if (file.rfind(name + "_", 0) != 0) return false;
  const std::string rest = file.substr(name.size() + 1);
  const auto digits = [&](std::size_t at, std::size_t n) {
    return rest.size() >= at + n && std::all_of(rest.begin() + static_cast<std::ptrdiff_t>(at),
                                                rest.begin() + static_cast<std::ptrdiff_t>(at + n),
                                                [](char c) { return c >= '0' && c <= '9'; });
  };
  return digits(0, 4) && (rest.substr(4) == ".vti" || rest.substr(4) == ".pvti" ||
                          (rest.size() == 14 && rest.substr(4, 2) == "_p" && digits(6, 4) &&
                           rest.ends_with(".vti")));
}

/// The values of attribute `key` (file=", Source=") in an XML file this program wrote.
std::vector<std::string> attribute_values(const std::filesystem::path& xml,
                                          const std::string& key) {
  std::vector<std::string> values;
  std::ifstream in(xml);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string open = key + "=\"";
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = text.find('"', begin);
    if (end == std::string::npos) break;
    values.push_back(text.substr(begin, end - begin));
  }
  return values;
}

/// The time levels a .pvd lists, with the pieces of those that are .pvti files.
std::vector<std::string> levels_listed(const std::filesystem::path& dir, const std::string& name,
                                       const std::vector<std::string>& levels) {
  std::vector<std::string> files;
  for (const std::string& f : levels) {
    if (!is_time_level(f, name)) continue;
    files.push_back(f);
    if (f.ends_with(".pvti"))
      for (const std::string& piece : attribute_values(dir / f, "Source"))
        if (is_time_level(piece, name)) files.push_back(piece);
  }
  return files;
}

/// Where a run writes: --restart's directory, --out, or runs/NAME.
std::filesystem::path run_directory(const RunArguments& args, const Scene& scene) {
  return !args.restart_dir.empty() ? std::filesystem::path(args.restart_dir)
         : args.out_dir.empty()    ? std::filesystem::path("runs") / scene.name
                                   : std::filesystem::path(args.out_dir);
}

/// The CSV files a run of this scene writes beside its .pvd.
std::vector<std::string> csv_files(const Scene& scene) {
  std::vector<std::string> files;
  for (const LineSpec& line : scene.lines) files.push_back(io::line_file(scene.name, line));
  if (!scene.probes.empty()) files.push_back(io::probe_spectra_file(scene.name));
  if (!scene.probes.empty() && scene.time.transient)
    files.push_back(io::probe_series_file(scene.name));
  return files;
}

/// The "files" an Ordinate summary.json lists (empty when it is not one).
std::vector<std::string> files_listed_in(const std::filesystem::path& summary) {
  std::ifstream in(summary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> files;
  if (text.find("\"ordinate_version\"") == std::string::npos) return files;
  const std::size_t at = text.find("\"files\": ["), end = text.find(']', at);
  if (at == std::string::npos || end == std::string::npos) return files;
  for (std::size_t q = text.find('"', at + 9); q < end; q = text.find('"', q + 1)) {
    const std::size_t close = text.find('"', q + 1);
    if (close == std::string::npos || close > end) break;
    files.push_back(text.substr(q + 1, close - q - 1));
    q = close;
  }
  return files;
}

/// The run's output directory, created and made ready. A run removes only what the
/// previous run of this deck wrote: the time levels its NAME.pvd lists (a shorter run
/// would otherwise leave stale ones), the CSV files its summary.json lists, and that
/// summary (so that a run that stops early never leaves the old summary beside new
/// files). It refuses to start where a NAME_NNNN.vti or one of its CSV files exists that
/// no run listed: that file may be the user's.
/// `kept`: time levels a restart continues from (the checkpoint's), left in place with
/// their pieces.
std::filesystem::path output_dir(const RunArguments& args, const Scene& scene,
                                 const std::vector<std::string>& kept = {}) {
  namespace fs = std::filesystem;
  const fs::path dir = run_directory(args, scene);
  fs::create_directories(dir);
  const std::vector<std::string> keep = levels_listed(dir, scene.name, kept);
  const std::vector<std::string> listed =
      levels_listed(dir, scene.name, attribute_values(dir / (scene.name + ".pvd"), "file"));
  for (const auto& f : listed)
    if (std::find(keep.begin(), keep.end(), f) == keep.end()) fs::remove(dir / f);
  const std::vector<std::string> ours = csv_files(scene);
  for (const std::string& f : files_listed_in(dir / "summary.json"))
    if (f.find('/') == std::string::npos && f.ends_with(".csv") &&
        f.rfind(scene.name + "_", 0) == 0)
      fs::remove(dir / f);
  // A checkpoint this program wrote (its magic says so) belongs to the run it continues:
  // a fresh run removes it, so that it can never be mixed with new output; a restart
  // replaces it as it goes. Any other file under that name is refused below.
  const fs::path checkpoint = dir / (scene.name + ".checkpoint");
  bool foreign_checkpoint = false;
  if (std::ifstream ck(checkpoint, std::ios::binary); ck) {
    char magic[8] = {};
    ck.read(magic, 8);
    foreign_checkpoint = std::string(magic, 8) != "ORDCKPT1";
    ck.close();
    if (!foreign_checkpoint && args.restart_dir.empty()) fs::remove(checkpoint);
  }
  if (foreign_checkpoint)
    throw OutputRefused(checkpoint.string() +
                        " exists and is not an Ordinate checkpoint: a run would overwrite it; "
                        "move it or choose another --out");
  if (std::ifstream old(dir / "summary.json"); old) {
    std::string head(256, '\0');
    old.read(head.data(), static_cast<std::streamsize>(head.size()));
    old.close();
    if (head.find("\"ordinate_version\"") != std::string::npos) fs::remove(dir / "summary.json");
  }
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string f = entry.path().filename().string();
    if (is_time_level(f, scene.name) && std::find(keep.begin(), keep.end(), f) == keep.end())
      throw OutputRefused((dir / f).string() +
                          " exists and no earlier run of this deck listed it in " + scene.name +
                          ".pvd: a run would overwrite it; move it or choose another --out");
    if (std::find(ours.begin(), ours.end(), f) != ours.end())
      throw OutputRefused(
          (dir / f).string() + " exists and no earlier run of this deck listed it in its " +
          "summary.json: a run would overwrite it; move it or choose another --out");
  }
  return dir;
}

/// Line-outs and probe spectra of the final state, and in transients the probe series;
/// each file's name is appended to `files`.
void write_csv_files(const std::filesystem::path& dir, const Simulation& sim,
                     const std::vector<double>& raw, const std::vector<io::ProbeSample>* series,
                     std::vector<std::string>& files) {
  const Scene& scene = sim.scene();
  if (scene.lines.empty() && scene.probes.empty()) return;
  const MomentFields binned = sim.moments(raw, true);
  for (const LineSpec& line : scene.lines) {
    files.push_back(io::line_file(scene.name, line));
    io::write_line(dir / files.back(), line, sim.grid(), binned, sim.bins());
  }
  if (scene.probes.empty()) return;
  files.push_back(io::probe_spectra_file(scene.name));
  io::write_probe_spectra(dir / files.back(), scene.probes, sim.grid(), binned, sim.bins());
  if (!series) return;
  files.push_back(io::probe_series_file(scene.name));
  io::write_probe_series(dir / files.back(), scene.probes.size(), *series);
}

MomentFields moments_of(const Simulation& sim, const std::vector<double>& raw) {
  return sim.moments(raw);
}

/// Error bars when the deck or --estimate-error asks for them and the run converged
/// (an unconverged run's differences would measure the iteration, not the resolution).
std::optional<ErrorEstimate> error_estimate(const RunArguments& args, const Simulation& sim,
                                            const SolveResult& result, const MomentFields& moments,
                                            const Balance& balance, double solve_seconds) {
  if (!result.converged) return std::nullopt;
  if (args.estimate) {
    std::optional<ErrorEstimate> e = args.estimate(sim, moments, balance, solve_seconds);
    if (e && !args.quiet) print_error_estimate(*e);
    return e;
  }
  if (!(args.estimate_error || sim.scene().error_estimate)) return std::nullopt;
  ErrorEstimate e = estimate_errors(args.deck, args.overrides, sim, moments, balance, solve_seconds,
                                    sim.options().threads, !args.quiet, &result.scatter_moments);
  if (!args.quiet) print_error_estimate(e);
  return e;
}

/// The estimated error of G per cell, as the .vti carries it.
std::vector<io::ExtraArray> error_arrays(const std::optional<ErrorEstimate>& e, const Units units) {
  if (!e || e->cell_error.empty()) return {};
  return {{"incident_radiation_error", &e->cell_error,
           io::unit_names(units).radiance_integrated +
               " (estimated |error| of incident_radiation from the companion runs: summary.json "
               "error_estimate)"}};
}

/// What a run ends with: where the output went, then one line saying whether it
/// converged, the method that actually ran, its cost and, where the deck has reference
/// values, the worst error against them.
int finish(const RunArguments& args, const Simulation& sim, const SolveResult& result,
           const Balance& balance, const std::filesystem::path& dir, const MomentFields& moments,
           const io::RunTimings& timings, const io::TransientRecord* transient) {
  const int sweeps = transient ? transient->sweeps : result.sweeps;
  if (!args.quiet) {
    SolveResult all;
    all.sweeps = sweeps;
    all.sweep_seconds = transient ? transient->sweep_seconds : result.sweep_seconds;
    std::printf("output: %s (grind time %.2f ns/unknown/sweep, imbalance %.2e)\n",
                std::filesystem::absolute(dir).string().c_str(), io::grind_time_ns(all, sim.size()),
                balance.relative_imbalance());
    std::string line = result.converged     ? "converged"
                       : result.interrupted ? "interrupted"
                                            : "NOT converged";
    line += ": " + (result.method.empty() ? std::string("none") : result.method);
    char buf[256];
    if (transient) {
      const int done = static_cast<int>(transient->history.size());
      std::snprintf(buf, sizeof buf, "; %d of %d steps to t = %.6g, %d sweeps", done,
                    transient->steps, done ? transient->history.back().time : transient->start,
                    sweeps);
    } else {
      std::snprintf(buf, sizeof buf, "; %d iterations, %d sweeps", result.iterations, sweeps);
    }
    line += buf;
    std::snprintf(buf, sizeof buf, ", %.3g s",
                  timings.setup_seconds + timings.solve_seconds + timings.output_seconds);
    line += buf;
    const ReferenceComparison ref = compare_with_references(sim.scene(), sim.grid(), moments);
    if (ref.compared) {
      std::snprintf(buf, sizeof buf, "; references: worst %.2e at %s, %zu of %zu within %.0e",
                    ref.worst, ref.worst_at.c_str(), ref.within, ref.compared,
                    sim.scene().reference_tolerance);
      line += buf;
    }
    std::printf("%s\n", line.c_str());
  }
  if (result.input_invalid) {  // the deck's fault, found mid-run: a deck error with partial output
    std::fprintf(stderr,
                 "error: %s (output up to the last completed step written, summary labelled "
                 "input_invalid)\n",
                 result.diagnosis.c_str());
    return 1;
  }
  if (!result.converged) {
    std::fprintf(stderr, "error: %s: %s (output written, labelled unconverged)\n",
                 args.deck.c_str(), result.diagnosis.c_str());
    return 2;
  }
  return 0;
}

/// output_dir, checked by rank 0 alone (it alone writes); every rank of a distributed
/// run learns whether to go on. Rank 0 rethrows a refusal; the others return nullopt.
std::optional<std::filesystem::path> output_dir_on_root(const RunArguments& args,
                                                        const Scene& scene,
                                                        const std::vector<std::string>& keep = {}) {
  const bool distributed = linear::rank_count() > 1;
  if (linear::rank() != 0)
    return linear::broadcast_from_root(true) ? std::optional(run_directory(args, scene))
                                             : std::nullopt;
  try {
    std::filesystem::path dir = output_dir(args, scene, keep);
    if (distributed) linear::broadcast_from_root(true);
    return dir;
  } catch (const OutputRefused&) {
    if (distributed) linear::broadcast_from_root(false);
    throw;
  }
}

/// The summary's extra records: the caller's, and for a distributed run how the ranks
/// shared the work.
std::function<void(io::JsonWriter&)> summary_records(const RunArguments& args,
                                                     const RanksRecord* ranks, int dimension) {
  return [&args, ranks, dimension](io::JsonWriter& j) {
    if (args.summary_record) args.summary_record(j);
    if (!ranks) return;
    j.key("parallel").begin_object().field("ranks", ranks->ranks).key("process_grid").begin_array();
    for (int a = 0; a < dimension; ++a) j.value(ranks->process_grid[static_cast<std::size_t>(a)]);
    j.end_array()
        .field("cells_per_rank", ranks->cells)
        .field("sweep_seconds_per_rank", ranks->sweep_seconds)
        .field("solve_seconds_per_rank", ranks->solve_seconds)
        .field("load_imbalance", ranks->load_imbalance())
        .end_object();
  };
}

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
  timings.output_seconds = since(t_out) + pieces_seconds;
  io::write_summary(dir / "summary.json", sim, result, moments, balance, timings, nullptr, files,
                    estimate ? &*estimate : nullptr, record);
  return finish(args, sim, result, balance, dir, moments, timings, nullptr);
}

int run_transient(const RunArguments& args, Simulation& sim, io::RunTimings timings) {
  const Scene& scene = sim.scene();
  // Across ranks each steps its block (solver/app/distributed.hpp); rank 0 gathers every
  // time level and writes it with the whole scene.
  const bool distributed = linear::rank_count() > 1, root = linear::rank() == 0;
  std::unique_ptr<RankBlock> block;
  if (distributed) block = std::make_unique<RankBlock>(sim, sim.options().threads);
  TimeStepper stepper(distributed ? block->simulation() : sim);
  io::TransientRecord record{scene.time.scheme == TimeScheme::bdf2 ? "bdf2" : "backward_euler",
                             stepper.step_length(),
                             scene.time.start,
                             scene.time.end,
                             stepper.step_count(),
                             {},
                             {},
                             0.0,
                             0,
                             0};
  const std::string fingerprint =
      io::run_fingerprint(args.deck, args.overrides, sim.size().unknowns(), stepper.step_count(),
                          stepper.step_length(), sim.options().threads);
  std::vector<std::pair<double, std::string>> pvd;
  std::vector<io::ProbeSample> series;  // the probes at every time level: a time series
  std::vector<double> last_moments =    // until a step completes
      distributed
          ? block->gather(stepper.initial_moments(), static_cast<std::size_t>(kOutputMoments))
          : stepper.initial_moments();
  Balance last_balance;
  std::vector<std::string> keep;
  if (!args.restart_dir.empty()) {  // continue where the checkpoint left off
    if (!args.out_dir.empty() &&
        std::filesystem::path(args.out_dir) != std::filesystem::path(args.restart_dir))
      throw RestartRefused("--restart writes into the checkpoint's directory " + args.restart_dir +
                           "; drop --out");
    io::Checkpoint c;
    try {
      c = io::read_checkpoint(std::filesystem::path(args.restart_dir) /
                              (scene.name + ".checkpoint"));
    } catch (const std::runtime_error& e) {
      throw RestartRefused(e.what());
    }
    if (c.fingerprint != fingerprint)
      throw RestartRefused("the checkpoint in " + args.restart_dir + " is of another run (" +
                           c.fingerprint + "; this one: " + fingerprint +
                           "): restart with the same deck, --set options and --threads");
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
    record.output_times = std::move(c.record.output_times);
    record.history = std::move(c.record.history);
    record.sweeps = c.record.sweeps;
    record.sweep_seconds = c.record.sweep_seconds;
    record.restarted_from = from;
    pvd = std::move(c.pvd);
    series = std::move(c.series);
    last_moments = std::move(c.last_moments);
    last_balance = c.last_balance;
    for (const auto& level : pvd) keep.push_back(level.second);
    if (!args.quiet)
      std::printf("restart: from step %d of %d (t = %.6g)\n", from, stepper.step_count(),
                  record.history.back().time);
  }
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
    if (root) record.output_times.push_back(t);
    if (scene.write_vtk) {
      const int level = static_cast<int>(pvd.size());
      pvd.push_back(
          {t, pieces ? block->write_pieces(dir, level, t, block_raw)
                     : io::write_vti(dir, scene.name, level, t, sim.grid(), moments_of(sim, raw),
                                     sim.materials(), sim.bins(), scene.units)
                           .filename()
                           .string()});
      if (root) io::write_pvd(dir, scene.name, pvd);
    }
    output_seconds += since(t0);
  };
  if (args.restart_dir.empty()) {
    write(scene.time.start, last_moments, stepper.initial_moments());
    if (root && !scene.probes.empty())
      series.push_back(io::sample_probes(scene.time.start, scene.probes, sim.grid(),
                                         moments_of(sim, last_moments)));
  }
  const int every = scene.time.checkpoint_every;
  auto checkpoint = [&](TimeStepper::State state) {
    const auto t0 = Clock::now();
    io::write_checkpoint(
        dir / (scene.name + ".checkpoint"),
        {fingerprint, std::move(state), record, pvd, series, last_moments, last_balance});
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
    record.history.push_back({r.time, r.result.iterations, r.result.converged,
                              balance.relative_imbalance(), balance.storage});
    record.sweeps += r.result.sweeps;
    record.sweep_seconds += r.result.sweep_seconds;
    last_moments = std::move(raw);
    last_balance = balance;
    if (!scene.probes.empty())
      series.push_back(
          io::sample_probes(r.time, scene.probes, sim.grid(), moments_of(sim, last_moments)));
    if (!args.quiet && isatty(fileno(stderr)))
      std::fprintf(stderr, "\r  step %d/%d  t = %.6g  iterations %d      ", r.step,
                   stepper.step_count(), r.time, r.result.iterations);
    if (output_now) write(r.time, last_moments, r.result.moments);
    if (checkpoint_now) checkpoint(std::move(state));
  });
  if (!args.quiet && isatty(fileno(stderr))) std::fputc('\n', stderr);
  RanksRecord ranks;
  if (distributed) {
    sum_faces_over_ranks(result);
    ranks.ranks = linear::rank_count();
    ranks.process_grid = block->decomposition().ranks;
    ranks.cells =
        linear::gather_on_root({static_cast<double>(block->simulation().grid().cell_count())});
    ranks.sweep_seconds = linear::gather_on_root({own_sweep_seconds});
    ranks.solve_seconds = linear::gather_on_root({since(t_solve)});
    if (!root) return result.converged ? 0 : 2;
  }
  std::vector<std::string> files;
  if (scene.write_vtk) {
    files.push_back(scene.name + ".pvd");
    for (const auto& level : pvd)
      for (const std::string& f : levels_listed(dir, scene.name, {level.second}))
        files.push_back(f);
  }
  if (std::filesystem::exists(dir / (scene.name + ".checkpoint")))
    files.push_back(scene.name + ".checkpoint");
  const auto t_csv = Clock::now();
  write_csv_files(dir, sim, last_moments, &series, files);
  output_seconds += since(t_csv);
  timings.solve_seconds = since(t_solve) - output_seconds;
  timings.output_seconds = output_seconds;
  const MomentFields final_moments = moments_of(sim, last_moments);
  const bool completed = static_cast<int>(record.history.size()) == stepper.step_count();
  const std::optional<ErrorEstimate> estimate =
      completed ? error_estimate(args, sim, result, final_moments, last_balance,
                                 timings.setup_seconds + timings.solve_seconds)
                : std::nullopt;
  if (estimate && !estimate->cell_error.empty() &&
      scene.write_vtk)  // the final time level again, now with its error (this run wrote it)
    io::write_vti(dir, scene.name, static_cast<int>(pvd.size()) - 1, pvd.back().first, sim.grid(),
                  final_moments, sim.materials(), sim.bins(), scene.units,
                  error_arrays(estimate, scene.units));
  io::write_summary(dir / "summary.json", sim, result, final_moments, last_balance, timings,
                    &record, files, estimate ? &*estimate : nullptr,
                    summary_records(args, distributed ? &ranks : nullptr, scene.dimension));
  return finish(args, sim, result, last_balance, dir, final_moments, timings, &record);
}

}  // namespace

int run_command(const RunArguments& args) {
  const auto t_setup = Clock::now();
  std::unique_ptr<Simulation> sim;
  try {
    Scene scene = io::read_deck(args.deck, args.overrides);
    const int threads = thread_count(args.threads);
    check_least_memory(scene, memory_bounds(scene, threads));
    apply_order_choice(scene, threads);
    sim = std::make_unique<Simulation>(scene, threads);
    sim->check_fields_over_time(kTimeSamples);
    check_memory(*sim);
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
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
      }
      check_distributable(*sim, *decomposition);
    }
    return sim->scene().time.transient ? run_transient(args, *sim, timings)
                                       : run_steady(args, *sim, timings);
  } catch (const OutputRefused& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const RestartRefused& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const DistributedRefused& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    // One rank's failure mid-run would leave the others waiting on it.
    if (linear::rank_count() > 1) linear::abort_all_ranks(3);
    return 3;
  }
}

}  // namespace ordinate::app
