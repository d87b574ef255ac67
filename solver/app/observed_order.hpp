#pragma once
// The observed order of a refinement study from the errors it prints: a least-squares
// slope of log(error) against log(spacing), each level's order from its predecessor's
// error, and a flag where they say the curve is not yet asymptotic.

#include <limits>
#include <string>
#include <vector>

namespace ordinate::app {

struct OrderFit {
  double order = std::numeric_limits<double>::quiet_NaN();  // least-squares slope (NaN: < 2)
  std::vector<double> level_orders;  // [level] from the level before (NaN for the first)
  std::string from;                  // what the order was fitted to
  std::string pre_asymptotic;        // why it is not to be trusted yet; empty: settled
};

/// Levels whose errors are not finite and positive are left out of the fit. Flagged
/// pre-asymptotic: a fit on two levels, a level's order more than max(0.25, 25 %) from the
/// fit, or `check_order` (an independent estimate, NaN: none) as far from it.
OrderFit fit_order(const std::vector<double>& spacing, const std::vector<double>& error,
                   double check_order);

}  // namespace ordinate::app
