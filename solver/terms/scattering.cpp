#include "solver/terms/scattering.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "quadrature/spherical_harmonics.hpp"

namespace ordinate {

Scattering::Scattering(const TransportProblem& problem, const SolverOptions& options)
    : bins_(problem.bins),
      quadrature_(problem.quadrature),
      m_(problem.materials),
      redistribution_(options.redistribution) {
  order_ = m_.any_anisotropy() ? options.scattering_order : 0;
  if (order_ > kMaxOrder)
    throw std::invalid_argument("scattering_order above " + std::to_string(kMaxOrder) +
                                " is not available");
  if (!redistribution_.empty() && order_ > 0)
    throw std::invalid_argument(
        "inelastic redistribution with a Henyey-Greenstein phase is not available in this "
        "version: use an isotropic phase");
  // Keep the harmonics the quadrature resolves: |m| < n_phi / 2 (higher azimuthal orders
  // alias on n_phi points) and l < n_mu (Gauss-Legendre integrates Y_l Y_l' exactly up
  // to degree 2 n_mu - 1). A slab with mu along its axis keeps only m = 0.
  const auto& q = problem.quadrature;
  for (int k = 0; k < quadrature::harmonic_count(order_); ++k) {
    const int l = quadrature::harmonic_degree(k), m = std::abs(k - l * l - l);
    if (k == 0 || (m < q.n_phi() / 2 && l < q.n_mu())) kept_.push_back(k), degrees_.push_back(l);
  }
  const std::size_t S = kept_.size(), nd = q.size();
  harmonics_.reserve(nd * S);
  for (std::size_t d = 0; d < nd; ++d) {
    if (S == 1) {
      harmonics_.push_back(1.0);
      continue;
    }
    const auto all = quadrature::real_spherical_harmonics(order_, q[d].mu, q[d].phi);
    for (int k : kept_) harmonics_.push_back(all[k]);
  }
}

std::string Scattering::reason() const {
  return "sigma_s > 0 in some cell: " + kernel() + " in-scatter, iterated";
}

std::string Scattering::kernel() const {
  return order_ == 0 ? "isotropic" : "P" + std::to_string(order_) + " Henyey-Greenstein";
}

TermNeeds Scattering::needs() const {
  TermNeeds n;
  n.iterates = true;  // an inelastic matrix couples bins through the moments, not psi
  n.removal_per_ordinate = n.stores_flux = directional();
  return n;
}

void Scattering::add_removal(const PhaseShape& shape, bool per_ordinate,
                             std::vector<double>& sigma_t) const {
  add_coefficient(shape, per_ordinate, m_.sigma_s, m_.sigma_s_angular, sigma_t);
}

void Scattering::in_scatter(const double* phi, std::vector<double>& source) const {
  const std::size_t nc = m_.cells, nb = m_.bins, S = kept_.size();
  const double inv4pi = 1.0 / (4.0 * std::numbers::pi);
  const auto items = static_cast<std::ptrdiff_t>(nb * nc);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t item = 0; item < items; ++item) {
    const auto gc = static_cast<std::size_t>(item);
    const std::size_t g = gc / nc, c = gc % nc;
    if (!redistribution_.empty()) {
      // Photons are conserved; the radiance (energy) picks up nu_g / nu_g'.
      double in = 0.0;
      for (std::size_t from = 0; from < nb; ++from)
        in += redistribution_[from * nb + g] * bins_.center(g) / bins_.center(from) *
              m_.sigma_s[from * nc + c] * phi[from * nc + c];
      source[gc] = in * inv4pi;
    } else if (S == 1) {
      source[gc] = m_.sigma_s[gc] * phi[gc] * inv4pi;
    } else {
      // Henyey-Greenstein: the degree-l harmonics scatter with g^l.
      double power[kMaxOrder + 1];
      power[0] = 1.0;
      for (int l = 1; l <= order_; ++l) power[l] = power[l - 1] * m_.hg_g[c];
      for (std::size_t k = 0; k < S; ++k)
        source[gc * S + k] = m_.sigma_s[gc] * power[degrees_[k]] * phi[gc * S + k];
    }
  }
}

void Scattering::correct_moments(const std::vector<double>& psi,
                                 std::vector<double>& moments) const {
  if (!directional()) return;
  const std::size_t nc = m_.cells, nb = m_.bins, nd = quadrature_.size();
  for (std::size_t gc = 0; gc < nb * nc; ++gc) moments[gc] = 0.0;
  for (std::size_t i = 0; i < psi.size(); ++i) {
    const std::size_t g = i / (nd * nc), d = (i / nc) % nd, c = i % nc;
    moments[g * nc + c] += quadrature_[d].weight * m_.sigma_s_angular[i] * psi[i];
  }
  for (std::size_t gc = 0; gc < nb * nc; ++gc)
    moments[gc] = m_.sigma_s[gc] > 0.0 ? moments[gc] / m_.sigma_s[gc] : 0.0;
}

}  // namespace ordinate
