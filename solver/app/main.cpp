// ordinate: command line entry point. The only file that includes CLI11.

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <string>

#include "solver/app/commands.hpp"
#include "solver/app/study.hpp"
#include "solver/app/target_error.hpp"
#include "solver/io/build_id.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/problem/interruption.hpp"

namespace {

/// The first SIGINT or SIGTERM asks the run to stop at its next iteration and write what
/// it has (labelled interrupted); a second one ends the process at once.
extern "C" void stop_on_signal(int signal) {
  ordinate::request_stop();
  std::signal(signal, SIG_DFL);
}

/// The deck and the options `run` and `check` share.
void add_common(CLI::App* sub, ordinate::app::RunArguments& args) {
  sub->add_option("deck", args.deck, "input deck (TOML)")->required()->check(CLI::ExistingFile);
  sub->add_option("--set", args.overrides, "override a deck key: key.path=value (repeatable)");
  sub->add_option("--threads", args.threads, "OpenMP threads (default: all)")
      ->check(CLI::NonNegativeNumber);
}

CLI::App* add_run(CLI::App& cli, ordinate::app::RunArguments& args) {
  CLI::App* run = cli.add_subcommand("run", "solve a deck and write its output");
  add_common(run, args);
  run->add_option("--out", args.out_dir, "output directory (default: runs/<problem.name>)");
  run->add_flag("--quiet", args.quiet, "no progress or summary on the terminal");
  run->add_option(
         "--target-error", args.target_error,
         "choose the resolution whose estimated relative error on the target outputs (probes and "
         "averages, "
         "or output.target) meets EPS: pilot = the deck, then the cheapest predicted resolution")
      ->check(CLI::Range(1e-12, 0.5));
  run->add_flag("--estimate-error", args.estimate_error,
                "error bars from coarser companion runs along each axis (as solver.error_estimate "
                "= \"companions\")");
  run->add_option("--restart", args.restart_dir,
                  "continue a transient run from DIR/NAME.checkpoint (output.checkpoint_every), "
                  "writing into DIR")
      ->check(CLI::ExistingDirectory);
  return run;
}

CLI::App* add_check(CLI::App& cli, ordinate::app::RunArguments& args) {
  CLI::App* check = cli.add_subcommand("check", "validate a deck and print its size and effects");
  add_common(check, args);
  check
      ->add_option("--field-memory", args.field_memory_mib,
                   "MiB of fields check may hold for an exact report (default: min(1024, a quarter "
                   "of the free "
                   "memory)); larger scenes are checked slab by slab")
      ->check(CLI::PositiveNumber);
  check
      ->add_option("--target-error", args.target_error,
                   "solve the pilot (the deck) with its companions and print the resolution run "
                   "--target-error "
                   "would choose, its predicted error, time and memory")
      ->check(CLI::Range(1e-12, 0.5));

  return check;
}

CLI::App* add_study(CLI::App& cli, ordinate::app::StudyArguments& study_args) {
  CLI::App* study =
      cli.add_subcommand("study", "refine axes and schemes; tables and work-precision plots");
  study->add_option("deck", study_args.deck, "input deck (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  study->add_option("--refine", study_args.axes, "axes: space,angle,frequency,time")
      ->delimiter(',')
      ->required();
  study
      ->add_option("--schemes", study_args.schemes,
                   "schemes to compare: step,diamond (space) or second_order,upwind (refraction's "
                   "angular values)")
      ->delimiter(',');
  study->add_option("--levels", study_args.levels, "refinement levels per axis (default 4)");
  study->add_option("--coarsen", study_args.coarsen,
                    "start this many halvings below the deck (default 0)");
  study->add_option("--out", study_args.out_dir, "output directory (default: runs/<name>_study)");
  study->add_option("--threads", study_args.threads, "OpenMP threads (default: all)");
  study->add_option("--set", study_args.overrides,
                    "override a deck key: key.path=value (repeatable)");
  study->add_flag("--quiet", study_args.quiet, "no per-run progress");
  study
      ->add_option(
          "--repeats", study_args.repeats,
          "time each level as the minimum of N runs (default 3; a level past 10 s runs once)")
      ->check(CLI::Range(1, 100));

  return study;
}

/// Under mpirun every rank starts MPI together, and only rank 0 speaks (every rank
/// reaches the same verdict on a deck, so the others' messages would only repeat it).
/// `check` reports the decomposition, `run` and `study` solve scenes split across ranks
/// (solver/app/distributed.hpp); --target-error is refused before any rank reads the
/// deck. False: the command is refused (the message is printed).
bool start_ranks(bool check, bool whole_run) {
  if (ordinate::linear::launched_by_mpi()) {
    ordinate::linear::ensure_petsc();
    if (ordinate::linear::rank() > 0) {
      std::freopen("/dev/null", "w", stdout);
      std::freopen("/dev/null", "w", stderr);
    }
    const int ranks = ordinate::linear::rank_count();
    if (ranks > 1 && !check && !whole_run) {
      std::fprintf(
          stderr,
          "ordinate: error: started on %d MPI ranks, but %s is not yet distributed across ranks: "
          "run it "
          "as one process (without mpirun, or mpirun -np 1) and give it the machine's cores with "
          "--threads\n",
          ranks, "--target-error");
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, stop_on_signal);
  std::signal(SIGTERM, stop_on_signal);
  // Past a file-size limit a write must fail (EFBIG) into the error path that names the
  // file and removes its temporary, not kill the run after its whole solve.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App cli{"Ordinate: phase-space radiative transfer solver"};
  cli.require_subcommand(1);
  cli.set_version_flag("--version", std::string("ordinate ") + ORDINATE_VERSION + " (commit " +
                                        ordinate::build_commit() + ")");
  ordinate::app::RunArguments args;

  CLI::App* run = add_run(cli, args);
  CLI::App* check = add_check(cli, args);
  ordinate::app::StudyArguments study_args;
  CLI::App* study = add_study(cli, study_args);
  // Command-line errors exit 1 like deck errors (CLI11's own codes are 105-114); --help 0.
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : 1;
  }
  const bool whole_run = (run->parsed() || study->parsed()) && args.target_error <= 0.0;
  if (!start_ranks(check->parsed(), whole_run)) return 1;
  if (study->parsed()) return ordinate::app::study_command(study_args);
  if (run->parsed())
    return args.target_error > 0.0 ? ordinate::app::run_to_target(args)
                                   : ordinate::app::run_command(args);
  return args.target_error > 0.0 ? ordinate::app::plan_to_target(args)
                                 : ordinate::app::check_command(args);
}
