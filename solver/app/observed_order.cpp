#include "solver/app/observed_order.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ordinate::app {

OrderFit fit_order(const std::vector<double>& spacing, const std::vector<double>& error,
                   double check_order) {
  OrderFit fit;
  fit.level_orders.assign(error.size(), NAN);
  const auto usable = [&](std::size_t l) { return std::isfinite(error[l]) && error[l] > 0.0; };
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t l = 0; l < error.size(); ++l) {
    if (!usable(l)) continue;
    const double x = std::log(spacing[l]), y = std::log(error[l]);
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
    if (l > 0 && usable(l - 1))
      fit.level_orders[l] =
          std::log(error[l - 1] / error[l]) / std::log(spacing[l - 1] / spacing[l]);
  }
  if (n < 2 || n * sxx - sx * sx <= 0.0) {
    fit.pre_asymptotic = "fewer than two levels with a non-zero error";
    return fit;
  }
  fit.order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  fit.from =
      "least squares over " + std::to_string(static_cast<int>(n)) + " levels' printed errors";
  const double slack = std::max(0.25, 0.25 * std::abs(fit.order));
  std::string strays;
  for (std::size_t l = 0; l < error.size(); ++l)
    if (std::isfinite(fit.level_orders[l]) && std::abs(fit.level_orders[l] - fit.order) > slack) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%slevel %zu: %.2f", strays.empty() ? "" : ", ", l,
                    fit.level_orders[l]);
      strays += buf;
    }
  if (n < 3)
    fit.pre_asymptotic = "two levels: no check that the order has settled";
  else if (!strays.empty())
    fit.pre_asymptotic = "the levels' orders stray from the fit (" + strays + ")";
  if (std::isfinite(check_order) && std::abs(check_order - fit.order) > slack) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%sthe coarsest differences give %.2f",
                  fit.pre_asymptotic.empty() ? "" : "; ", check_order);
    fit.pre_asymptotic += buf;
  }
  return fit;
}

}  // namespace ordinate::app
