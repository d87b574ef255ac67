// The Richardson error estimate of one output along one axis (solver/core/error_estimate):
// exact for Q(h) = Q* + C h^p, the order measured from unequal ratios, and flagged where
// the companions do not behave asymptotically.
#include "solver/core/error_estimate.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace ordinate;

namespace {

/// Samples of Q(h) = q_star + c h^p at h, r1 h and r1 r2 h.
AxisSamples power_law(double q_star, double c, double p, double h, double r1, double r2,
                      double expected) {
  auto q = [&](double x) { return q_star + c * std::pow(x, p); };
  AxisSamples s;
  s.axis = "space";
  s.run = q(h);
  s.first = q(r1 * h);
  s.second = q(r1 * r2 * h);
  s.ratio1 = r1;
  s.ratio2 = r2;
  s.expected_order = expected;
  s.noise = 1e-14;
  return s;
}

TEST(ErrorEstimate, ObservedOrderFromUnequalRatios) {
  for (double p : {0.7, 1.0, 2.0, 3.5}) {
    const AxisSamples s = power_law(1.0, 0.3, p, 0.01, 2.0, 5.0 / 3.0, p);
    EXPECT_NEAR(observed_order(s.run - s.first, s.first - *s.second, s.ratio1, s.ratio2), p, 1e-9)
        << p;
  }
  EXPECT_TRUE(std::isnan(observed_order(1.0, -1.0, 2.0, 2.0)));  // differences of opposite sign
  EXPECT_TRUE(std::isnan(observed_order(0.0, 1.0, 2.0, 2.0)));
}

TEST(ErrorEstimate, ExactForAPowerLawAtTheSchemesOrder) {
  for (double p : {1.0, 2.0}) {
    const AxisSamples s = power_law(2.0, -0.5, p, 0.02, 2.0, 2.0, p);
    const AxisError e = estimate_axis_error(s);
    EXPECT_FALSE(e.flagged) << e.note;
    EXPECT_NEAR(e.order_used, p, 1e-12);
    EXPECT_NEAR(e.error, 2.0 - s.run, 1e-12 * std::abs(2.0 - s.run)) << p;
  }
}

TEST(ErrorEstimate, ALowerObservedOrderIsUsedAHigherOneIsNot) {
  // First order where the scheme is second order (a kink): the bar grows to match.
  const AxisSamples low = power_law(1.0, 0.2, 1.2, 0.01, 2.0, 2.0, 2.0);
  const AxisError e_low = estimate_axis_error(low);
  EXPECT_FALSE(e_low.flagged);
  EXPECT_NEAR(e_low.order_used, 1.2, 1e-9);
  EXPECT_NEAR(e_low.error, 1.0 - low.run, 1e-9 * std::abs(1.0 - low.run));
  // Third order where the scheme is second: the scheme's order, a larger (safer) bar.
  const AxisSamples high = power_law(1.0, 0.2, 3.0, 0.01, 2.0, 2.0, 2.0);
  const AxisError e_high = estimate_axis_error(high);
  EXPECT_FALSE(e_high.flagged);
  EXPECT_DOUBLE_EQ(e_high.order_used, 2.0);
  EXPECT_GT(std::abs(e_high.error), std::abs(1.0 - high.run));
}

TEST(ErrorEstimate, FlagsWhatIsNotAsymptotic) {
  AxisSamples s = power_law(1.0, 0.2, 2.0, 0.01, 2.0, 2.0, 2.0);
  s.second = s.first + 0.5 * (s.run - s.first);  // the coarser difference has the other sign
  AxisError e = estimate_axis_error(s);
  EXPECT_TRUE(e.flagged);
  EXPECT_NE(e.note.find("change sign"), std::string::npos) << e.note;

  const AxisSamples far =
      power_law(1.0, 0.2, 6.0, 0.01, 2.0, 2.0, 2.0);  // order 6 for a second-order scheme
  e = estimate_axis_error(far);
  EXPECT_TRUE(e.flagged);
  EXPECT_NE(e.note.find("far from"), std::string::npos) << e.note;
  EXPECT_DOUBLE_EQ(e.order_used, 2.0);

  s = power_law(1.0, 0.2, 2.0, 0.01, 2.0, 2.0, 2.0);
  s.second = s.first;  // the coarser pair agrees while the finer differs
  EXPECT_TRUE(estimate_axis_error(s).flagged);
}

TEST(ErrorEstimate, AgreementWithinTheIterationToleranceIsNoError) {
  AxisSamples s = power_law(1.0, 0.0, 2.0, 0.01, 2.0, 2.0, 2.0);
  s.first += 1e-15;
  s.noise = 1e-12;
  const AxisError e = estimate_axis_error(s);
  EXPECT_FALSE(e.flagged);
  EXPECT_LT(std::abs(e.error), 1e-15);
}

TEST(ErrorEstimate, OutputAddsTheAxesMagnitudesSoNoPartCancelsAnother) {
  OutputError o{"probe 1 (0.5) G", "probe 1", 1.0, {}, std::nullopt};
  o.axes.push_back({"space", -3.2e3, 2.0, 2.0, 2.0, false, ""});
  o.axes.push_back({"angle", 1.3e3, 2.0, 2.0, 2.0, false, ""});
  EXPECT_NEAR(o.error(), 4.5e3, 1e-9);  // not |sum| = 1.9e3, smaller than the space part
  for (const AxisError& a : o.axes) EXPECT_GE(o.error(), std::abs(a.error));
  // Cancelling to 1.9e3, under half the bar: flagged as possibly pessimistic.
  EXPECT_NE(o.cancellation().find("opposite signs"), std::string::npos);
  EXPECT_TRUE(o.flagged());
  o.axes[1].error = 0.5e3;  // -3.2e3 + 0.5e3 = -2.7e3, over half of 3.7e3: not flagged
  EXPECT_TRUE(o.cancellation().empty());
  EXPECT_FALSE(o.flagged());
}

TEST(ErrorEstimate, OutputSumsSameSignAxisErrors) {
  OutputError o{"probe 1 (0.5) G", "probe 1", 1.0, {}, 1.03};
  o.axes.push_back({"space", 0.02, 2.0, 2.0, 2.0, false, ""});
  o.axes.push_back({"angle", 0.01, 2.0, 2.0, 2.0, true, "x"});
  EXPECT_NEAR(o.error(), 0.03, 1e-15);
  EXPECT_TRUE(o.flagged());
  EXPECT_NEAR(o.true_error(), 0.03, 1e-15);
  EXPECT_NEAR(o.effectivity(), 1.0, 1e-12);
}

}  // namespace
