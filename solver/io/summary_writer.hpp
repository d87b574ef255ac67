#pragma once
// DIR/summary.json: the machine-readable record of a run that tests and studies read.

#include <filesystem>

#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/simulation.hpp"

namespace ordinate::io {

struct RunTimings {
  double setup_seconds = 0.0, solve_seconds = 0.0, output_seconds = 0.0;
};

/// Grind time: sweep seconds per phase-space unknown per sweep, in nanoseconds.
double grind_time_ns(const SolveResult& result, const ProblemSize& size);

void write_summary(const std::filesystem::path& file, const Simulation& sim, const SolveResult& result,
                   const MomentFields& moments, const Balance& balance, const RunTimings& timings);

}  // namespace ordinate::io
