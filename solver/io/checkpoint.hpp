#pragma once
// Checkpoints of transient runs: DIR/NAME.checkpoint, replaced atomically every
// output.checkpoint_every steps, from which `ordinate run DECK --restart DIR` continues.
// Binary, for the same build: it holds the radiance of the last two time levels and the
// run's record so far, a fingerprint of the run that a restart must match (the deck, its
// overrides, the image fields it read, the sizes and the build), and a checksum of all
// of it, so that a damaged or edited file is refused rather than continued.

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

/// What identifies a run: the deck file's bytes, the --set overrides, the values of the
/// image (.vti) fields the deck read, the sizes, and the commit this program was built from.
std::string run_fingerprint(const Scene& scene, const std::vector<std::string>& overrides,
                            std::size_t unknowns, int steps, double step_length, int threads);

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& checkpoint);
/// Throws std::runtime_error naming the file when it is missing, truncated, fails its
/// checksum or is not a checkpoint.
Checkpoint read_checkpoint(const std::filesystem::path& file);
/// Whether `file` starts as a checkpoint of any version of Ordinate does (its owner's mark).
bool written_by_ordinate(const std::filesystem::path& file);
/// Throws std::runtime_error naming what does not fit a run of `scene` with `steps` steps
/// of `unknowns` unknowns, `moments` raw output moments and `probes` probes: a step outside
/// the run, a record whose steps or times do not follow, time levels that are not this
/// run's own file names, ragged probe series, radiance that is not finite.
void validate_checkpoint(const Checkpoint& c, const std::string& name, int steps,
                         std::size_t unknowns, std::size_t moments, std::size_t probes,
                         double start, double end);

}  // namespace ordinate::io
