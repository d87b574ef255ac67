#pragma once
// DIR/summary.json: the machine-readable record of a run that tests and studies read.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "solver/core/balance.hpp"
#include "solver/core/error_estimate.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/simulation.hpp"
#include "solver/core/wall_fluxes.hpp"

namespace ordinate::io {

class JsonWriter;

struct RunTimings {
  double setup_seconds = 0.0, solve_seconds = 0.0, output_seconds = 0.0;
};

/// One implicit step of a transient run, as the summary lists it.
struct StepSummary {
  double time;
  int iterations;
  bool converged;
  double relative_imbalance;
  double storage;
};

struct TransientRecord {
  std::string scheme;
  double step = 0.0, start = 0.0, end = 0.0;
  int steps = 0;
  std::vector<double> output_times;
  std::vector<StepSummary> history;
  double sweep_seconds = 0.0;  // over all steps
  double dsa_seconds = 0.0;    // over all steps
  int sweeps = 0;
  int restarted_from = 0;  // the checkpoint's step when the run was restarted, else 0
  /// What the steps before a restart cost (in the checkpoint): this process's figures are
  /// the totals less these.
  double restored_sweep_seconds = 0.0, restored_dsa_seconds = 0.0;
  int restored_sweeps = 0;
};

/// summary.json's "walls": per face the area-integrated incident, leaving, emitted and
/// net (into the wall) fluxes of the wall maps.
void write_wall_totals(JsonWriter& j, const std::vector<WallMap>& maps);

/// Where a run's solve time went, over the whole run: sweeps, the diffusion solves of
/// DSA, and the rest (sources, Krylov vectors, time steps' set-up, first-collision rays).
struct TimeSplit {
  double sweeps = 0.0, dsa = 0.0, other = 0.0;
  int sweep_count = 0;  // the sweeps `sweeps` seconds are of
  int steps = 0;        // a transient's steps this process took (after a restart, since it)
};
TimeSplit time_split(const SolveResult& result, const RunTimings& timings,
                     const TransientRecord* transient);

/// Grind time: sweep seconds per phase-space unknown per sweep, in nanoseconds.
double grind_time_ns(const SolveResult& result, const ProblemSize& size);

/// `transient` is null for steady runs; for transient runs result and balance are the
/// last step's. `files`: every file the run wrote beside the summary (a later run of the
/// deck removes the ones it would write again, and only those).
void write_summary(const std::filesystem::path& file, const Simulation& sim,
                   const SolveResult& result, const MomentFields& moments, const Balance& balance,
                   const RunTimings& timings, const TransientRecord* transient = nullptr,
                   const std::vector<std::string>& files = {},
                   const ErrorEstimate* estimate = nullptr,
                   const std::function<void(JsonWriter&)>& extra_record = {});

}  // namespace ordinate::io
