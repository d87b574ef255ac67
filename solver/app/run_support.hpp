#pragma once
// What `run` and `check` share (solver/app/commands.cpp, check_command.cpp and
// run_output.cpp): the memory guards, the output directory and the end of a run.
// Internal to solver/app.

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/app/commands.hpp"
#include "solver/app/distributed.hpp"
#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/problem_size.hpp"
#include "solver/core/simulation.hpp"
#include "solver/io/csv_writer.hpp"
#include "solver/io/summary_writer.hpp"
#include "solver/io/vtk_writer.hpp"

namespace ordinate::app {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Times at which fields that depend on t are checked before a transient run starts.
inline constexpr int kTimeSamples = 64;

/// While one is alive, the output directory a run locks stays locked; the outermost one
/// releases it, so that a process running again (the Python module) locks afresh.
struct OutputLockScope {
  OutputLockScope();
  ~OutputLockScope();
  OutputLockScope(const OutputLockScope&) = delete;
  OutputLockScope& operator=(const OutputLockScope&) = delete;
};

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

/// The memory a scene needs at least and at most, from the deck alone, and what
/// evaluating its fields would allocate: known before anything large exists.
struct MemoryBounds {
  ProblemSize least, most;
  std::size_t fields;
};
MemoryBounds memory_bounds(const Scene& scene, int threads);
/// Refused before the fields are evaluated: even the arrays every solve holds exceed the memory.
void check_least_memory(const Scene& scene, const MemoryBounds& b);
/// A run whose working set would not fit in memory is refused before it allocates it.
void check_memory(const Simulation& sim);
/// Why a run of `sim` would not fit in memory (empty: it fits, or MemAvailable is unknown).
std::string memory_refusal(const Simulation& sim);
/// MemAvailable of /proc/meminfo in bytes (0 where it cannot be read).
std::size_t available_memory();
/// The grid, unknowns, memory and the effects report with their reasons.
void print_size_and_effects(const Simulation& sim);

/// The time levels a .pvd lists, with the pieces of those that are .pvti files.
std::vector<std::string> levels_listed(const std::filesystem::path& dir, const std::string& name,
                                       const std::vector<std::string>& levels);
/// Line-outs and probe spectra of the final state, and in transients the probe series;
/// each file's name is appended to `files`.
void write_csv_files(const std::filesystem::path& dir, const Simulation& sim,
                     const std::vector<double>& raw, const std::vector<io::ProbeSample>* series,
                     std::vector<std::string>& files);
/// The deck's cameras' images of the final state (solver/rays/camera.hpp), each file's
/// name appended to `files`.
void write_cameras(const std::filesystem::path& dir, const Simulation& sim,
                   const std::vector<double>& raw, bool quiet, std::vector<std::string>& files);
MomentFields moments_of(const Simulation& sim, const std::vector<double>& raw);
/// Error bars when the deck or --estimate-error asks for them and the run converged
/// (an unconverged run's differences would measure the iteration, not the resolution).
std::optional<ErrorEstimate> error_estimate(const RunArguments& args, const Simulation& sim,
                                            const SolveResult& result, const MomentFields& moments,
                                            const Balance& balance, double solve_seconds);
/// The estimated error of G per cell, as the .vti carries it.
std::vector<io::ExtraArray> error_arrays(const std::optional<ErrorEstimate>& e, const Units units);
/// What a run ends with: where the output went, then one line saying whether it
/// converged, the method that actually ran, its cost and, where the deck has reference
/// values, the worst error against them.
int finish(const RunArguments& args, const Simulation& sim, const SolveResult& result,
           const Balance& balance, const std::filesystem::path& dir, const MomentFields& moments,
           const io::RunTimings& timings, const io::TransientRecord* transient);
/// The output directory made ready, checked by rank 0 alone (it alone writes); every rank
/// of a distributed run learns whether to go on. Rank 0 rethrows a refusal; the others
/// return nullopt. `keep`: time levels a restart continues from.
std::optional<std::filesystem::path> output_dir_on_root(const RunArguments& args,
                                                        const Scene& scene,
                                                        const std::vector<std::string>& keep = {});
/// The summary's extra records: the caller's, and for a distributed run how the ranks
/// shared the work.
std::function<void(io::JsonWriter&)> summary_records(const RunArguments& args,
                                                     const RanksRecord* ranks, int dimension);

}  // namespace ordinate::app
