// A study's printed order comes from its printed errors: exact on a power law, each
// level's order beside it, and flagged where the levels have not settled.
#include "solver/app/observed_order.hpp"

#include <gtest/gtest.h>

#include <cmath>

using ordinate::app::fit_order;

namespace {

TEST(ObservedOrder, APowerLawGivesItsExponentAtEveryLevel) {
  const std::vector<double> h{0.4, 0.2, 0.1, 0.05};
  std::vector<double> e;
  for (double x : h) e.push_back(3.0 * std::pow(x, 1.7));
  const auto fit = fit_order(h, e, 1.7);
  EXPECT_NEAR(fit.order, 1.7, 1e-12);
  EXPECT_TRUE(std::isnan(fit.level_orders[0]));
  for (std::size_t l = 1; l < h.size(); ++l) EXPECT_NEAR(fit.level_orders[l], 1.7, 1e-12);
  EXPECT_TRUE(fit.pre_asymptotic.empty()) << fit.pre_asymptotic;
}

TEST(ObservedOrder, TheOrderMatchesThePrintedErrorsAndFlagsWhatHasNotSettled) {
  // The case: errors 3.67e-2 -> 3.04e-2 -> 2.51e-2 halving h are order ~0.27, not
  // the 2.54 the coarsest differences claimed; the disagreement is flagged.
  const std::vector<double> h{0.4, 0.2, 0.1};
  const auto fit = fit_order(h, {3.67e-2, 3.04e-2, 2.51e-2}, 2.54);
  EXPECT_NEAR(fit.order, 0.274, 0.002);
  EXPECT_NE(fit.pre_asymptotic.find("coarsest differences give 2.54"), std::string::npos);
  // A curve whose last level jumps: the stray level is named.
  const auto jump = fit_order({0.4, 0.2, 0.1, 0.05}, {1e-1, 5e-2, 2.5e-2, 1e-4}, NAN);
  EXPECT_NE(jump.pre_asymptotic.find("level 3"), std::string::npos) << jump.pre_asymptotic;
  // Two levels cannot show that the order settled.
  EXPECT_NE(fit_order({0.2, 0.1}, {1e-2, 2.5e-3}, NAN).pre_asymptotic.find("two levels"),
            std::string::npos);
  // A zero error is left out of the fit, never turned into nan or inf.
  const auto zero = fit_order({0.4, 0.2, 0.1}, {1e-2, 0.0, 2.5e-3}, NAN);
  EXPECT_NEAR(zero.order, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(zero.level_orders[1]) && std::isnan(zero.level_orders[2]));
}

}  // namespace
