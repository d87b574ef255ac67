#include "solver/app/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace ordinate::app {

ProgressLine::ProgressLine(double tolerance, bool enabled)
    : tolerance_(tolerance), enabled_(enabled && isatty(fileno(stderr))) {}

ProgressLine::~ProgressLine() {
  if (printed_) std::fputc('\n', stderr);
}

void ProgressLine::operator()(const IterationReport& r) {
  if (!enabled_) return;
  char left[32] = "?";
  if (r.spectral_radius > 0.0 && r.spectral_radius < 1.0 && r.change > tolerance_) {
    const double remaining = std::log(tolerance_ / r.change) / std::log(r.spectral_radius);
    std::snprintf(left, sizeof left, "%.1f s", remaining * r.elapsed_seconds / r.iteration);
  }
  std::fprintf(stderr, "\r  iteration %5d  change %.3e  rate %.4f  elapsed %.1f s  left %s      ",
               r.iteration, r.change, r.spectral_radius, r.elapsed_seconds, left);
  std::fflush(stderr);
  printed_ = true;
}

}  // namespace ordinate::app
