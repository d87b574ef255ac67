#include "solver/core/error_estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ordinate {
namespace {

/// r1^p (r2^p - 1) / (r1^p - 1): the ratio of the coarse to the fine difference at order p.
double difference_ratio(double p, double r1, double r2) {
  const double a = std::pow(r1, p), b = std::pow(r2, p);
  return a * (b - 1.0) / (a - 1.0);
}

std::string format_order(double p) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", p);
  return buf;
}

}  // namespace

double observed_order(double d_fine, double d_coarse, double r1, double r2) {
  if (!(d_fine != 0.0) || !(d_coarse / d_fine > 0.0) || !(r1 > 1.0) || !(r2 > 1.0)) return NAN;
  const double target = d_coarse / d_fine;
  double lo = 0.05, hi = 12.0;  // the ratio grows with p: bisect
  if (target < difference_ratio(lo, r1, r2) || target > difference_ratio(hi, r1, r2)) return NAN;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (difference_ratio(mid, r1, r2) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

AxisError estimate_axis_error(const AxisSamples& s) {
  AxisError e{s.axis, 0.0, s.expected_order, NAN, s.expected_order, false, ""};
  const double d_fine = s.run - s.first;
  auto with_order = [&](double p) { return d_fine / (std::pow(s.ratio1, p) - 1.0); };
  if (std::abs(d_fine) <= s.noise) {  // the companion agrees to the iteration tolerance
    e.error = with_order(e.expected_order);
    e.note = "companion agrees within the iteration tolerance";
    return e;
  }
  if (!s.second) {
    e.error = with_order(e.expected_order);
    e.note = "one companion: the scheme's order assumed";
    return e;
  }
  const double d_coarse = s.first - *s.second;
  if (std::abs(d_coarse) <= s.noise || d_coarse * d_fine < 0.0) {
    // The coarser pair barely moves or moves the other way: not yet asymptotic.
    e.error = with_order(e.expected_order);
    e.flagged = true;
    e.note = std::abs(d_coarse) <= s.noise
                 ? "the coarser companions agree while the finer pair differs: not asymptotic"
                 : "the companions' differences change sign: not asymptotic";
    return e;
  }
  e.observed_order = observed_order(d_fine, d_coarse, s.ratio1, s.ratio2);
  // Never an order above the scheme's: superconvergence seen on three levels is rarely
  // uniform, and a higher order would shrink the error bar. A lower one is believed.
  const double p = e.observed_order, expected = e.expected_order;
  if (!std::isfinite(p) || p < 0.5 * expected || p > 2.0 * expected) {
    e.order_used = std::isfinite(p) ? std::clamp(p, 0.5 * expected, expected) : expected;
    e.flagged = true;
    e.note = "observed order " +
             (std::isfinite(p) ? format_order(p) : std::string("outside [0.05, 12]")) +
             " is far from the scheme's " + format_order(expected) + ": not asymptotic";
  } else if (p < 0.75 * expected) {
    e.order_used = p;
    e.note = "observed order " + format_order(p) + " used (below the scheme's " +
             format_order(expected) + ")";
  } else {
    e.note =
        "observed order " + format_order(p) + ": the scheme's " + format_order(expected) + " used";
  }
  e.error = with_order(e.order_used);
  return e;
}

double OutputError::error() const {
  // Parts of opposite sign are not allowed to cancel: each is an estimate with its own
  // uncertainty, and a bar smaller than one of its parts would claim more than any says.
  double sum = 0.0;
  for (const AxisError& a : axes) sum += std::abs(a.error);
  return sum;
}

std::string OutputError::cancellation() const {
  double sum = 0.0;
  bool positive = false, negative = false;
  for (const AxisError& a : axes) {
    sum += a.error;
    positive = positive || a.error > 0.0;
    negative = negative || a.error < 0.0;
  }
  if (!(positive && negative) || std::abs(sum) >= 0.5 * error()) return "";
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "the axes' errors have opposite signs and cancel in part (signed sum %+.2e): "
                "the bar adds their magnitudes and may be pessimistic",
                sum);
  return buf;
}

bool OutputError::flagged() const {
  for (const AxisError& a : axes)
    if (a.flagged) return true;
  return !cancellation().empty();
}

double OutputError::true_error() const { return reference ? std::abs(value - *reference) : NAN; }

double OutputError::effectivity() const { return reference ? error() / true_error() : NAN; }

}  // namespace ordinate
