#include "solver/core/first_collision.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>

#include "solver/core/format.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/problem/interruption.hpp"

namespace ordinate {

namespace {

std::array<bool, 6> mirrors(const Scene& scene) {
  std::array<bool, 6> m{};
  for (int f = 0; f < 6; ++f)
    m[static_cast<std::size_t>(f)] =
        scene.boundaries[static_cast<std::size_t>(f)].kind == FaceKind::reflective;
  return m;
}

std::vector<UncollidedWall> isotropic_walls(const Scene& scene, const FrequencyBins& bins,
                                            const BoundaryConditions& boundaries) {
  std::vector<UncollidedWall> walls;
  for (int f = 0; f < 2 * scene.dimension; ++f) {
    if (scene.boundaries[static_cast<std::size_t>(f)].kind != FaceKind::isotropic) continue;
    UncollidedWall w{f, {}};
    for (std::size_t g = 0; g < bins.count(); ++g)
      w.radiance.push_back(boundaries.wall_radiance(f, g, 0));
    walls.push_back(w);
  }
  return walls;
}

std::vector<double> total_sigma(const MaterialFields& m) {
  std::vector<double> s(m.sigma_a.size());
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = m.sigma_a[i] + m.sigma_s[i];
  return s;
}

/// Why the faces rule out tracing (empty: they do not): images that never end, or
/// light a face would send back or spread in ways the tracing does not follow.
std::string faces_refusal(const Scene& scene) {
  for (int a = 0; a < 3; ++a) {
    const FaceKind lo = scene.boundaries[static_cast<std::size_t>(2 * a)].kind,
                   hi = scene.boundaries[static_cast<std::size_t>(2 * a + 1)].kind;
    if (lo == FaceKind::periodic || hi == FaceKind::periodic)
      return std::string("periodic faces on ") + "xyz"[a] + ": the images would never end";
    if (lo == FaceKind::reflective && hi == FaceKind::reflective)
      return std::string("reflective faces on both sides of ") + "xyz"[a] +
             ": the images would never end";
    for (int f = 2 * a; f < 2 * a + 2 && a < scene.dimension; ++f)
      if (scene.boundaries[static_cast<std::size_t>(f)].kind == FaceKind::isotropic &&
          scene.boundaries[static_cast<std::size_t>(f)].grey())
        return std::string("a grey wall on ") + kFaceNames[f] +
               ": it would reflect the uncollided light, which the tracing does not "
               "follow";
    for (int f = 2 * a; f < 2 * a + 2 && a < scene.dimension; ++f)
      if (scene.boundaries[static_cast<std::size_t>(f)].varying)
        return std::string("the value on ") + kFaceNames[f] +
               " varies along the face: the tracing takes a face's value as uniform";
  }
  return "";
}

}  // namespace

FirstCollisionDecision decide_first_collision(const Scene& scene, const MaterialFields& m,
                                              bool graded_index) {
  FirstCollisionDecision d;
  const std::string mode = scene.first_collision == FirstCollisionMode::on    ? "on"
                           : scene.first_collision == FirstCollisionMode::off ? "off"
                                                                              : "auto";
  auto excluded = [&](const std::string& why) {
    d.reason = why;
    return d;
  };
  if (scene.first_collision == FirstCollisionMode::off)
    return excluded("solver.first_collision = \"off\"");
  const bool beams = std::any_of(scene.boundaries.begin(), scene.boundaries.end(),
                                 [](const BoundarySpec& b) { return b.kind == FaceKind::beam; });
  const bool walls =
      std::any_of(scene.boundaries.begin(), scene.boundaries.begin() + 2 * scene.dimension,
                  [](const BoundarySpec& b) { return b.kind == FaceKind::isotropic; });
  if (!m.any_source() && !beams && !walls)
    return excluded("no volume source, beam or isotropic wall to trace");
  // Beams alone are traced along curved rays, in any dimension; volume sources and walls
  // by the straight-ray integral, in 3D.
  const bool curved = graded_index || scene.dimension != 3;
  if (curved && (m.any_source() || walls))
    return excluded(std::string(graded_index ? "graded index: rays bend"
                                             : "a " + std::to_string(scene.dimension) +
                                                   "D grid: its cells extend without end along "
                                                   "the unresolved axes") +
                    ", and the uncollided integral of volume sources and isotropic walls is "
                    "straight-ray and 3D (beams alone are traced along curved rays)");
  if (scene.time.transient)
    return excluded("transient: uncollided photons arrive late; steady scenes only");
  if (scene.wall_maps)
    return excluded(
        "output.wall_maps: the traced uncollided flux reaching the walls is not mapped per face "
        "cell");
  if (!m.angular_source.empty() || !m.sigma_a_angular.empty() || !m.sigma_s_angular.empty())
    return excluded("a coefficient or the emission depends on direction");
  if (m.any_anisotropy())
    return excluded(
        "Henyey-Greenstein scattering needs the uncollided harmonics (not implemented)");
  if (!scene.redistribution.empty())
    return excluded("inelastic scattering: its collided balance is not implemented");
  if (const std::string why = faces_refusal(scene); !why.empty()) return excluded(why);
  d.possible = true;
  if (scene.first_collision == FirstCollisionMode::on) {
    d.on = true;
    d.reason = "solver.first_collision = \"on\"";
  } else if (beams) {
    d.on = true;
    d.reason = "a beam: one direction, which ordinates can only approximate by their own";
    if (curved)
      d.reason += graded_index ? "; traced along curved rays through the index" : "; traced";
  } else if (!m.any_source()) {
    d.reason =
        "isotropic walls only: extended sources, no ray effects expected (\"on\" traces them)";
  } else {
    // Ray effects: localized sources seen across optically thin cells.
    std::size_t emitting = 0;
    std::vector<double> thickness(m.cells);
    double h = 1e300;
    for (int a = 0; a < 3; ++a)
      h = std::min(
          h, (scene.upper[static_cast<std::size_t>(a)] - scene.lower[static_cast<std::size_t>(a)]) /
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
    std::nth_element(thickness.begin(),
                     thickness.begin() + static_cast<std::ptrdiff_t>(m.cells / 2), thickness.end());
    const double fraction = static_cast<double>(emitting) / static_cast<double>(m.cells);
    const double median = thickness[m.cells / 2];
    d.on = fraction <= kLocalizedFraction && median <= kThinCell;
    d.reason = std::string(d.on ? "ray effects expected: " : "no ray effects expected: ") +
               "sources in " + three_digits(100.0 * fraction) +
               " % of the cells (localized at <= " + three_digits(100.0 * kLocalizedFraction) +
               " %), median cell sigma_t dx = " + three_digits(median) +
               " (thin at <= " + three_digits(kThinCell) + ")";
  }
  if (d.on)
    d.reason += curved ? " with track-length deposition in each cell, discrete ordinates "
                         "from the first collision on"
                       : "; uncollided flux of the volume sources, beams and isotropic walls by "
                         "ray tracing, discrete ordinates from the first collision on";
  d.reason += " [solver.first_collision = \"" + mode + "\"]";
  return d;
}

FirstCollision::FirstCollision(const Scene& scene, const mesh::StructuredGrid& grid,
                               const MaterialFields& m, const FrequencyBins& bins,
                               const BoundaryConditions& boundaries, bool curved)
    : grid_(grid),
      bins_(bins.count()),
      sigma_t_(total_sigma(m)),
      source_(m.source),
      mirror_(mirrors(scene)),
      walls_(isotropic_walls(scene, bins, boundaries)),
      integrator_({grid_, bins_, sigma_t_, source_, mirror_, walls_}),
      tolerance_(scene.first_collision_tolerance) {
  for (std::size_t g = 0; g < bins.count(); ++g) bin_width_.push_back(bins.width(g));
  for (int f = 0; f < 6; ++f) {
    const BoundarySpec& b = scene.boundaries[static_cast<std::size_t>(f)];
    if (b.kind == FaceKind::beam)
      beams_.push_back({f, glm::normalize(b.direction), b.normal_flux, b.window});
  }
  if (curved && !beams_.empty()) {
    std::vector<rays::CollimatedBeam> collimated;
    for (const Beam& beam : beams_) {
      rays::CollimatedBeam c{beam.face, beam.direction, {}, beam.window};
      for (double w : bin_width_) c.flux.push_back(beam.flux * w);
      collimated.push_back(std::move(c));
    }
    deposition_ = std::make_unique<rays::BeamDeposition>(scene, grid, m, std::move(collimated),
                                                         scene.first_collision_tolerance);
  }
}

void FirstCollision::add_beams_at(const glm::dvec3& x, double* out, int skip_inward_through) const {
  const std::size_t K = UncollidedIntegrator::kMoments;
  std::vector<double> tau(bins_), segment(bins_);
  for (const Beam& beam : beams_) {
    // The beam reaches x along its direction or a mirror image of it (reflective faces):
    // trace back from x, reflecting where the path meets a reflective face, to the face
    // it entered by; only the image whose path unfolds to the beam's own direction counts.
    for (int mask = 0; mask < 8; ++mask) {
      glm::dvec3 forward = beam.direction;
      bool valid = true;
      for (int a = 0; a < 3; ++a)
        if (mask >> a & 1) {
          valid = valid &&
                  (mirror_[static_cast<std::size_t>(2 * a)] ||
                   mirror_[static_cast<std::size_t>(2 * a + 1)]) &&
                  forward[a] != 0.0;
          forward[a] = -forward[a];
        }
      if (!valid) continue;
      if (skip_inward_through >= 0) {
        const int a = skip_inward_through / 2;
        const double outward = skip_inward_through % 2 ? forward[a] : -forward[a];
        if (outward <= 0.0) continue;
      }
      glm::dvec3 p = x, w = forward;
      std::fill(tau.begin(), tau.end(), 0.0);
      for (int bounce = 0; bounce <= 3; ++bounce) {
        double t = std::numeric_limits<double>::infinity();
        int face = -1;
        for (int a = 0; a < 3; ++a) {
          if (w[a] > 0.0 && (p[a] - grid_.lower(a)) / w[a] < t)
            t = (p[a] - grid_.lower(a)) / w[a], face = 2 * a;
          if (w[a] < 0.0 && (grid_.upper(a) - p[a]) / -w[a] < t)
            t = (grid_.upper(a) - p[a]) / -w[a], face = 2 * a + 1;
        }
        if (face < 0) break;
        const glm::dvec3 y = p - std::max(t, 0.0) * w;
        integrator_.optical_depth(y, p, segment.data());
        for (std::size_t g = 0; g < bins_; ++g) tau[g] += segment[g];
        if (mirror_[static_cast<std::size_t>(face)]) {
          w[face / 2] = -w[face / 2];
          p = y;
          continue;
        }
        if (face != beam.face || glm::length(w - beam.direction) > 1e-12) break;
        bool lit = true;
        if (beam.window)
          for (int a = 0; a < 3; ++a)
            if (a != face / 2)
              lit = lit && y[a] >= beam.window->first[a] && y[a] <= beam.window->second[a];
        if (!lit) break;
        const double normal = std::abs(beam.direction[face / 2]);
        for (std::size_t g = 0; g < bins_; ++g) {
          const double c = beam.flux * bin_width_[g] / normal * std::exp(-tau[g]);
          double* o = out + g * K;
          o[0] += c;
          o[1] += c * forward.x, o[2] += c * forward.y, o[3] += c * forward.z;
          o[4] += c * forward.x * forward.x, o[5] += c * forward.x * forward.y,
              o[6] += c * forward.x * forward.z;
          o[7] += c * forward.y * forward.y, o[8] += c * forward.y * forward.z,
              o[9] += c * forward.z * forward.z;
        }
        break;
      }
    }
  }
}

double FirstCollision::inflow(int face, std::size_t bin) const {
  if (deposition_) return deposition_->inflow(face, bin);
  double total = 0.0;
  for (const UncollidedWall& w : walls_)  // an isotropic radiance L brings pi L per unit area
    if (w.face == face)
      total += std::numbers::pi * w.radiance[bin] * grid_.face_area(face / 2) *
               static_cast<double>(grid_.cell_count() / grid_.cells(face / 2));
  for (const Beam& beam : beams_) {
    if (beam.face != face) continue;
    double area = 1.0;
    for (int a = 0; a < 3; ++a) {
      if (a == face / 2) continue;
      double lo = grid_.lower(a), hi = grid_.upper(a);
      if (beam.window)
        lo = std::max(lo, beam.window->first[a]), hi = std::min(hi, beam.window->second[a]);
      area *= std::max(0.0, hi - lo);
    }
    total += beam.flux * bin_width_[bin] * area;
  }
  return total;
}

void FirstCollision::compute(int threads, bool across_ranks) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t rays_before = integrator_.rays();
  const std::size_t part = across_ranks ? static_cast<std::size_t>(linear::rank()) : 0,
                    parts = across_ranks ? static_cast<std::size_t>(linear::rank_count()) : 1;
  const std::size_t nc = grid_.cell_count(), K = UncollidedIntegrator::kMoments;
  if (deposition_) {
    compute_deposition(threads, t0);
    return;
  }
  cell_moments_.assign(bins_ * nc * K, 0.0);
  // Every target costs a different number of rays (near sources more): dynamic schedule.
#pragma omp parallel num_threads(threads)
  {
    std::vector<double> local(bins_ * K);
#pragma omp for schedule(dynamic, 16)
    for (std::size_t c = 0; c < nc; ++c) {
      if (c % parts != part || stop_requested()) continue;  // interrupted: the solve says so
      const std::size_t i = c % grid_.cells(0), j = (c / grid_.cells(0)) % grid_.cells(1),
                        k = c / (grid_.cells(0) * grid_.cells(1));
      std::fill(local.begin(), local.end(), 0.0);
      integrator_.add_moments_at(grid_.cell_center(i, j, k), tolerance_, local.data());
      add_beams_at(grid_.cell_center(i, j, k), local.data());
      for (std::size_t g = 0; g < bins_; ++g)
        std::copy_n(local.data() + g * K, K, cell_moments_.data() + (g * nc + c) * K);
    }
  }
  if (across_ranks) linear::sum_over_ranks(cell_moments_);  // zero where another rank traced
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
    // Each face point's current in its own slot, summed in order afterwards: the same
    // bits whatever thread traced which point.
    std::vector<double> current(nb * ne * bins_, 0.0), per_bin(bins_, 0.0);
#pragma omp parallel num_threads(threads)
    {
      std::vector<double> local(bins_ * K);
#pragma omp for schedule(dynamic, 16)
      for (std::size_t n = 0; n < nb * ne; ++n) {
        if (n % parts != part || stop_requested()) continue;
        glm::dvec3 x;
        x[a] = f % 2 == 0 ? grid_.lower(a) : grid_.upper(a);
        x[b] = grid_.lower(b) + (static_cast<double>(n % nb) + 0.5) * grid_.spacing(b);
        x[e] = grid_.lower(e) + (static_cast<double>(n / nb) + 0.5) * grid_.spacing(e);
        std::fill(local.begin(), local.end(), 0.0);
        integrator_.add_moments_at(x, tolerance_, local.data());
        add_beams_at(x, local.data(), f);
        for (std::size_t g = 0; g < bins_; ++g)
          current[n * bins_ + g] = sign * local[g * K + 1 + static_cast<std::size_t>(a)];
      }
    }
    for (std::size_t n = 0; n < nb * ne; ++n)
      for (std::size_t g = 0; g < bins_; ++g) per_bin[g] += current[n * bins_ + g];
    if (across_ranks) linear::sum_over_ranks(per_bin);
    for (std::size_t g = 0; g < bins_; ++g)
      outflow_[static_cast<std::size_t>(f)][g] = per_bin[g] * grid_.face_area(a);
  }
  rays_ = integrator_.rays() - rays_before;
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (across_ranks) {  // the rays of all ranks, the time of the slowest
    rays_ = static_cast<std::size_t>(linear::sum_over_ranks(static_cast<double>(rays_)));
    seconds_ = linear::max_over_ranks(seconds_);
  }
}

