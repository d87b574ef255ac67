#pragma once
// A run's discretization error from coarser companion runs (Richardson): along an axis
// with spacing h, an output behaves as Q(h) = Q* + C h^p once h is asymptotic, so a
// companion at r h gives Q* - Q(h) = (Q(h) - Q(r h)) / (r^p - 1). A second companion at
// r1 r2 h measures p; where the two differences change sign, or the measured order is
// far from the one the scheme should have, the estimate is flagged as untrustworthy
// (typical with ray effects and unresolved layers) rather than hidden.

#include <optional>
#include <string>
#include <vector>

namespace ordinate {

/// One output's error along one axis.
struct AxisError {
  std::string axis;    // space, angle, frequency, time
  double error = 0.0;  // signed: converged value minus this run's
  double expected_order =
      0.0;  // the scheme's order along the axis (what the verification tests show)
  double observed_order = 0.0;  // from the second companion; NaN without one or where undefined
  double order_used = 0.0;
  bool flagged = false;  // not asymptotic: the estimate cannot be trusted
  std::string note;      // why the order used is what it is, or why it is flagged
};

/// The values of one output at the run and its companions along one axis.
struct AxisSamples {
  std::string axis;
  double run = 0.0;
  double first = 0.0;            // companion at ratio1 x the run's spacing
  std::optional<double> second;  // companion at ratio1 x ratio2 x the run's spacing
  double ratio1 = 2.0, ratio2 = 2.0;
  double expected_order = 1.0;
  /// Differences below this (absolute) are iteration noise, not discretization error.
  double noise = 0.0;
};

AxisError estimate_axis_error(const AxisSamples& s);

/// The order p with d_coarse / d_fine = r1^p (r2^p - 1) / (r1^p - 1) (= r^p for equal
/// ratios), for differences of one sign; NaN where no p in [0.05, 12] gives the ratio.
double observed_order(double d_fine, double d_coarse, double r1, double r2);

/// An output of a run with its error bar.
struct OutputError {
  std::string name;  // "probe 1 (0.5) G", "average 'core' G", "absorption", "outflow xmax"
  std::string
      key;  // what output.target calls it: "probe 1", "average core", "absorption", "outflow xmax"
  double value = 0.0;
  std::vector<AxisError> axes;
  std::optional<double> reference;  // the deck's (or a caller's) reference value
  /// Sum of the axes' |errors|: a bound on the distance to the converged value that no
  /// part of opposite sign can shrink (the signed parts stay in `axes`).
  double error() const;
  /// Non-empty where the axes' errors have opposite signs and their signed sum is under
  /// half the bar: the parts cancel, so the bar (their magnitudes added) may be
  /// pessimistic and the true error smaller; a flag, not a shrunk bar.
  std::string cancellation() const;
  bool flagged() const;
  /// |value - reference|, NaN without a reference.
  double true_error() const;
  /// estimated / true error: 1 is perfect; NaN without a reference.
  double effectivity() const;
};

/// One companion run: what it was and what it cost.
struct Companion {
  std::string axis, resolution;
  int level = 1;       // 1: one halving below the run; 2: two
  double ratio = 2.0;  // its spacing over the next finer level's (the run's for level 1)
  double seconds = 0.0;
  int iterations = 0;
  bool converged = false;
};

struct ErrorEstimate {
  std::vector<Companion> companions;
  std::vector<std::string> axes_not_estimated;  // "frequency: one bin", with the reason
  std::vector<OutputError> outputs;
  /// |estimated error of G| per cell of the run's grid: the space companion prolonged
  /// (multilinear between cell centres) and the others cell by cell, at the schemes' orders.
  std::vector<double> cell_error;
  double companion_seconds = 0.0;
  double run_seconds = 0.0;  // the run's solve, for the cost fraction
};

}  // namespace ordinate
