#include "solver/core/first_collision.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "solver/core/format.hpp"
#include "solver/core/transport_solver.hpp"

namespace ordinate {

namespace {


std::array<bool, 6> mirrors(const Scene& scene) {
  std::array<bool, 6> m{};
  for (int f = 0; f < 6; ++f) m[static_cast<std::size_t>(f)] = scene.boundaries[static_cast<std::size_t>(f)].kind == FaceKind::reflective;
  return m;
}

std::vector<double> total_sigma(const MaterialFields& m) {
  std::vector<double> s(m.sigma_a.size());
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = m.sigma_a[i] + m.sigma_s[i];
  return s;
}

}  // namespace

FirstCollisionDecision decide_first_collision(const Scene& scene, const MaterialFields& m, bool graded_index) {
  FirstCollisionDecision d;
  const std::string mode = scene.first_collision == FirstCollisionMode::on    ? "on"
                           : scene.first_collision == FirstCollisionMode::off ? "off"
                                                                              : "auto";
  auto excluded = [&](const std::string& why) {
    d.reason = why;
    return d;
  };
  if (scene.first_collision == FirstCollisionMode::off) return excluded("solver.first_collision = \"off\"");
  if (!m.any_source()) return excluded("no volume source to trace");
  if (scene.dimension != 3)
    return excluded("a " + std::to_string(scene.dimension) +
                    "D grid: its cells extend without end along the unresolved axes, and the uncollided "
                    "integral is implemented for 3D grids");
  if (scene.time.transient) return excluded("transient: uncollided photons arrive late; steady scenes only");
  if (graded_index) return excluded("graded index: rays bend, so the straight-ray integral does not hold");
  if (!m.angular_source.empty() || !m.sigma_a_angular.empty() || !m.sigma_s_angular.empty())
    return excluded("a coefficient or the emission depends on direction");
  if (m.any_anisotropy()) return excluded("Henyey-Greenstein scattering needs the uncollided harmonics (not implemented)");
  if (!scene.redistribution.empty()) return excluded("inelastic scattering: its collided balance is not implemented");
  for (int a = 0; a < 3; ++a) {
    const FaceKind lo = scene.boundaries[static_cast<std::size_t>(2 * a)].kind,
                   hi = scene.boundaries[static_cast<std::size_t>(2 * a + 1)].kind;
    if (lo == FaceKind::periodic || hi == FaceKind::periodic)
      return excluded(std::string("periodic faces on ") + "xyz"[a] + ": the images would never end");
    if (lo == FaceKind::reflective && hi == FaceKind::reflective)
      return excluded(std::string("reflective faces on both sides of ") + "xyz"[a] + ": the images would never end");
  }
  d.possible = true;
  if (scene.first_collision == FirstCollisionMode::on) {
    d.on = true;
    d.reason = "solver.first_collision = \"on\"";
  } else {
    // Ray effects: localized sources seen across optically thin cells.
    std::size_t emitting = 0;
    std::vector<double> thickness(m.cells);
    double h = 1e300;
    for (int a = 0; a < 3; ++a) h = std::min(h, (scene.upper[static_cast<std::size_t>(a)] - scene.lower[static_cast<std::size_t>(a)]) /
                                                 static_cast<double>(scene.cells[static_cast<std::size_t>(a)]));
    for (std::size_t c = 0; c < m.cells; ++c) {
      bool emits = false;
      double sigma = 1e300;
      for (std::size_t g = 0; g < m.bins; ++g) {
        emits = emits || m.source[g * m.cells + c] != 0.0;
        sigma = std::min(sigma, m.sigma_a[g * m.cells + c] + m.sigma_s[g * m.cells + c]);
      }
      emitting += emits;
      thickness[c] = sigma * h;
    }
    std::nth_element(thickness.begin(), thickness.begin() + static_cast<std::ptrdiff_t>(m.cells / 2), thickness.end());
    const double fraction = static_cast<double>(emitting) / static_cast<double>(m.cells);
    const double median = thickness[m.cells / 2];
    d.on = fraction <= kLocalizedFraction && median <= kThinCell;
    d.reason = std::string(d.on ? "ray effects expected: " : "no ray effects expected: ") + "sources in " +
               three_digits(100.0 * fraction) + " % of the cells (localized at <= " + three_digits(100.0 * kLocalizedFraction) +
               " %), median cell sigma_t dx = " + three_digits(median) + " (thin at <= " + three_digits(kThinCell) + ")";
  }
  if (d.on)
    d.reason += "; uncollided flux of the volume sources by ray tracing, discrete ordinates from the first collision on"
                " (boundary sources and beams stay with discrete ordinates)";
  d.reason += " [solver.first_collision = \"" + mode + "\"]";
  return d;
}

FirstCollision::FirstCollision(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
                               const FrequencyBins& bins)
    : grid_(grid),
      bins_(bins.count()),
      sigma_t_(total_sigma(m)),
      source_(m.source),
      mirror_(mirrors(scene)),
      integrator_({grid_, bins_, sigma_t_, source_, mirror_}),
      tolerance_(scene.first_collision_tolerance) {}

void FirstCollision::compute(int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t rays_before = integrator_.rays();
  const std::size_t nc = grid_.cell_count(), K = UncollidedIntegrator::kMoments;
  cell_moments_.assign(bins_ * nc * K, 0.0);
  // Every target costs a different number of rays (near sources more): dynamic schedule.
#pragma omp parallel num_threads(threads)
  {
    std::vector<double> local(bins_ * K);
#pragma omp for schedule(dynamic, 16)
    for (std::size_t c = 0; c < nc; ++c) {
      const std::size_t i = c % grid_.cells(0), j = (c / grid_.cells(0)) % grid_.cells(1),
                        k = c / (grid_.cells(0) * grid_.cells(1));
      std::fill(local.begin(), local.end(), 0.0);
      integrator_.add_moments_at(grid_.cell_center(i, j, k), tolerance_, local.data());
      for (std::size_t g = 0; g < bins_; ++g)
        std::copy_n(local.data() + g * K, K, cell_moments_.data() + (g * nc + c) * K);
    }
  }
  targets_ = nc;
  cell_G_.assign(bins_ * nc, 0.0);
  for (std::size_t g = 0; g < bins_; ++g)
    for (std::size_t c = 0; c < nc; ++c) cell_G_[g * nc + c] = cell_moments_[(g * nc + c) * K];
  // Leakage through the open faces: the outward current at each face centre times its area.
  for (int f = 0; f < 6; ++f) {
    outflow_[static_cast<std::size_t>(f)].assign(bins_, 0.0);
    if (mirror_[static_cast<std::size_t>(f)]) continue;
    const int a = f / 2, b = (a + 1) % 3, e = (a + 2) % 3;
    const double sign = f % 2 == 0 ? -1.0 : 1.0;
    const std::size_t nb = grid_.cells(b), ne = grid_.cells(e);
    targets_ += nb * ne;
    std::vector<double> per_bin(bins_, 0.0);
#pragma omp parallel num_threads(threads)
    {
      std::vector<double> local(bins_ * K), sum(bins_, 0.0);
#pragma omp for schedule(dynamic, 16) nowait
      for (std::size_t n = 0; n < nb * ne; ++n) {
        glm::dvec3 x;
        x[a] = f % 2 == 0 ? grid_.lower(a) : grid_.upper(a);
        x[b] = grid_.lower(b) + (static_cast<double>(n % nb) + 0.5) * grid_.spacing(b);
        x[e] = grid_.lower(e) + (static_cast<double>(n / nb) + 0.5) * grid_.spacing(e);
        std::fill(local.begin(), local.end(), 0.0);
        integrator_.add_moments_at(x, tolerance_, local.data());
        for (std::size_t g = 0; g < bins_; ++g) sum[g] += sign * local[g * K + 1 + static_cast<std::size_t>(a)];
      }
#pragma omp critical
      for (std::size_t g = 0; g < bins_; ++g) per_bin[g] += sum[g];
    }
    for (std::size_t g = 0; g < bins_; ++g) outflow_[static_cast<std::size_t>(f)][g] = per_bin[g] * grid_.face_area(a);
  }
  rays_ = integrator_.rays() - rays_before;
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<double> FirstCollision::moments_at(const glm::dvec3& x) const {
  std::vector<double> out(bins_ * UncollidedIntegrator::kMoments, 0.0);
  integrator_.add_moments_at(x, point_tolerance(), out.data());
  return out;
}

MomentFields ExactPart::at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const {
  std::vector<double> raw = source->moments_at(x), index(bins->count(), 1.0);
  const auto cell = grid.locate(x);
  if (cell) {
    const std::size_t c = grid.index((*cell)[0], (*cell)[1], (*cell)[2]), nc = grid.cell_count();
    for (std::size_t g = 0; g < bins->count(); ++g) index[g] = group_index[g * nc + c];
  }
  return compute_moments(raw, index, *bins, constants, per_bin);
}

}  // namespace ordinate
