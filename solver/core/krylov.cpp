#include "solver/core/krylov.hpp"

#include <cmath>

namespace ordinate {
namespace {

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  const std::size_t n = a.size();
#pragma omp parallel for reduction(+ : s) schedule(static)
  for (std::size_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

void axpy(double alpha, const std::vector<double>& x, std::vector<double>& y) {
  const std::size_t n = x.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) y[i] += alpha * x[i];
}

}  // namespace

GmresResult gmres(const VectorMap& system, const VectorMap& preconditioner, const std::vector<double>& b,
                  std::vector<double>& x, double tolerance, int max_iterations, int restart,
                  const std::function<bool(const GmresReport&)>& observer) {
  GmresResult result;
  const std::size_t n = b.size();
  const double b_norm = std::sqrt(dot(b, b));
  if (b_norm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    result.converged = true;
    return result;
  }
  std::vector<double> w(n), z(n), ax(n);
  while (result.iterations < max_iterations) {
    system(x, ax);
    std::vector<double> r(b);
    axpy(-1.0, ax, r);
    const double beta = std::sqrt(dot(r, r));
    if (beta <= tolerance * b_norm) {
      result.converged = true;
      return result;
    }
    const int m = std::min(restart, max_iterations - result.iterations);
    std::vector<std::vector<double>> v(1, r), zs;
    for (double& e : v[0]) e /= beta;
    std::vector<std::vector<double>> h(m + 1, std::vector<double>(m, 0.0));
    std::vector<double> cs(m), sn(m), g(m + 1, 0.0);
    g[0] = beta;
    int k = 0;
    bool stopped = false;
    for (; k < m; ++k) {
      // Without a preconditioner z = v: keep no second copy of the basis.
      if (preconditioner) {
        preconditioner(v[k], z);
        zs.push_back(z);
      }
      system(preconditioner ? z : v[k], w);
      for (int i = 0; i <= k; ++i) {  // modified Gram-Schmidt
        h[i][k] = dot(w, v[i]);
        axpy(-h[i][k], v[i], w);
      }
      const double w_norm = std::sqrt(dot(w, w));
      h[k + 1][k] = w_norm;
      for (int i = 0; i < k; ++i) {  // apply earlier Givens rotations
        const double t = cs[i] * h[i][k] + sn[i] * h[i + 1][k];
        h[i + 1][k] = -sn[i] * h[i][k] + cs[i] * h[i + 1][k];
        h[i][k] = t;
      }
      const double denom = std::hypot(h[k][k], h[k + 1][k]);
      cs[k] = h[k][k] / denom;
      sn[k] = h[k + 1][k] / denom;
      h[k][k] = denom;
      h[k + 1][k] = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++result.iterations;
      const double rel = std::abs(g[k + 1]) / b_norm;
      result.residual_history.push_back(rel);
      stopped = observer && !observer({result.iterations, rel});
      // w_norm = 0 is the lucky breakdown: the Krylov space holds the exact solution.
      if (rel <= tolerance || stopped || w_norm == 0.0 || !std::isfinite(rel)) {
        ++k;
        break;
      }
      for (double& e : w) e /= w_norm;
      v.push_back(w);
    }
    // x += Z y with H y = g (upper triangular back substitution).
    std::vector<double> y(k, 0.0);
    for (int i = k - 1; i >= 0; --i) {
      double s = g[i];
      for (int j = i + 1; j < k; ++j) s -= h[i][j] * y[j];
      y[i] = s / h[i][i];
    }
    for (int i = 0; i < k; ++i) axpy(y[i], preconditioner ? zs[i] : v[i], x);
    const double last = result.residual_history.empty() ? 1.0 : result.residual_history.back();
    if (!std::isfinite(last) || stopped) return result;
    if (last <= tolerance) {
      result.converged = true;
      return result;
    }
  }
  return result;
}

}  // namespace ordinate
