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
#include "solver/core/transport_solver.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/problem/interruption.hpp"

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

/// Anderson mixing of a fixed-point map G: from x and g = G(x), the next x is g less the
/// combination of the last `depth` differences of G that best cancels those of the
/// residual f = g - x (least squares through the normal equations, normal_solve), then
/// projected on x >= 0 where the exact answer is non-negative.
class AndersonMixer {
 public:
  AndersonMixer(std::size_t depth, int threads, bool parallel, bool across_ranks, bool non_negative)
      : depth_(depth),
        threads_(threads),
        parallel_(parallel),
        across_ranks_(across_ranks),
        non_negative_(non_negative),
        dg_(depth),
        df_(depth),
        gram_(depth * depth, 0.0) {}

  /// Whether differences are stored (the last x was a mixed one).
  bool mixing() const { return stored_ > 0; }

  /// Forgets the differences: the next x is a plain sweep's.
  void restart() {
    stored_ = 0;
    previous_g_.clear();
  }

  /// x <- the mixed next iterate, from x and g = G(x) (g is used up).
  void next(std::vector<double>& x, std::vector<double>& g) {
    const std::size_t n = x.size();
    f_.resize(n);
    {
      const double* gi = g.data();
      const double* xi = x.data();
      double* fi = f_.data();
#pragma omp parallel for num_threads(threads_) if (parallel_)
      for (std::size_t i = 0; i < n; ++i) fi[i] = gi[i] - xi[i];
    }
    if (!previous_g_.empty()) add_differences(g);
    previous_g_.swap(g);  // g is rebuilt by the next sweep
    previous_f_.swap(f_);
    if (stored_ == 0) {
      x = previous_g_;
      return;
    }
    std::vector<double> rhs(stored_, 0.0);
    for (std::size_t k = 0; k < stored_; ++k) rhs[k] = dot(df_[k], previous_f_);
    if (across_ranks_) linear::sum_over_ranks(rhs);
    const std::vector<double> gamma = normal_solve(gram_, depth_, stored_, rhs);
    std::vector<const double*> columns(stored_);
    for (std::size_t k = 0; k < stored_; ++k) columns[k] = dg_[k].data();
    const double* gi = previous_g_.data();
    const std::size_t stored = stored_;
    const bool non_negative = non_negative_;
#pragma omp parallel for num_threads(threads_) if (parallel_)
    for (std::size_t i = 0; i < n; ++i) {
      double v = gi[i];
      for (std::size_t k = 0; k < stored; ++k) v -= gamma[k] * columns[k][i];
      x[i] = non_negative ? std::max(v, 0.0) : v;
    }
  }

 private:
  double dot(const std::vector<double>& a, const std::vector<double>& b) const {
    const double* ai = a.data();
    const double* bi = b.data();
    const std::size_t n = a.size();
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum) num_threads(threads_) if (parallel_)
    for (std::size_t i = 0; i < n; ++i) sum += ai[i] * bi[i];
    return sum;
  }

  /// The newest differences of G and f into the oldest slot, and its row of the Gram
  /// matrix (the only one an iteration changes).
  void add_differences(const std::vector<double>& g) {
    const std::size_t n = g.size(), j = next_slot_;
    dg_[j].resize(n);
    df_[j].resize(n);
    double* dgj = dg_[j].data();
    double* dfj = df_[j].data();
#pragma omp parallel for num_threads(threads_) if (parallel_)
    for (std::size_t i = 0; i < n; ++i)
      dgj[i] = g[i] - previous_g_[i], dfj[i] = f_[i] - previous_f_[i];
    next_slot_ = (next_slot_ + 1) % depth_;
    stored_ = std::min(stored_ + 1, depth_);
    std::vector<double> row(stored_, 0.0);
    for (std::size_t k = 0; k < stored_; ++k) row[k] = dot(df_[j], df_[k]);
    if (across_ranks_) linear::sum_over_ranks(row);
    for (std::size_t k = 0; k < stored_; ++k)
      gram_[std::max(j, k) * depth_ + std::min(j, k)] = row[k];
  }

  std::size_t depth_;
  int threads_;
  bool parallel_, across_ranks_, non_negative_;
  // The last differences of G and of f, in slots reused oldest first (a fresh vector of
  // psi's size per iteration would pay its first touch every time).
  std::vector<std::vector<double>> dg_, df_;
  std::vector<double> gram_;
  std::vector<double> f_, previous_g_, previous_f_;
  std::size_t stored_ = 0, next_slot_ = 0;
};

}  // namespace

void TransportSolver::anderson_solve(std::vector<double>& phi, bool dsa, SolveResult& result,
                                     const IterationObserver& observer, Clock::time_point t0) {
  const std::size_t np = phi.size();
  BoundaryConditions& bc = problem_.boundaries;
  const std::size_t nf = bc.state_size();
  result.method = std::string("source iteration") + (dsa ? " + DSA" : "") +
                  ", Anderson-accelerated (depth " + std::to_string(kAndersonDepth) + ")";
  std::vector<double> x, g, source(np), half(np), residual(np);
  pack_unknowns(phi, x);
  const std::size_t n = x.size();
  AndersonMixer mixer(static_cast<std::size_t>(kAndersonDepth), threads_, n > 65536,
                      problem_.ranks != nullptr, flux_non_negative_);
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
    if (stopped(half, source, it, result)) {
      phi = half;
      return;
    }
    // The change of the scalar flux, as source iteration measures it.
    const double change = relative_change(x, half);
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
    // The mixing made things worse: restart it from this plain sweep.
    if (change > 10.0 * result.change_history[result.change_history.size() - 2]) mixer.restart();
    mixer.next(x, g);
  }
  phi = half;
  result.diagnosis = "not converged after " + std::to_string(options_.max_iterations) +
                     " iterations: change " + three_digits(last) + " > tolerance " +
                     three_digits(options_.tolerance);
}

}  // namespace ordinate