void FirstCollision::compute_deposition(int threads, std::chrono::steady_clock::time_point t0) {
  static_assert(rays::BeamDeposition::kMoments == UncollidedIntegrator::kMoments,
                "the deposition's moments are the integrator's");
  const std::size_t nc = grid_.cell_count(), K = UncollidedIntegrator::kMoments;
  deposition_->compute(threads);  // every rank all of it: the same values everywhere
  cell_moments_ = deposition_->moments();
  cell_G_.assign(bins_ * nc, 0.0);
  for (std::size_t gc = 0; gc < bins_ * nc; ++gc) cell_G_[gc] = cell_moments_[gc * K];
  outflow_ = deposition_->outflow();
  rays_ = deposition_->rays();
  targets_ = 0;
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<double> FirstCollision::moments_at(const glm::dvec3& x) const {
  std::vector<double> out(bins_ * UncollidedIntegrator::kMoments, 0.0);
  if (deposition_) {  // a cell average: the deposition has no point values
    const auto cell = grid_.locate(x);
    if (!cell) return out;
    const std::size_t c = grid_.index((*cell)[0], (*cell)[1], (*cell)[2]), nc = grid_.cell_count();
    for (std::size_t g = 0; g < bins_; ++g)
      std::copy_n(cell_moments_.data() + (g * nc + c) * UncollidedIntegrator::kMoments,
                  UncollidedIntegrator::kMoments, out.data() + g * UncollidedIntegrator::kMoments);
    return out;
  }
  integrator_.add_moments_at(x, point_tolerance(), out.data());
  add_beams_at(x, out.data());
  return out;
}

MomentFields ExactPart::at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const {
  const std::array<double, 3> key{x.x, x.y, x.z};
  if (const auto known = traced_.find(key); known != traced_.end()) return known->second;
  std::vector<double> raw = source->moments_at(x), index(bins->count(), 1.0);
  const auto cell = grid.locate(x);
  if (cell) {
    const std::size_t c = grid.index((*cell)[0], (*cell)[1], (*cell)[2]), nc = grid.cell_count();
    for (std::size_t g = 0; g < bins->count(); ++g) index[g] = group_index[g * nc + c];
  }
  return traced_[key] = compute_moments(raw, index, *bins, constants, per_bin);
}

}  // namespace ordinate
