// Anderson acceleration of the source iteration x -> G(x) for an operator that is not
// linear: the second-order angular reconstruction, whose limiter depends on psi
// (terms/angular_reconstruction.hpp), with the diamond fixup where the deck asks for
// diamond. x = [scattering moments; stored boundary faces; psi], G one full sweep (and a
// DSA correction where DSA is on). Each iteration takes
//   x_{k+1} = G(x_k) - sum_i gamma_i (G(x_i+1) - G(x_i)),
// gamma minimizing || f_k - sum_i gamma_i (f_i+1 - f_i) ||_2, f = G(x) - x, over the last
// kAndersonDepth differences (Walker & Ni 2011). On a linear map this is GMRES in
// disguise; on a nonlinear one it needs no Jacobian and no frozen limiter. The answer is
// the last G(x), a sweep's output like source iteration's, so the balance closes as it
// does there. Two safeguards: a mixed iterate is projected onto psi >= 0 where the exact
// solution is non-negative (an extrapolated negative psi sends the limiter and the
// diamond fixup astray), and the
// history is dropped when the change grows tenfold (a plain sweep restarts the mixing).
#include <algorithm>
#include <cmath>

#include "solver/core/format.hpp"
#include "solver/core/interruption.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/linear/ranks.hpp"

namespace ordinate {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// gamma of min || f - D gamma ||_2 from the normal equations D^T D gamma = D^T f
/// (`gram` the lower triangle of D^T D, [m][m]; `rhs` D^T f), at most kAndersonDepth
/// unknowns, with a relative diagonal shift that keeps nearly dependent columns from
/// blowing gamma up; Gaussian elimination with partial pivoting.
std::vector<double> normal_solve(const std::vector<double>& gram, std::size_t depth, std::size_t m,
                                 std::vector<double> rhs) {
  std::vector<double> a(m * m);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j <= i; ++j) a[i * m + j] = a[j * m + i] = gram[i * depth + j];
  for (std::size_t i = 0; i < m; ++i) a[i * m + i] *= 1.0 + 1e-10;
  for (std::size_t c = 0; c < m; ++c) {
    std::size_t p = c;
    for (std::size_t r = c + 1; r < m; ++r)
      if (std::abs(a[r * m + c]) > std::abs(a[p * m + c])) p = r;
    if (!(std::abs(a[p * m + c]) > 0.0)) return std::vector<double>(m, 0.0);
    if (p != c) {
      for (std::size_t k = 0; k < m; ++k) std::swap(a[c * m + k], a[p * m + k]);
      std::swap(rhs[c], rhs[p]);
    }
    for (std::size_t r = c + 1; r < m; ++r) {
      const double factor = a[r * m + c] / a[c * m + c];
      for (std::size_t k = c; k < m; ++k) a[r * m + k] -= factor * a[c * m + k];
      rhs[r] -= factor * rhs[c];
    }
  }
  std::vector<double> gamma(m, 0.0);
  for (std::size_t c = m; c-- > 0;) {
    double sum = rhs[c];
    for (std::size_t k = c + 1; k < m; ++k) sum -= a[c * m + k] * gamma[k];
    gamma[c] = sum / a[c * m + c];
  }
  return gamma;
}

}  // namespace

