#pragma once
// Progress of an iteration on a terminal: iteration, change, rate, elapsed, time left.

#include <cstdio>

#include "solver/core/transport_solver.hpp"

namespace ordinate::app {

class ProgressLine {
 public:
  ProgressLine(double tolerance, bool enabled);
  ~ProgressLine();
  void operator()(const IterationReport& r);

 private:
  double tolerance_;
  bool enabled_;
  bool printed_ = false;
};

}  // namespace ordinate::app
