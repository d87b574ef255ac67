// ordinate: command line entry point. The only file that includes CLI11.

#include <CLI/CLI.hpp>

#include "solver/app/commands.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"Ordinate: phase-space radiative transfer solver"};
  cli.require_subcommand(1);
  ordinate::app::RunArguments args;

  auto add_common = [&args](CLI::App* sub) {
    sub->add_option("deck", args.deck, "input deck (TOML)")->required()->check(CLI::ExistingFile);
    sub->add_option("--set", args.overrides, "override a deck key: key.path=value (repeatable)");
    sub->add_option("--threads", args.threads, "OpenMP threads (default: all)")->check(CLI::NonNegativeNumber);
  };
  CLI::App* run = cli.add_subcommand("run", "solve a deck and write its output");
  add_common(run);
  run->add_option("--out", args.out_dir, "output directory (default: runs/<problem.name>)");
  run->add_flag("--quiet", args.quiet, "no progress or summary on the terminal");
  CLI::App* check = cli.add_subcommand("check", "validate a deck and print its size and effects");
  add_common(check);

  CLI11_PARSE(cli, argc, argv);
  if (run->parsed()) return ordinate::app::run_command(args);
  return ordinate::app::check_command(args);
}
