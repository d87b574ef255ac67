#include "solver/app/study.hpp"

#include <omp.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>

#include "solver/app/commands.hpp"
#include "solver/app/companions.hpp"
#include "solver/app/cost_estimate.hpp"
#include "solver/app/distributed.hpp"
#include "solver/app/observed_order.hpp"
#include "solver/app/refinement.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/probes.hpp"
#include "solver/core/simulation.hpp"
#include "solver/core/time_stepper.hpp"
#include "solver/io/atomic_file.hpp"
#include "solver/io/deck_reader.hpp"
#include "solver/io/json_writer.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"

namespace ordinate::app {
namespace {

struct StudyRun {
  std::string axis, scheme, resolution;
  int level;
  double spacing;  // the axis's resolution as one number: h, 1/sqrt(ordinates), 1/bins
  std::size_t unknowns, memory_bytes;
  double wall_seconds;  // the minimum over `repeats` runs
  int repeats;
  int iterations;
  bool converged;
  std::vector<double> functionals;
  double error = NAN, order = NAN;
};

/// The probes' and averages' G (as the error estimate names them), or the mean G.
std::vector<double> functionals(const Simulation& sim, const MomentFields& m) {
  std::vector<double> f;
  for (const NamedOutput& o : named_outputs(sim, m, Balance{}, true))
    if (o.key.rfind("probe ", 0) == 0 || o.key.rfind("average ", 0) == 0) f.push_back(o.value);
  if (f.empty()) {
    double mean = 0.0;
    for (double g : m.incident_radiation) mean += g;
    f.push_back(mean / static_cast<double>(m.incident_radiation.size()));
  }
  return f;
}

/// How a curve's errors were measured, and its observed order.
struct CurveErrors {
  std::string against;  // "reference", "richardson", or why neither applies
  double order = NAN;   // least squares over the printed errors
  std::string order_from;
  /// Richardson: the order of the first functional's differences on the three coarsest
  /// levels, a check independent of the extrapolation when there are four or more.
  double difference_order = NAN;
  std::string pre_asymptotic;  // why the order is not to be trusted yet; empty: settled
};

/// The curve's orders from its printed errors (observed_order.hpp).
void fit_orders(std::vector<StudyRun*>& curve, CurveErrors& out) {
  std::vector<double> spacing, error;
  for (const StudyRun* r : curve) spacing.push_back(r->spacing), error.push_back(r->error);
  const OrderFit fit = fit_order(spacing, error, out.difference_order);
  for (std::size_t l = 0; l < curve.size(); ++l) curve[l]->order = fit.level_orders[l];
  out.order = fit.order;
  out.order_from = fit.from;
  out.pre_asymptotic = fit.pre_asymptotic;
}

/// Errors of one curve: against references when the deck has them for every functional,
/// otherwise against the Richardson extrapolation of the three finest levels. Either way
/// the printed orders come from the printed errors (fit_orders); with Richardson the
/// differences of the three coarsest levels give a second order, independent of the
/// extrapolation with four or more levels, which a disagreement flags.
CurveErrors assign_errors(std::vector<StudyRun*>& curve, const std::vector<double>& references) {
  const std::size_t nf = curve.front()->functionals.size();
  std::vector<double> target = references;
  CurveErrors out{"reference", NAN, "", NAN, ""};
  if (target.size() != nf) {
    out.against = "richardson";
    target.assign(nf, NAN);
    if (curve.size() < 3) return {"richardson (needs 3 levels)", NAN, "", NAN, "needs 3 levels"};
    const auto& q1 = curve[curve.size() - 3]->functionals;
    const auto& q2 = curve[curve.size() - 2]->functionals;
    const auto& q3 = curve[curve.size() - 1]->functionals;
    for (std::size_t i = 0; i < nf; ++i) {
      const double d1 = q2[i] - q1[i], d2 = q3[i] - q2[i];
      const double ratio = d1 / d2;
      target[i] = (std::isfinite(ratio) && ratio > 1.0) ? q3[i] + d2 / (ratio - 1.0) : q3[i];
    }
    const auto& c1 = curve[0]->functionals;
    const auto& c2 = curve[1]->functionals;
    const auto& c3 = curve[2]->functionals;
    out.difference_order = std::log(std::abs((c2[0] - c1[0]) / (c3[0] - c2[0]))) /
                           std::log(curve[0]->spacing / curve[1]->spacing);
  }
  for (StudyRun* r : curve) {
    double e = 0.0;
    for (std::size_t i = 0; i < nf; ++i)
      e = std::max(e,
                   std::abs(r->functionals[i] - target[i]) / std::max(std::abs(target[i]), 1e-300));
    r->error = e;
  }
  fit_orders(curve, out);
  if (out.against == "richardson" && curve.size() < 4 && out.pre_asymptotic.empty())
    out.pre_asymptotic =
        "three levels against their own extrapolation: the orders cannot disagree, so nothing "
        "checks them (a fourth level would)";
  if (out.against == "richardson")
    out.order_from += curve.size() >= 4 ? " against the extrapolation (the coarsest differences "
                                          "independent of it)"
                                        : " against the extrapolation (the coarsest differences "
                                          "use the same three levels: not independent)";
  return out;
}

using Curves = std::vector<std::pair<std::string, CurveErrors>>;

/// Refuses a study before its first run: unknown axes or schemes, too few levels, and a
/// coarsest or finest level that is not a valid deck (rather than after hours of the
/// coarser ones).
void check_study(const StudyArguments& args, const Scene& base) {
  for (const auto& axis : args.axes) {
    if (axis != "space" && axis != "angle" && axis != "frequency" && axis != "time" &&
        axis != "rays")
      throw io::DeckError("--refine: unknown axis '" + axis +
                          "' (space, angle, frequency, time, rays)");
    if (axis == "rays" && base.first_collision == FirstCollisionMode::off)
      throw io::DeckError("--refine rays: " + args.deck +
                          " turns the first-collision source off "
                          "(solver.first_collision = \"off\"); rays are what it traces");
    if (axis == "time" && !base.time.transient)
      throw io::DeckError("--refine time: " + args.deck +
                          " is a steady problem (problem.mode = \"steady\"); "
                          "time refinement needs a transient deck");
  }
  for (const auto& s : args.schemes)
    if (s != "step" && s != "diamond" && s != "second_order" && s != "upwind")
      throw io::DeckError(
          "--schemes: unknown scheme '" + s +
          "' (step, diamond in space; second_order, upwind for refraction's angular values)");
  if (args.levels < 2) throw io::DeckError("--levels must be at least 2");
  // The coarsest and finest level of every axis must be valid decks: refused here,
  // before the first run, rather than after hours of the coarser ones.
  for (const auto& axis : args.axes)
    for (int l : {-args.coarsen, args.levels - args.coarsen - 1}) {
      auto overrides = args.overrides;
      std::string resolution;
      try {
        const Refinement level = refine(base, axis, l);
        resolution = level.resolution;
        for (const auto& o : level.overrides) overrides.push_back(o);
        io::read_deck(args.deck, overrides);
      } catch (const io::DeckError& e) {
        throw io::DeckError("--refine " + axis + " --levels " + std::to_string(args.levels) +
                            " --coarsen " + std::to_string(args.coarsen) + ": level " +
                            std::to_string(l) + " (" + resolution +
                            ") is not a valid deck: " + e.what());
      }
    }
  // Every level must differ from the next: a coarsening that clamps (a grid of one cell,
  // the fewest ordinates) would repeat a level and report a spurious error of 0.
  for (const auto& axis : args.axes)
    for (int l = -args.coarsen; l + 1 < args.levels - args.coarsen; ++l) {
      const std::string here = refine(base, axis, l).resolution,
                        next = refine(base, axis, l + 1).resolution;
      if (here == next)
        throw io::DeckError("--refine " + axis + " --levels " + std::to_string(args.levels) +
                            " --coarsen " + std::to_string(args.coarsen) + ": levels " +
                            std::to_string(l) + " and " + std::to_string(l + 1) +
                            " have the same resolution (" + here +
                            "): the deck cannot be coarsened that far along " + axis);
    }
}

/// One level of one curve, solved `args.repeats` times from scratch (timed as the
/// minimum: machines are noisy) and its functionals taken.
StudyRun run_level(const StudyArguments& args, const Scene& base, const std::string& axis,
                   const std::string& scheme, int l, int threads) {
  const bool distributed = linear::rank_count() > 1, root = linear::rank() == 0;
  StudyRun r{axis, scheme, "", l, 0.0, 0, 0, 0.0, 0, 0, false, {}};
  auto overrides = args.overrides;
  // A spatial scheme, or refraction's angular one (with the deck's spatial scheme).
  const bool angular = scheme == "second_order" || scheme == "upwind";
  overrides.push_back((angular ? "solver.angular_scheme=" : "solver.scheme=") + scheme);
  const Refinement level = refine(base, axis, l);
  r.resolution = level.resolution;
  r.spacing = level.spacing;
  for (const auto& o : level.overrides) overrides.push_back(o);
  Scene scene = io::read_deck(args.deck, overrides);
  apply_order_choice(scene, threads);  // as a run of this level would
  Simulation sim(scene, threads);
  if (distributed) {  // each level split across the ranks as a run of it would be
    if (scene.time.transient)
      throw DistributedRefused(
          "a study of a transient deck is not yet distributed across ranks: run it as one "
          "process");
    check_distributable(sim, linear::decompose(scene.dimension, scene.cells, scene.process_grid,
                                               scene.process_grid_where));
  }
  if (axis == "rays" && !sim.first_collision())
    throw io::DeckError("--refine rays: " + args.deck +
                        " has no first-collision source (its effects report "
                        "says why: solver.first_collision)");
  // Timed as the minimum of repeated solves (machines are noisy; the minimum is the
  // least disturbed), each from scratch; a level past 10 s is not repeated.
  SolveResult result;
  r.wall_seconds = INFINITY;
  for (int repeat = 0; repeat < args.repeats; ++repeat) {
    const auto t0 = std::chrono::steady_clock::now();
    if (sim.scene().time.transient) {  // the functionals of the final time
      TimeStepper stepper(sim);
      result = stepper.run([](const StepReport&) {});
    } else if (distributed) {
      RanksRecord ranks;
      result = solve_distributed(sim, threads, {}, ranks);
    } else {
      result = sim.solve();
    }
    // The slowest rank's time: every rank repeats a level as often.
    const double seconds = linear::max_over_ranks(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    r.wall_seconds = std::min(r.wall_seconds, seconds);
    r.repeats = repeat + 1;
    if (seconds > 10.0) break;
  }
  r.unknowns = sim.size().unknowns();
  r.memory_bytes = sim.size().memory_bytes;
  r.iterations = result.iterations;
  r.converged = result.converged;
  if (root)
    r.functionals = functionals(sim, sim.moments(result.moments));  // rank 0 holds the moments
  if (!args.quiet)
    std::fprintf(stderr, "  %-9s %-7s level %2d  %-22s %10zu unknowns  %8.3f s\n", axis.c_str(),
                 scheme.c_str(), l, r.resolution.c_str(), r.unknowns, r.wall_seconds);
  return r;
}

void write_study_csv(const std::filesystem::path& dir, const std::vector<StudyRun>& runs,
                     const Curves& curves_method) {
  std::ostringstream csv;
  csv << "axis,scheme,level,resolution,spacing,unknowns,memory_bytes,wall_seconds,repeats,"
         "iterations,converged,error,"
         "observed_order,error_against,curve_order,curve_pre_asymptotic\n";
  // An order the levels do not give (the first level's, a curve without errors) is left
  // empty rather than written as nan.
  const auto number = [](double v) { return std::isfinite(v) ? exact_number(v) : std::string(); };
  for (const auto& r : runs) {
    CurveErrors method;
    for (const auto& [k, v] : curves_method)
      if (k == r.axis + "/" + r.scheme) method = v;
    csv << r.axis << ',' << r.scheme << ',' << r.level << ",\"" << r.resolution << "\","
        << exact_number(r.spacing) << ',' << r.unknowns << ',' << r.memory_bytes << ','
        << exact_number(r.wall_seconds) << ',' << r.repeats << ',' << r.iterations << ','
        << (r.converged ? "true" : "false") << ',' << exact_number(r.error) << ','
        << number(r.order) << ',' << method.against << ',' << number(method.order) << ','
        << (method.pre_asymptotic.empty() ? "false" : "true") << '\n';
  }
  io::write_file_atomically(dir / "study.csv", csv.str());  // replaces a link, never follows it
}

void write_study_json(const std::filesystem::path& dir, const StudyArguments& args,
                      const Scene& base, int threads, const std::vector<StudyRun>& runs,
                      const Curves& curves_method, const std::vector<double>& references) {
  std::ostringstream out;
  io::JsonWriter j(out);
  j.begin_object()
      .field("ordinate_study", 1)
      .field("deck", args.deck)
      .field("name", base.name)
      .field("threads", threads);
  j.field("ranks", linear::rank_count());
  j.field("functionals", references.empty()
                             ? "probe and average G (or mean G), max relative error"
                             : "probe and average G against the deck's reference values");
  j.key("runs").begin_array();
  for (const auto& r : runs) {
    j.begin_object().field("axis", r.axis).field("scheme", r.scheme).field("level", r.level);
    j.field("resolution", r.resolution).field("spacing", r.spacing).field("unknowns", r.unknowns);
    j.field("memory_bytes_estimate", r.memory_bytes)
        .field("wall_seconds", r.wall_seconds)
        .field("repeats", r.repeats);
    j.field("iterations", r.iterations).field("converged", r.converged).field("error", r.error);
    j.field("observed_order", r.order).field("functionals", r.functionals).end_object();
  }
  j.end_array();
  j.key("error_against").begin_object();
  for (const auto& [k, v] : curves_method) j.field(k, v.against);
  j.end_object();
  j.key("observed_order").begin_object();  // per curve, and what it was computed from
  for (const auto& [k, v] : curves_method) {
    j.key(k).begin_object().field("order", v.order).field("from", v.order_from);
    if (std::isfinite(v.difference_order)) j.field("difference_order", v.difference_order);
    j.field("pre_asymptotic", !v.pre_asymptotic.empty());
    if (!v.pre_asymptotic.empty()) j.field("why", v.pre_asymptotic);
    j.end_object();
  }
  j.end_object();
  j.field("timing", "minimum of up to " + std::to_string(args.repeats) +
                        " runs per level (a level past 10 s runs once)");
  j.end_object();
  out << '\n';
  io::write_file_atomically(dir / "study.json", out.str());
}

void print_study(const std::vector<StudyRun>& runs, const Curves& curves_method, int repeats) {
  std::printf("%-9s %-7s %5s  %-22s %10s %9s %11s %7s\n", "axis", "scheme", "level", "resolution",
              "unknowns", "wall s", "error", "order");
  for (const auto& r : runs) {
    char order[16] = "      -";  // the first level has no predecessor to take an order from
    if (std::isfinite(r.order)) std::snprintf(order, sizeof order, "%7.2f", r.order);
    std::printf("%-9s %-7s %5d  %-22s %10zu %9.3f %11.3e %s\n", r.axis.c_str(), r.scheme.c_str(),
                r.level, r.resolution.c_str(), r.unknowns, r.wall_seconds, r.error, order);
  }
  for (const auto& [k, v] : curves_method) {
    std::printf("  %s: error against %s; observed order %.2f from the %s", k.c_str(),
                v.against.c_str(), v.order, v.order_from.c_str());
    if (std::isfinite(v.difference_order))
      std::printf("; the coarsest differences give %.2f", v.difference_order);
    if (!v.pre_asymptotic.empty()) std::printf("; PRE-ASYMPTOTIC: %s", v.pre_asymptotic.c_str());
    std::printf("\n");
  }
  std::printf("  wall time: the minimum of up to %d runs per level\n", repeats);
}

}  // namespace

/// The study's output directory, checked and made before the first level; removed again
/// if the study stops before it writes (a level refused): a study that writes nothing
/// leaves nothing.
struct StudyDirectory {
  std::filesystem::path dir;
  bool made = false, used = false;
  explicit StudyDirectory(std::filesystem::path where) : dir(std::move(where)) {}
  StudyDirectory(const StudyDirectory&) = delete;
  StudyDirectory& operator=(const StudyDirectory&) = delete;
  ~StudyDirectory() {
    std::error_code ignored;
    if (made && !used) std::filesystem::remove(dir, ignored);  // only while it is empty
  }
  /// False, having said why, where the directory cannot be made or holds study files
  /// that no study wrote (a study replaces only a study's: its study.json says so).
  bool prepare() {
    bool any = false;
    for (const char* f : {"study.csv", "study.json", "work_precision.png", "convergence.png"})
      any = any || std::filesystem::is_symlink(dir / f) || std::filesystem::exists(dir / f);
    if (any) {
      std::ifstream in(dir / "study.json");
      const std::string text((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
      const nlohmann::json doc = io::parse_json(text);
      if (std::filesystem::is_symlink(dir / "study.json") || !doc.is_object() ||
          !doc.contains("ordinate_study")) {
        std::fprintf(stderr,
                     "error: %s holds study files that no earlier study wrote (study.json is "
                     "missing or not a study's): a study would overwrite them; move them or "
                     "choose another --out\n",
                     dir.string().c_str());
        return false;
      }
    }
    std::error_code error;
    made = !std::filesystem::exists(dir);
    std::filesystem::create_directories(dir, error);
    if (error || !std::filesystem::is_directory(dir)) {
      std::fprintf(stderr, "error: cannot create the study's output directory %s: %s\n",
                   dir.string().c_str(), error ? error.message().c_str() : "not a directory");
      return false;
    }
    return true;
  }
};

/// Runs a program with these arguments (no shell) and waits: its exit status, or -1.
static int run_program(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, args[0], nullptr, nullptr, args.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(child, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int study_command(const StudyArguments& args) {
  Scene base;
  try {
    base = io::read_deck(args.deck, args.overrides);
    check_study(args, base);
  } catch (const io::DeckError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  // The output directory before the first level is solved: one that cannot be made, or
  // that holds study files no study wrote, fails now, not after every level.
  const std::filesystem::path dir = args.out_dir.empty()
                                        ? std::filesystem::path("runs") / (base.name + "_study")
                                        : std::filesystem::path(args.out_dir);
  StudyDirectory made_dir{dir};
  if (linear::rank() == 0 && !made_dir.prepare()) return 1;
  const int threads = thread_count(args.threads);
  std::vector<double> references;
  bool all_referenced = base.probe_references.size() == base.probes.size();
  references = base.probe_references;
  for (const auto& a : base.averages) {
    all_referenced = all_referenced && a.reference.has_value();
    if (a.reference) references.push_back(*a.reference);
  }
  if (!all_referenced || references.empty()) references.clear();
  const std::vector<std::string> schemes =
      args.schemes.empty()
          ? std::vector<std::string>{base.scheme == SpatialScheme::step ? "step" : "diamond"}
          : args.schemes;

  std::vector<StudyRun> runs;
  Curves curves_method;
  const bool distributed = linear::rank_count() > 1, root = linear::rank() == 0;
  bool all_converged = true;
  try {
    for (const auto& axis : args.axes)
      for (const auto& scheme : schemes) {
        for (int l = -args.coarsen; l < args.levels - args.coarsen; ++l) {
          StudyRun r = run_level(args, base, axis, scheme, l, threads);
          all_converged = all_converged && r.converged;
          runs.push_back(std::move(r));
        }
        std::vector<StudyRun*> curve;
        for (auto& r : runs)
          if (r.axis == axis && r.scheme == scheme) curve.push_back(&r);
        if (root) curves_method.push_back({axis + "/" + scheme, assign_errors(curve, references)});
      }
  } catch (const io::DeckError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const DistributedRefused& e) {
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    return 1;
  } catch (
      const std::invalid_argument& e) {  // a level the ranks cannot split: the same on every rank
    std::fprintf(stderr, "error: %s: %s\n", args.deck.c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    if (distributed)
      linear::abort_all_ranks(3);  // one rank's failure mid-solve would leave the others waiting
    return 1;
  }
  if (!root) return all_converged ? 0 : 2;  // rank 0 writes and prints

  made_dir.used = true;
  write_study_csv(dir, runs, curves_method);
  write_study_json(dir, args, base, threads, runs, curves_method, references);

  print_study(runs, curves_method, args.repeats);

  // The plots by the script itself, its arguments passed as they are (no shell: a
  // directory name is never a command).
  const std::string script = std::string(ORDINATE_SCRIPTS_DIR) + "/plot_study.py";
  if (run_program({"/usr/bin/python3", script, dir.string()}) != 0) {
    std::fprintf(stderr, "error: the plots failed (/usr/bin/python3 %s %s)\n", script.c_str(),
                 dir.string().c_str());
    return 3;
  }
  std::printf("output: %s\n", std::filesystem::absolute(dir).string().c_str());
  if (!all_converged) {
    std::fprintf(stderr, "error: some runs did not converge (see study.csv)\n");
    return 2;
  }
  return 0;
}

}  // namespace ordinate::app
