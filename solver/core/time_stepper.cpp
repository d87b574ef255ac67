#include "solver/core/time_stepper.hpp"

#include <algorithm>
#include <cmath>

namespace ordinate {

TimeStepper::TimeStepper(Simulation& sim) : sim_(sim) {
  const Scene& s = sim.scene();
  speed_ = PhysicalConstants::of(s.units).c;  // c; each cell's group speed is c / eta
  double h = sim.grid().spacing(0);
  for (int a = 1; a < sim.grid().dimension(); ++a) h = std::min(h, sim.grid().spacing(a));
  const auto& ng = sim.materials().group_index;
  const double eta_min = *std::min_element(ng.begin(), ng.end());
  const double wanted = s.time.step > 0.0 ? s.time.step : s.time.cfl * h * eta_min / speed_;
  steps_ = std::max(1, static_cast<int>(std::ceil((s.time.end - s.time.start) / wanted - 1e-9)));
  dt_ = (s.time.end - s.time.start) / steps_;
  const std::size_t n = sim.bins().count() * sim.quadrature().size() * sim.grid().cell_count();
  psi_ = s.time.initial ? evaluate_radiance_field(*s.time.initial, sim.grid(), sim.bins(), sim.quadrature())
                        : std::vector<double>(n, 0.0);
}

std::vector<double> TimeStepper::initial_moments() const {
  const auto& quad = sim_.quadrature();
  const std::size_t nc = sim_.grid().cell_count(), nd = quad.size(), nb = sim_.bins().count();
  std::vector<double> raw(nb * nc * kOutputMoments, 0.0);
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t d = 0; d < nd; ++d) {
      const glm::dvec3 w = quad[d].omega;
      const double basis[kOutputMoments] = {1.0, w.x, w.y, w.z, w.x * w.x, w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z};
      for (std::size_t c = 0; c < nc; ++c) {
        const double psi = quad[d].weight * psi_[(g * nd + d) * nc + c];
        for (int k = 0; k < kOutputMoments; ++k) raw[(g * nc + c) * kOutputMoments + k] += basis[k] * psi;
      }
    }
  return raw;
}

SolveResult TimeStepper::run(const std::function<void(const StepReport&)>& on_step, const IterationObserver& observer) {
  const Scene& s = sim_.scene();
  const auto& quad = sim_.quadrature();
  const MaterialFields& m = sim_.materials();
  const std::size_t nc = sim_.grid().cell_count(), nd = quad.size(), nb = sim_.bins().count();
  const double volume = sim_.grid().cell_volume();
  std::vector<double> next(psi_.size(), 0.0);
  TimeTerm term;
  term.removal.resize(nb * nc);
  term.source.resize(psi_.size());
  term.angular_flux = &next;
  SolveResult result;
  for (int step = 1; step <= steps_; ++step) {
    const bool bdf2 = s.time.scheme == TimeScheme::bdf2 && step > 1;
    const double a0 = bdf2 ? 1.5 : 1.0, h1 = bdf2 ? 2.0 : 1.0, h2 = bdf2 ? -0.5 : 0.0;
    // 1 / (v dt) per bin and cell with the group speed v = c / (eta + nu d(eta)/d(nu)).
    const double inv = 1.0 / (speed_ * dt_);
    for (std::size_t gc = 0; gc < nb * nc; ++gc) term.removal[gc] = a0 * inv * m.group_index[gc];
    for (std::size_t i = 0; i < psi_.size(); ++i) {
      const std::size_t g = i / (nd * nc), c = i % nc;
      term.source[i] = (h1 * psi_[i] + (bdf2 ? h2 * psi_previous_[i] : 0.0)) * inv * m.group_index[g * nc + c];
      if (!m.angular_source.empty()) term.source[i] += m.angular_source[i];
    }
    result = sim_.solve(&term, observer);
    Balance balance = compute_balance(result, m, sim_.grid(), quad);
    double storage = 0.0;  // sum V w (a0 psi^{n+1} - h1 psi^n - h2 psi^{n-1}) / (v dt)
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t d = 0; d < nd; ++d) {
        const std::size_t base = (g * nd + d) * nc;
        double sum = 0.0;
        for (std::size_t c = 0; c < nc; ++c)
          sum += m.group_index[g * nc + c] *
                 (a0 * next[base + c] - h1 * psi_[base + c] - (bdf2 ? h2 * psi_previous_[base + c] : 0.0));
        storage += quad[d].weight * sum * volume * inv;
      }
    balance.storage = storage;
    psi_previous_ = psi_;
    psi_ = next;
    on_step({step, s.time.start + step * dt_, result, balance});
    if (!result.converged) break;
  }
  return result;
}

}  // namespace ordinate
