#pragma once
// Checkpoints of transient runs: DIR/NAME.checkpoint, replaced atomically every
// output.checkpoint_every steps, from which `ordinate run DECK --restart DIR` continues.
// Binary, for the same build: it holds the radiance of the last two time levels and the
// run's record so far, and a fingerprint of the deck that a restart must match.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "solver/core/balance.hpp"
#include "solver/core/time_stepper.hpp"
#include "solver/io/csv_writer.hpp"
#include "solver/io/summary_writer.hpp"

namespace ordinate::io {

struct Checkpoint {
  std::string fingerprint;  // the deck's text, overrides and problem sizes, hashed
  TimeStepper::State state;
  TransientRecord record;
  std::vector<std::pair<double, std::string>> pvd;  // time levels written so far
  std::vector<ProbeSample> series;
  std::vector<double> last_moments;  // raw output moments of the last completed step
  Balance last_balance;
};

/// What identifies a run: the deck file's bytes, the --set overrides and the sizes.
std::string run_fingerprint(const std::string& deck_path, const std::vector<std::string>& overrides,
                            std::size_t unknowns, int steps, double step_length, int threads);

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& checkpoint);
/// Throws std::runtime_error naming the file when it is missing, truncated or not a checkpoint.
Checkpoint read_checkpoint(const std::filesystem::path& file);

}  // namespace ordinate::io