void TransportSolver::anderson_solve(std::vector<double>& phi, bool dsa, SolveResult& result,
                                     const IterationObserver& observer, Clock::time_point t0) {
  const std::size_t S = static_cast<std::size_t>(source_terms_), np = phi.size(), n_flux = np / S;
  BoundaryConditions& bc = problem_.boundaries;
  const std::size_t nf = bc.state_size();
  result.method = std::string("source iteration") + (dsa ? " + DSA" : "") +
                  ", Anderson-accelerated (depth " + std::to_string(kAndersonDepth) + ")";
  std::vector<double> x, g, f, source(np), half(np), residual(np);
  pack_unknowns(phi, x);
  const std::size_t n = x.size();
  std::vector<double> previous_g, previous_f;
  // The last differences of G and of f, in slots reused oldest first (a fresh vector of
  // psi's size per iteration would pay its first touch every time), and the Gram matrix
  // of the f differences, of which an iteration computes only the new slot's row.
  const auto depth = static_cast<std::size_t>(kAndersonDepth);
  std::vector<std::vector<double>> dg(depth), df(depth);
  std::vector<double> gram(depth * depth, 0.0);
  std::size_t stored = 0, next_slot = 0;
  const bool across_ranks = problem_.ranks != nullptr;
  const auto parallel = n > 65536;
  double last = 0.0;
  for (int it = 1; it <= options_.max_iterations; ++it) {
    // G(x): one sweep from x's moments, faces and psi.
    bc.load_state(x.data() + np);
    std::copy(x.begin() + static_cast<std::ptrdiff_t>(np + nf), x.end(), angular_state_.begin());
    build_source(x.data(), source, Drive::full);
    sweep(iterate_basis_, source, half, Drive::full, result);
    if (dsa) {
      for (std::size_t i = 0; i < np; ++i) residual[i] = half[i] - x[i];
      diffusion_correction(residual, half, result);
    }
    project_non_negative(half);
    pack_unknowns(half, g);
    result.iterations = it;
    if (problem_.ranks ? linear::any_over_ranks(stop_requested()) : stop_requested()) {
      phi = half;
      result.interrupted = true;
      result.diagnosis = "interrupted (SIGINT or SIGTERM) after iteration " + std::to_string(it) +
                         ", not converged";
      return;
    }
    std::string where = non_finite(half, S, source);
    if (problem_.ranks && linear::any_over_ranks(!where.empty()) && where.empty())
      where = "a cell of another rank";
    if (!where.empty()) {
      phi = half;
      result.diagnosis =
          "the solution is not finite (NaN or overflow) at " + where + " after iteration " +
          std::to_string(it) +
          "; check the deck's sources, coefficients and time step for extreme values";
      return;
    }
    // The change of the scalar flux, as source iteration measures it.
    double diff = 0.0, norm = 0.0;
    for (std::size_t gc = 0; gc < n_flux; ++gc) {
      diff = std::max(diff, std::abs(half[gc * S] - x[gc * S]));
      norm = std::max(norm, std::abs(half[gc * S]));
    }
    if (problem_.ranks) diff = linear::max_over_ranks(diff), norm = linear::max_over_ranks(norm);
    const double change = norm > 0.0 ? diff / norm : diff;
    result.change_history.push_back(change);
    if (last > 0.0) result.spectral_radius = change / last;
    last = change;
    if (observer) observer({it, change, result.spectral_radius, seconds_since(t0)});
    if (!std::isfinite(change)) {
      result.diagnosis =
          "the iteration produced a non-finite value (NaN or overflow) at iteration " +
          std::to_string(it);
      return;
    }
    if (change <= options_.tolerance) {  // G(x) is the answer: its psi and faces are current
      phi = half;
      result.converged = true;
      return;
    }
    if (stored > 0 && change > 10.0 * result.change_history[result.change_history.size() - 2]) {
      stored = 0;  // the mixing made things worse: restart it from this plain sweep
      previous_g.clear();
    }
    f.resize(n);
    {
      const double* gi = g.data();
      const double* xi = x.data();
      double* fi = f.data();
#pragma omp parallel for num_threads(threads_) if (parallel)
      for (std::size_t i = 0; i < n; ++i) fi[i] = gi[i] - xi[i];
    }
    if (!previous_g.empty()) {
      const std::size_t j = next_slot;
      dg[j].resize(n);
      df[j].resize(n);
      double* dgj = dg[j].data();
      double* dfj = df[j].data();
#pragma omp parallel for num_threads(threads_) if (parallel)
      for (std::size_t i = 0; i < n; ++i)
        dgj[i] = g[i] - previous_g[i], dfj[i] = f[i] - previous_f[i];
      next_slot = (next_slot + 1) % depth;
      stored = std::min(stored + 1, depth);
      // The new slot's row of the Gram matrix.
      std::vector<double> row(stored, 0.0);
      for (std::size_t k = 0; k < stored; ++k) {
        const double* dfk = df[k].data();
        double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) num_threads(threads_) if (parallel)
        for (std::size_t i = 0; i < n; ++i) sum += dfj[i] * dfk[i];
        row[k] = sum;
      }
      if (across_ranks) linear::sum_over_ranks(row);
      for (std::size_t k = 0; k < stored; ++k)
        gram[std::max(j, k) * depth + std::min(j, k)] = row[k];
    }
    previous_g.swap(g);  // g is rebuilt by the next sweep
    previous_f.swap(f);
    if (stored == 0) x = previous_g;
    if (stored > 0) {
      std::vector<double> rhs(stored, 0.0);
      for (std::size_t k = 0; k < stored; ++k) {
        const double* dfk = df[k].data();
        const double* fk = previous_f.data();
        double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) num_threads(threads_) if (parallel)
        for (std::size_t i = 0; i < n; ++i) sum += dfk[i] * fk[i];
        rhs[k] = sum;
      }
      if (across_ranks) linear::sum_over_ranks(rhs);
      const std::vector<double> gamma = normal_solve(gram, depth, stored, rhs);
      std::vector<const double*> columns(stored);
      for (std::size_t k = 0; k < stored; ++k) columns[k] = dg[k].data();
      const bool non_negative = flux_non_negative_;
      const double* gi = previous_g.data();
#pragma omp parallel for num_threads(threads_) if (parallel)
      for (std::size_t i = 0; i < n; ++i) {
        double v = gi[i];
        for (std::size_t k = 0; k < stored; ++k) v -= gamma[k] * columns[k][i];
        x[i] = non_negative ? std::max(v, 0.0) : v;
      }
    }
  }
  phi = half;
  result.diagnosis = "not converged after " + std::to_string(options_.max_iterations) +
                     " iterations: change " + three_digits(last) + " > tolerance " +
                     three_digits(options_.tolerance);
}

}  // namespace ordinate
