#pragma once
// The `run` and `check` commands, independent of how the command line is parsed.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "solver/core/effects.hpp"
#include "solver/core/error_estimate.hpp"
#include "solver/core/problem_size.hpp"
#include "solver/core/simulation.hpp"

namespace ordinate::io {
class JsonWriter;
}

namespace ordinate::app {

struct RunArguments {
  std::string deck;
  /// The deck's text where it comes from a program rather than a file (Python's dict
  /// decks): read as if it were the file `deck`, which messages name.
  std::string deck_text;
  std::string out_dir;  // empty: runs/<problem.name>
  int threads = 0;      // 0: OpenMP's default
  std::vector<std::string> overrides;
  bool quiet = false;
  bool estimate_error =
      false;                // run: error bars from companions (or the deck's solver.error_estimate)
  std::string restart_dir;  // run: continue from DIR/NAME.checkpoint, writing into DIR
  /// check: the most field memory (MiB) it evaluates and keeps for an exact report;
  /// 0: min(1 GiB, a quarter of the memory available). Larger scenes are validated
  /// slab by slab and reported with memory bounds.
  std::size_t field_memory_mib = 0;
  /// --target-error: the relative error the run's target outputs must meet (0: none).
  double target_error = 0.0;
  /// Set by --target-error for the runs it chooses: called after a converged solve in
  /// place of the companions' estimate (what it returns is reported and written as the
  /// run's error estimate), and a record added to summary.json.
  std::function<std::optional<ErrorEstimate>(const Simulation&, const MomentFields&, const Balance&,
                                             double seconds)>
      estimate;
  std::function<void(io::JsonWriter&)> summary_record;
  /// Where set, a refused or failed command's message goes here instead of to stderr
  /// (the Python module raises it; solver/python).
  std::string* failure = nullptr;
};

/// The deck of `args` (its file, or deck_text as if it were that file), with the overrides.
Scene read_scene(const RunArguments& args);
/// "error: MESSAGE" on stderr, or MESSAGE into args.failure where the caller takes it.
void report_failure(const RunArguments& args, const std::string& message);

/// Exit codes: 0 converged and written; 1 bad deck or input; 2 not converged (output
/// written and labelled unconverged); 3 any other failure.
int run_command(const RunArguments& args);
int check_command(const RunArguments& args);

/// What `check` reports, as data (the Python module's Plan): the deck's size, effects,
/// warnings, and the time estimate from a pilot; `refusal` says why a run would not fit
/// in memory (empty: it fits). Throws io::DeckError or MaterialError for a bad deck.
struct CheckedPlan {
  std::string name;
  int dimension = 0, threads = 0;
  ProblemSize size{};
  std::vector<Effect> effects;
  std::vector<std::string> beams, warnings;
  std::string refusal;
  double estimated_seconds = 0.0, grind_ns = 0.0, sweeps = 0.0;
  int solves = 1;
  bool pilot_converged = false;
};
CheckedPlan plan_of(const RunArguments& args);

/// The threads a run uses for --threads N (0: all), at most the hardware threads.
int thread_count(int requested);

}  // namespace ordinate::app
