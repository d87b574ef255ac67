#include "solver/rays/final_gather.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "solver/problem/interruption.hpp"

namespace ordinate::rays {

namespace {

struct Patch {
  double mu0, mu1, phi0, phi1;
  int depth;
};

}  // namespace

FinalGather::FinalGather(const Scene& scene, const mesh::StructuredGrid& grid,
                         const MaterialFields& m, const FrequencyBins& bins,
                         const BoundaryConditions& boundaries, const std::vector<double>& bin_G,
                         bool uncollided_traced, bool walls_traced, double tolerance)
    : radiance_(scene, grid, m, bins, boundaries, solved_source(m, bin_G, !uncollided_traced),
                !walls_traced),
      tolerance_(tolerance) {}

FinalGather::Gathered FinalGather::at(const glm::dvec3& x, int threads) const {
  const std::size_t nb = radiance_.bins(), K = kMoments;
  // The moments of one patch from its centre ray: L (per bin) times its solid angle.
  const auto centre = [&](const RayRadiance::Tracers& tracers, const Patch& p, double* out,
                          std::vector<double>& L) {
    const double mu = 0.5 * (p.mu0 + p.mu1), phi = 0.5 * (p.phi0 + p.phi1),
                 s = std::sqrt(std::max(0.0, 1.0 - mu * mu));
    const glm::dvec3 look(s * std::cos(phi), s * std::sin(phi), mu);
    radiance_.along(tracers, x, look, L.data());
    const glm::dvec3 w = -look;  // the photons' direction
    const double basis[kMoments] = {1.0,       w.x,       w.y,       w.z,       w.x * w.x,
                                    w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z};
    const double omega = (p.mu1 - p.mu0) * (p.phi1 - p.phi0);
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t k = 0; k < K; ++k) out[g * K + k] = L[g] * basis[k] * omega;
  };
  const auto quarters = [](const Patch& p) {
    const double mu = 0.5 * (p.mu0 + p.mu1), phi = 0.5 * (p.phi0 + p.phi1);
    return std::array<Patch, 4>{
        Patch{p.mu0, mu, p.phi0, phi, p.depth + 1}, Patch{mu, p.mu1, p.phi0, phi, p.depth + 1},
        Patch{p.mu0, mu, phi, p.phi1, p.depth + 1}, Patch{mu, p.mu1, phi, p.phi1, p.depth + 1}};
  };
  const auto G_of = [&](const double* m) {
    double sum = 0.0;
    for (std::size_t g = 0; g < nb; ++g) sum += m[g * K];
    return sum;
  };
  std::vector<Patch> patches;
  for (int a = 0; a < kBands; ++a)
    for (int b = 0; b < 2 * kBands; ++b)
      patches.push_back({-1.0 + 2.0 * a / kBands, -1.0 + 2.0 * (a + 1) / kBands,
                         2.0 * std::numbers::pi * b / (2 * kBands),
                         2.0 * std::numbers::pi * (b + 1) / (2 * kBands), 0});
  // First pass: each patch's centre ray, and the scale |G| that the patches' shares of
  // the tolerance come from.
  std::vector<double> coarse(patches.size() * nb * K);
#pragma omp parallel num_threads(threads)
  {
    const RayRadiance::Tracers tracers(radiance_);
    std::vector<double> L(nb);
#pragma omp for schedule(dynamic, 1)
    for (std::size_t n = 0; n < patches.size(); ++n)
      centre(tracers, patches[n], coarse.data() + n * nb * K, L);
  }
  double scale = 0.0;
  for (std::size_t n = 0; n < patches.size(); ++n) scale += G_of(coarse.data() + n * nb * K);
  scale = std::abs(scale);
  Gathered out;
  out.moments.assign(nb * K, 0.0);
  std::size_t rays = patches.size();
  bool converged = true;
  // Each first patch's refined moments, summed in patch order below: the same answer for
  // any thread count.
  std::vector<double> refined(patches.size() * nb * K, 0.0);
#pragma omp parallel num_threads(threads) reduction(+ : rays) reduction(&& : converged)
  {
    const RayRadiance::Tracers tracers(radiance_);
    std::vector<double> L(nb), quarter(4 * nb * K);
    // Depth-first refinement of one patch, its centre estimate given.
    std::vector<std::pair<Patch, std::vector<double>>> stack;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t n = 0; n < patches.size(); ++n) {
      double* sum = refined.data() + n * nb * K;
      stack.push_back(
          {patches[n],
           std::vector<double>(coarse.begin() + static_cast<std::ptrdiff_t>(n * nb * K),
                               coarse.begin() + static_cast<std::ptrdiff_t>((n + 1) * nb * K))});
      while (!stack.empty() && !stop_requested()) {
        auto [p, estimate] = std::move(stack.back());
        stack.pop_back();
        const auto parts = quarters(p);
        for (int q = 0; q < 4; ++q)
          centre(tracers, parts[static_cast<std::size_t>(q)], quarter.data() + q * nb * K, L);
        rays += 4;
        double fine = 0.0;
        for (int q = 0; q < 4; ++q) fine += G_of(quarter.data() + q * nb * K);
        const double share =
            tolerance_ * scale * (p.mu1 - p.mu0) * (p.phi1 - p.phi0) / (4.0 * std::numbers::pi);
        if (std::abs(fine - G_of(estimate.data())) <= share || p.depth + 1 >= kMaxDepth) {
          if (std::abs(fine - G_of(estimate.data())) > share) converged = false;
          for (int q = 0; q < 4; ++q)
            for (std::size_t i = 0; i < nb * K; ++i) sum[i] += quarter[q * nb * K + i];
          continue;
        }
        for (int q = 0; q < 4; ++q)
          stack.push_back({parts[static_cast<std::size_t>(q)],
                           std::vector<double>(
                               quarter.begin() + q * static_cast<std::ptrdiff_t>(nb * K),
                               quarter.begin() + (q + 1) * static_cast<std::ptrdiff_t>(nb * K))});
      }
    }
  }
  for (std::size_t n = 0; n < patches.size(); ++n)
    for (std::size_t i = 0; i < nb * K; ++i) out.moments[i] += refined[n * nb * K + i];
  out.rays = rays;
  out.converged = converged;
  return out;
}

}  // namespace ordinate::rays
