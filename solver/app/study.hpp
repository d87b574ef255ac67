#pragma once
// `ordinate study`: what accuracy costs. Runs a deck at successive refinements of each
// chosen axis (and scheme), measures wall time, memory, unknowns and the error against
// the deck's reference values or a Richardson extrapolation, and writes study.csv,
// study.json and work-precision plots.

#include <string>
#include <vector>

namespace ordinate::app {

struct StudyArguments {
  std::string deck;
  std::vector<std::string> overrides;
  std::vector<std::string> axes;     // space, angle, frequency, time
  std::vector<std::string> schemes;  // empty: the deck's own
  int levels = 4;
  int coarsen = 0;      // start this many halvings below the deck
  std::string out_dir;  // empty: runs/<name>_study
  int threads = 0;
  int repeats = 3;  // each level timed as the minimum of this many runs (fewer past 10 s)
  bool quiet = false;
};

/// Exit codes as for `run`: 1 bad deck or arguments, 2 a run did not converge, 3 other.
int study_command(const StudyArguments& args);

}  // namespace ordinate::app
